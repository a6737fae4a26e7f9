"""The thesis's matching (f_CDF score, transition and reward lists alone) makes the same
decisions as before the demonstration evidence and the Gaussian score existed.

data/thesis_decisions.json was written by the code of commit 25667d3 (before either
existed) on this very case: three matches of a two-task library and the bias log of
three library learners."""

import json
from pathlib import Path

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.models import ModelParams, NewModel, add_models, create_library, fit_model, match
from armrl.rl.params import LearnParams
from armrl.rl.rollout import sample_random
from armrl.transfer import learn_with_transfer

BEFORE = json.loads((Path(__file__).parent / "data" / "thesis_decisions.json").read_text())
THESIS = ModelParams(max_depth=2, score="f_cdf")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    new = []
    for name, k in (("k0", 0.0), ("k3", 3.0)):
        env = make_env("arm", resistance=k, goal=0.0792)
        tr = sample_random(env, 600, np.random.default_rng(int(k)))
        tr.r = env.outcome(tr.s, tr.a, tr.s2)[0]
        new += [NewModel(name, fit_model(tr, kind, THESIS), tr)
                for kind in ("transition", "reward")]
    lib, _ = add_models(create_library(tmp_path_factory.mktemp("lib") / "lib"), new)
    return lib


def test_matches_are_those_of_before(library):
    env = make_env("arm", resistance=3.0, goal=0.0792)
    for seed in range(3):
        b = sample_random(env, 300, np.random.default_rng(10 + seed))
        b.r = env.outcome(b.s, b.a, b.s2)[0]
        m = match(library, b)
        key, *numbers = BEFORE[f"match{seed}"]
        assert list(m.key) == key
        np.testing.assert_allclose([m.transition_score, m.reward_score, m.transition_margin,
                                    m.reward_margin], numbers, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_a_library_learner_decides_as_before(library):
    env = make_env("arm", resistance=3.0, goal=0.0792)
    params = LearnParams(learners=3, cycles=3, eval_episodes=2, final_episodes=2,
                         fqi_n_init=2, fqi_n_fqi=1, basis="tabular", evidence="models",
                         theta_m="fqi", bias_critic=False, w_input=0.01)
    res = learn_with_transfer(env, params, np.random.default_rng(0), library=library)
    for column, before in BEFORE["log"].items():
        now = res.bias_log[column]
        if isinstance(before[0], float):
            np.testing.assert_allclose(np.array(now, float), np.array(before, float),
                                       rtol=1e-12, atol=1e-12, err_msg=column)
        else:
            assert [v.item() if hasattr(v, "item") else v for v in now] == before, column
    assert float(res.theta_final.sum()) == pytest.approx(BEFORE["theta_final_sum"], rel=1e-12)
