"""Policies as artifacts (armrl.rl.policies): every kind loads from a fresh interpreter."""

import subprocess
import sys

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.params import FQIParams
from armrl.rl.policies import TreePolicy, load_policy, save_policy
from armrl.rl.rollout import sample_random


@pytest.mark.slow
def test_a_q_tree_policy_loads_without_importing_fqi(tmp_path):
    """A library's or a stage's load_policy must read pi_tree files whatever else the
    process imported: the registry may not depend on armrl.rl.fqi being imported."""
    env = make_env("arm", resistance=3.0, goal=0.0792)
    tr = sample_random(env, 200, np.random.default_rng(0))
    tr.r = env.outcome(tr.s, tr.a, tr.s2)[0]
    out = fitted_q_iteration(tr, env, FQIParams(n_init=1, n_fqi=1), np.random.default_rng(0))
    path = tmp_path / "pi_tree.joblib"
    save_policy(path, out.pi_tree)
    code = ("import sys\nfrom armrl.rl.policies import load_policy\n"
            f"p = load_policy({str(path)!r})\n"
            "assert type(p).__name__ == 'TreePolicy', type(p)\n"
            "assert 'armrl.rl.fqi' not in sys.modules\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    back = load_policy(path)
    assert isinstance(back, TreePolicy)
    np.testing.assert_array_equal(back.act(tr.s[:20]), out.pi_tree.act(tr.s[:20]))
