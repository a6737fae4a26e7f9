"""The library learner biases only toward a source that every list accepts
(docs/design.md §10.8): a source the demonstrations reject is never a candidate."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.models import (
    ModelParams,
    NewModel,
    add_models,
    create_library,
    fit_demonstration_model,
    fit_model,
)
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import sample_random
from armrl.transfer import learn_with_transfer
from tests.straight_demos import episodes

SHAPE = {"learners": 2, "cycles": 2, "eval_episodes": 2, "final_episodes": 2,
         "fqi_n_init": 2, "fqi_n_fqi": 1}


@pytest.fixture(scope="module")
def env():
    return make_env("arm", resistance=3.0, goal=0.0792)


@pytest.fixture(scope="module")
def library(tmp_path_factory, env):
    """The target task's own transition and reward models, but demonstrations that
    ended at 0.02 m, far from the target's goal."""
    tr = sample_random(env, 600, np.random.default_rng(5))
    tr.r = env.outcome(tr.s, tr.a, tr.s2)[0]
    new = [NewModel("src", fit_model(tr, kind, ModelParams(max_depth=2)), tr)
           for kind in ("transition", "reward")]
    demos = episodes([0.019, 0.021], steps=20)
    new.append(NewModel("src", fit_demonstration_model(demos, 0.1, 2.0), demos))
    lib, _ = add_models(create_library(tmp_path_factory.mktemp("lib") / "lib"), new)
    return lib


@pytest.mark.slow
def test_a_source_the_demonstrations_reject_is_never_biased_toward(env, library):
    target_demos = episodes([0.079, 0.0795], steps=20)
    res = learn_with_transfer(env, LearnParams(**SHAPE), np.random.default_rng(0),
                              library=library, expert=target_demos)
    log = res.bias_log
    assert log["step"] and not any(log["biasing"])
    assert set(log["admissible"]) == {0} and set(log["source"]) == {"src"}
    assert max(log["demonstration_margin"]) < 0
    assert set(log["transition_model"]) == {""}
    plain = learn(env, LearnParams(**SHAPE), np.random.default_rng(0))
    np.testing.assert_array_equal(res.theta_final, plain.theta_final)  # no pull at all


@pytest.mark.slow
def test_the_same_source_is_matched_on_the_models_alone(env, library):
    """evidence="models" (Alg. 6.3): the transition and reward lists accept it."""
    res = learn_with_transfer(env, LearnParams(**SHAPE, evidence="models"),
                              np.random.default_rng(0), library=library,
                              expert=episodes([0.079, 0.0795], steps=20))
    assert any(res.bias_log["biasing"]) and set(res.bias_log["admissible"]) == {-1}


@pytest.mark.slow
def test_demonstrations_admit_a_source_until_the_learners_own_terminations_reject_it(
        env, library):
    """Demonstrations that end at the source's 0.02 m admit it; once a learner's own
    episodes terminate (at the target's goal, 0.0792 m), they reject it for that learner."""
    res = learn_with_transfer(env, LearnParams(**SHAPE), np.random.default_rng(0),
                              library=library, expert=episodes([0.02, 0.0202], steps=20))
    log = {k: np.asarray(v) for k, v in res.bias_log.items()}
    assert (log["demonstration_margin"] > 0).all()
    before = np.isnan(log["ends_margin"])
    assert before.any() and (~before).any()  # seed 0: both learners reach the goal
    assert (log["admissible"][before] == 1).all() and log["biasing"][before].any()
    assert (log["ends_margin"][~before] < 0).all()
    assert (log["admissible"][~before] == 0).all() and not log["biasing"][~before].any()
