"""The model-augmented learner (armrl.transfer.augmented): lambda across matches, the log."""

import numpy as np
import pytest

import armrl.transfer.augmented as augmented
from armrl.envs import make_env
from armrl.models.library import Entry
from armrl.models.matching import Match
from armrl.rl.basis import TabularBasis
from armrl.rl.dpg import CopdacQ
from armrl.rl.hooks import LearnStep
from armrl.rl.params import FQIParams
from armrl.transfer import BIAS_COLUMNS
from armrl.transfer.biasing import Biasing, lambda_schedule

W_IN, W_DECAY = 0.1, 0.01
BASIS = TabularBasis((-0.02, -0.5), (0.15, 0.5), (3, 3))


def one_learner():
    return CopdacQ(BASIS, 1, np.array([-1.0]), np.array([1.0]), gamma=0.99, alpha_theta=0.0,
                   alpha_w=0.0, alpha_v=0.0)


def scripted(monkeypatch, keys):
    """An Augmentation of one learner whose matching returns ``keys`` in turn (None: a
    rejection), each matched pair solved to its own constant theta_M (cached)."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    aug = augmented.Augmentation(env, library=None, biasing=Biasing(1, W_IN, W_DECAY),
                                 fqi=FQIParams(), schedule=("every", 10),
                                 rng=np.random.default_rng(0), evidence="models")
    aug.on_start(one_learner())
    thetas = {}
    for key in keys:
        if key is not None:
            thetas.setdefault((key, "r"), np.full((BASIS.n_features, 1), float(len(thetas))))
    aug.cache.update(thetas)
    answers = iter(keys)

    def fake_match(lib, batch, admissible=None, vouched=()):
        key = next(answers)
        if key is None:
            return Match(None, None)
        return Match(Entry(key, "transition", 10), Entry("r", "reward", 10))

    monkeypatch.setattr(augmented, "match", fake_match)
    return aug


def a_step(d_s=2):
    one = np.ones(1, bool)
    return LearnStep(np.zeros((1, d_s)), np.zeros((1, 1)), np.zeros(1), np.zeros((1, d_s)),
                     np.zeros(1, bool), one)


def run_steps(aug, n):
    """``n`` learning steps of the one learner: the augmentation hook, then the biasing."""
    agent = one_learner()
    lams = []
    for _ in range(n):
        aug.on_step(a_step(), agent)
        lams.append(float(aug.biasing.apply(agent.theta, np.ones(1, bool))[0]))
    return np.array(lams)


def test_a_new_match_restarts_lambda_and_a_returning_one_resumes(monkeypatch):
    # matching at steps 10, 20, 30, 40, 50: A, rejected, A again, B (new), A again
    aug = scripted(monkeypatch, ["A", None, "A", "B", "A"])
    lams = run_steps(aug, 59)
    step = np.arange(1, 60)
    expect = np.zeros(59)
    a1, a2, a3 = (step >= 10) & (step < 20), (step >= 30) & (step < 40), step >= 50
    b = (step >= 40) & (step < 50)
    # A: first chosen at step 10, its lambda at step t is lambda_(t - 10 + 1) ...
    for part in (a1, a2, a3):
        expect[part] = lambda_schedule(step[part] - 10 + 1, W_IN, W_DECAY)
    expect[b] = lambda_schedule(step[b] - 40 + 1, W_IN, W_DECAY)  # ... B is new: from 1
    np.testing.assert_allclose(lams, expect)
    assert lams[:9].sum() == 0 and lams[19:29].sum() == 0  # none before, none while rejected
    assert lams[29] < W_IN and lams[39] == pytest.approx(W_IN)


def test_the_log_gives_the_lambda_of_the_next_step(monkeypatch):
    aug = scripted(monkeypatch, ["A", None, "A"])
    lams = run_steps(aug, 31)
    log = aug.log
    assert log["biasing"] == [True, False, True]
    assert log["lambda"][0] == pytest.approx(lams[9]) and log["lambda"][1] == 0.0
    assert log["lambda"][2] == pytest.approx(lams[29])


def test_own_reward_labels_the_matched_samples_and_solves_once_per_transition(monkeypatch):
    from armrl.io.transitions import Transitions
    from armrl.rl.policies import LinearPolicy

    env = make_env("arm", resistance=3.0, goal=0.0726)
    basis = BASIS
    s = np.random.default_rng(0).uniform(size=(6, 2))
    stored = Transitions(episode=np.zeros(6), step=np.arange(6), s=s, a=np.zeros((6, 1)),
                         s2=s, r=np.full(6, np.nan), terminated=np.zeros(6, bool),
                         truncated=np.zeros(6, bool), state_names=env.state_names,
                         action_names=env.action_names)

    class Lib:  # only the stored samples: the reward model must not be used
        def samples(self, entry):
            return stored

    labels = []

    def fake_fqi(samples, env, params, rng, reward=None):
        labels.append(reward)
        return type("R", (), {"pi_linear": LinearPolicy(basis, np.ones((9, 1)))})()

    monkeypatch.setattr(augmented, "fitted_q_iteration", fake_fqi)
    aug = augmented.Augmentation(env, library=Lib(), biasing=Biasing(1, 0.1, 0.0),
                                 fqi=FQIParams(), schedule=("every", 10),
                                 rng=np.random.default_rng(0),
                                 own_reward=lambda tr: 10 * tr.s[:, 0])
    aug.on_start(one_learner())
    for reward_model in ("r1", "r2"):  # another reward model: the same own-reward world
        theta = aug._solve(Match(Entry("A", "transition", 6), Entry(reward_model, "reward", 6)))
        assert theta.shape == (9, 1)
    assert len(labels) == 1 and np.allclose(labels[0], 10 * s[:, 0])
    assert list(aug.cache) == [("A", "own")]


def test_the_log_has_the_bias_columns_and_stage_learn_writes_those(monkeypatch):
    """The columns of bias.parquet are defined once (armrl.transfer.BIAS_COLUMNS)."""
    import inspect

    import armrl.stages.learn as stage

    aug = scripted(monkeypatch, ["A"])
    run_steps(aug, 10)
    assert list(aug.log) == list(BIAS_COLUMNS) and len(aug.log["step"]) == 1
    source = inspect.getsource(stage.write_learn_outputs)
    assert "from armrl.transfer import BIAS_COLUMNS" in source and "BIAS_COLUMNS[k]" in source


def test_only_the_learners_that_took_a_step_record_it_and_the_record_grows():
    env = make_env("arm", resistance=3.0, goal=0.0726)
    rec = augmented.Recorded(env, 2, capacity=2)
    for t in range(5):
        s = np.full((2, 2), float(t))
        active = np.array([True, t % 2 == 0])
        rec.add(LearnStep(s, s[:, :1], np.full(2, -t), s + 1, np.zeros(2, bool), active),
                np.flatnonzero(active))
    assert rec.steps.tolist() == [5, 3] and rec.capacity == 8
    first, second = rec.batch(0), rec.batch(1)
    assert first.s[:, 0].tolist() == [0, 1, 2, 3, 4] and first.r.tolist() == [0, -1, -2, -3, -4]
    assert second.s[:, 0].tolist() == [0, 2, 4]
    np.testing.assert_array_equal(second.s2, second.s + 1)


def test_a_fixed_reward_match_biases_toward_the_stored_policy_if_one_was_kept(monkeypatch):
    from armrl.rl.policies import LinearPolicy

    kept = LinearPolicy(BASIS, np.full((BASIS.n_features, 1), 0.5))
    monkeypatch.setattr(augmented, "stored_policy",
                        lambda lib, entry: kept if entry.name == "kept" else None)
    aug = augmented.Augmentation(make_env("arm", resistance=3.0, goal=0.0726), library=None,
                                 biasing=Biasing(1, 0.1, 0.0), fqi=FQIParams(),
                                 schedule=("every", 10), rng=np.random.default_rng(0))
    aug.on_start(one_learner())
    theta = aug._solve(Match(Entry("kept", "transition", 6, policy=True), None))
    np.testing.assert_array_equal(theta, kept.theta)
    assert aug._solve(Match(Entry("bare", "transition", 6), None)) is None
    assert list(aug.cache) == [("kept", None), ("bare", None)]


def test_theta_m_stored_biases_toward_the_kept_policy_and_fqi_solves_the_rest(monkeypatch):
    from armrl.rl.policies import LinearPolicy

    kept = LinearPolicy(BASIS, np.full((BASIS.n_features, 1), 0.5))
    monkeypatch.setattr(augmented, "stored_policy", lambda lib, entry: kept)
    monkeypatch.setattr(augmented.Augmentation, "_fqi",
                        lambda self, found: np.full((BASIS.n_features, 1), -0.25))
    make = lambda stored: augmented.Augmentation(  # noqa: E731
        make_env("arm", resistance=3.0, goal=0.0726), library=None,
        biasing=Biasing(1, 0.1, 0.0), fqi=FQIParams(), schedule=("every", 10),
        rng=np.random.default_rng(0), stored=stored)
    with_policy = Match(Entry("kept", "transition", 6, policy=True), Entry("r", "reward", 6))
    without = Match(Entry("bare", "transition", 6), Entry("r", "reward", 6))
    aug = make(stored=True)
    aug.on_start(one_learner())
    np.testing.assert_array_equal(aug._solve(with_policy), kept.theta)
    assert (aug._solve(without) == -0.25).all()  # no kept policy: FQI as Alg. 6.1
    thesis = make(stored=False)
    thesis.on_start(one_learner())
    assert (thesis._solve(with_policy) == -0.25).all()


def test_only_sources_whose_goal_evidence_accepted_lift_the_reward_veto(monkeypatch):
    """evidence "demonstrations": a source the task's demonstrations (or the learner's
    own terminations) accepted is vouched for; without any such evidence, none is."""
    from armrl.models import DemonstrationModel

    class Lib:
        def __init__(self):
            self.entries = {k: [Entry("near", k, 5)]
                            for k in ("transition", "reward", "demonstration")}

        def model(self, entry):
            return DemonstrationModel((0.07, 0.0), (0.007, 0.01), 2.0, 10, {})

    seen = []
    monkeypatch.setattr(augmented, "match", lambda lib, batch, admissible=None, vouched=():
                        seen.append((set(admissible), set(vouched))) or Match(None, None))
    from tests.straight_demos import episodes

    for demos, vouched in ((None, set()), (episodes([0.07, 0.071]), {"near"})):
        aug = augmented.Augmentation(make_env("arm", resistance=3.0, goal=0.0726),
                                     library=Lib(), biasing=Biasing(1, 0.1, 0.0),
                                     fqi=FQIParams(), schedule=("every", 1),
                                     rng=np.random.default_rng(0), demos=demos)
        aug.on_start(one_learner())
        aug.on_step(a_step(), one_learner())
        assert seen[-1] == ({"near"}, vouched)
