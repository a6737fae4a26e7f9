"""learn_with_transfer: the plain learner plus the hooks of Ch. 6-7 (armrl.transfer)."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.models import ModelParams, NewModel, add_models, create_library, fit_model
from armrl.rl.basis import make_basis
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.policies import LinearPolicy
from armrl.rl.rollout import sample_random
from armrl.transfer import BIAS_COLUMNS, LearnResult, learn_with_transfer

SHAPE = {"learners": 3, "cycles": 3, "eval_episodes": 2, "final_episodes": 2}
ARRAYS = ("mean_return", "success_rate", "learn_steps", "zero_return", "theta_first",
          "theta_final", "theta_best", "theta_first_success")


@pytest.fixture(scope="module")
def env():
    return make_env("arm", resistance=3.0, goal=0.0792)


@pytest.fixture(scope="module")
def library(tmp_path_factory, env):
    tr = sample_random(env, 600, np.random.default_rng(5))
    tr.r = env.outcome(tr.s, tr.a, tr.s2)[0]
    p = ModelParams(max_depth=2)
    lib = create_library(tmp_path_factory.mktemp("lib") / "lib")
    lib, _ = add_models(lib, [NewModel("a", fit_model(tr, kind, p), tr)
                              for kind in ("transition", "reward")])
    return lib


def target(env):
    """A constant policy, mu(s) = 0.25, on the learners' own basis (the arm's default)."""
    basis = make_basis(LearnParams().resolve(env))
    return LinearPolicy(basis, np.full((basis.n_features, 1), 0.25 / basis.n_active))


@pytest.mark.slow
def test_without_bias_or_library_it_is_the_plain_learner(env):
    p = LearnParams(**SHAPE)
    plain = learn(env, p, np.random.default_rng(0))
    res = learn_with_transfer(env, p, np.random.default_rng(0))
    assert isinstance(res, LearnResult) and res.bias_log is None
    for key in ARRAYS:
        np.testing.assert_array_equal(getattr(res, key), getattr(plain, key))
    assert res.champion == plain.champion


def test_bias_and_library_together_are_refused(env, library):
    with pytest.raises(ParameterError, match="not both"):
        learn_with_transfer(env, LearnParams(**SHAPE), np.random.default_rng(0),
                            bias=target(env), library=library)


@pytest.mark.slow
def test_a_zero_biasing_rate_leaves_the_learner_alone(env):
    p = LearnParams(**SHAPE, w_input=0.0)
    plain = learn(env, p, np.random.default_rng(1))
    res = learn_with_transfer(env, p, np.random.default_rng(1), bias=target(env))
    for key in ARRAYS:
        np.testing.assert_array_equal(getattr(res, key), getattr(plain, key))


@pytest.mark.slow
def test_a_full_biasing_rate_holds_every_learner_on_the_target(env):
    """lambda = 1, no decay: eq. 6.6 puts theta on theta_M after every step."""
    pi = target(env)
    res = learn_with_transfer(env, LearnParams(**SHAPE, w_input=1.0, w_decay=0.0),
                              np.random.default_rng(2), bias=pi)
    for theta in (res.theta_first, res.theta_final):
        np.testing.assert_allclose(theta, np.broadcast_to(pi.theta, theta.shape))


@pytest.mark.slow
def test_the_library_learner_matches_on_its_schedule_and_logs_every_decision(env, library):
    res = learn_with_transfer(env, LearnParams(**SHAPE, fqi_n_init=2, fqi_n_fqi=1),
                              np.random.default_rng(3), library=library)
    log = {k: np.asarray(v) for k, v in res.bias_log.items()}
    assert list(log) == list(BIAS_COLUMNS)
    steps_done = res.learn_steps.sum(axis=0).astype(int)
    ends = np.cumsum(res.learn_steps, axis=0)  # (cycles, L) steps done after each cycle
    for i in range(SHAPE["learners"]):
        mine = log["learner"] == i
        # "pow2": at learning steps 1, 2, 4, ... up to the learner's last (Alg. 6.1 step 7)
        expect = 2 ** np.arange(int(np.log2(steps_done[i])) + 1)
        assert log["step"][mine].tolist() == expect.tolist()
        # the cycle logged is the one whose learning episode took that step
        assert log["cycle"][mine].tolist() == np.searchsorted(ends[:, i], expect).tolist()
    assert log["biasing"].any()
    np.testing.assert_array_equal(log["lambda"] > 0, log["biasing"])
    assert (log["transition_model"][log["biasing"]] == "a").all()


@pytest.mark.slow
def test_biasing_and_the_library_work_on_the_linear_basis(env, library):
    """The basis for any dimension (docs/learner.md) carries transfer: eq. 6.6 pulls its
    unclamped theta onto a target whose mu leaves the action bounds, and the library
    learner matches, solves the world's FQI onto the learners' linear basis and biases."""
    basis = make_basis(LearnParams(basis="linear").resolve(env))
    pi = LinearPolicy(basis, np.array([[0.1], [2.0], [-0.3]]))  # d_s + 1 = 3 weights
    held = learn_with_transfer(env, LearnParams(**SHAPE, basis="linear", w_input=1.0,
                                                w_decay=0.0), np.random.default_rng(2), bias=pi)
    np.testing.assert_allclose(held.theta_final, np.broadcast_to(pi.theta,
                                                                 held.theta_final.shape))
    res = learn_with_transfer(env, LearnParams(**SHAPE, basis="linear", fqi_n_init=2,
                                               fqi_n_fqi=1), np.random.default_rng(3),
                              library=library)
    assert res.basis.kind == "linear" and res.theta_final.shape == (3, 3, 1)
    log = {k: np.asarray(v) for k, v in res.bias_log.items()}
    assert log["biasing"].any() and (log["transition_model"][log["biasing"]] == "a").all()
    assert np.isfinite(res.theta_final).all()
    assert not np.array_equal(res.theta_final, learn(
        env, LearnParams(**SHAPE, basis="linear"), np.random.default_rng(3)).theta_final)


def _numpy_loop(monkeypatch):
    """The transfer hooks without their compiled forms: the learner's numpy loop."""
    from armrl.transfer.augmented import Augmentation
    from armrl.transfer.biasing import Biasing

    monkeypatch.setattr(Augmentation, "compiled_step", lambda self: None)
    monkeypatch.setattr(Biasing, "compiled_step", lambda self: None)


WEIGHTS = ("theta_first", "theta_final", "theta_best", "theta_first_success", "critic_final",
           "critic_best")


@pytest.mark.parametrize("how", ["bias", "library", "library every:3", "bias critic"])
def test_the_compiled_transfer_learners_give_the_numpy_loops_results(env, library, how,
                                                                     monkeypatch):
    """The compiled episodes record, pause where matching is due, and pull (eq. 6.6) as
    the hooks do in the numpy loop: the same curves and decisions bit for bit, and the
    same weights up to the rounding of the deferred pull (an entry brought up to date in
    closed form, docs/learner.md): here within 1e-13 of the weights' largest (it
    printed at most 6e-15), the matching scores that read them within 1e-12."""
    from armrl.rl.learn import _compiled

    p = LearnParams(**{**SHAPE, "cycles": 4}, fqi_n_init=2, fqi_n_fqi=1, w_input=0.05,
                    schedule="every:3" if "every" in how else "pow2",
                    bias_critic="critic" in how)
    policy = target(env)
    if "critic" in how:
        policy = LinearPolicy(policy.basis, policy.theta,
                              {"w": np.full(policy.theta.shape, 0.1),
                               "v": np.full(policy.theta.shape[0], -0.2)})
    kwargs = {"bias": policy} if how.startswith("bias") else {"library": library}

    def run():
        return learn_with_transfer(env, p, np.random.default_rng(4), **kwargs)

    from armrl.transfer.biasing import Biasing

    assert _compiled(env, make_basis(p.resolve(env)), None, (Biasing(1, 0.1, 0.0),))
    fast = run()
    _numpy_loop(monkeypatch)
    slow = run()
    for key in (*ARRAYS, "critic_final", "critic_best"):
        a, b = getattr(fast, key), getattr(slow, key)
        for x, y in (zip(a.values(), b.values(), strict=True) if isinstance(a, dict)
                     else [(a, b)]):
            if key in WEIGHTS:
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-13 * np.abs(y).max())
            else:
                np.testing.assert_array_equal(x, y)
    assert fast.champion == slow.champion
    if "library" in how:
        for key, kind in BIAS_COLUMNS.items():  # the scores read the learners' weights
            same = np.testing.assert_allclose if kind is float else \
                np.testing.assert_array_equal
            same(np.asarray(fast.bias_log[key]), np.asarray(slow.bias_log[key]),
                 **({"rtol": 1e-12} if kind is float else {}))
        assert any(fast.bias_log["biasing"])


@pytest.mark.parametrize("w_input", [1.0, 0.9])
def test_a_pull_g_cannot_divide_by_stays_eager_and_gives_the_numpy_loops_bytes(
        env, monkeypatch, w_input):
    """lambda = 1 (w_input 1, no decay) makes the product of (1 - lambda) zero, and 0.9
    makes it underflow within an episode (0.1^500): the deferred pull cannot divide by
    it, so such learners keep the eager pull, bit for bit the numpy loop's."""
    p = LearnParams(**{**SHAPE, "cycles": 3}, w_input=w_input, w_decay=0.0)

    def run():
        return learn_with_transfer(env, p, np.random.default_rng(5), bias=target(env))

    fast = run()
    _numpy_loop(monkeypatch)
    slow = run()
    for key in ARRAYS:
        np.testing.assert_array_equal(getattr(fast, key), getattr(slow, key))
