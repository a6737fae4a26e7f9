"""Item 2 (the edge part): non-finite parameters and step sizes are refused at the edge
in one line naming the field; a learner whose weights become non-finite is stopped and
reported, never kept as best; when every learner diverges the command fails naming the
step size to lower."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import ArmrlWarning, ParameterError
from armrl.rl.hooks import Hook
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from tests.reliability.helpers import assert_refused, invoke

ARM = ("--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792")
TINY = ("--learners", 2, "--cycles", 2, "--eval-episodes", 1, "--final-episodes", 2)


@pytest.mark.parametrize(("args", "culprits"), [
    (["sample", "--env", "arm", "--param", "resistance=inf", "--n", 10],
     ("parameter 'resistance'", "finite", "inf")),
    (["sample", "--env", "arm", "--param", "goal=-inf", "--n", 10], ("parameter 'goal'",)),
    (["sample", "--env", "arm", "--param", "goal=nan", "--n", 10], ("parameter 'goal'",)),
    (["sample", "--env", "cartpole", "--param", "pole_mass=1e999", "--n", 10],
     ("parameter 'pole_mass'", "finite")),
    (["learn", *ARM, *TINY, "--alpha-theta", "inf"], ("option --alpha-theta", "finite")),
    (["learn", *ARM, *TINY, "--alpha-w", "nan"], ("option --alpha-w",)),
    (["learn", *ARM, *TINY, "--sigma", "inf"], ("option --sigma", "finite")),
    (["learn", *ARM, *TINY, "--gamma", "-inf"], ("option --gamma",)),
    (["learn", *ARM, *TINY, "--w-input", "inf"], ("option --w-input",)),
], ids=["resistance-inf", "goal-minus-inf", "goal-nan", "pole-mass-overflow", "alpha-theta-inf",
        "alpha-w-nan", "sigma-inf", "gamma-minus-inf", "w-input-inf"])
def test_non_finite_options_refused_at_the_edge(tmp_path, args, culprits):
    out = tmp_path / ("out" if args[0] == "learn" else "out.parquet")
    assert_refused(invoke(*args, "-o", out), *culprits)
    assert not out.exists()


def test_gym_gamma_must_be_finite():
    pytest.importorskip("gymnasium")
    with pytest.raises(ParameterError, match="parameter 'gamma': expected a finite number"):
        make_env("gym:Pendulum-v1", gamma="inf")


MANIFEST = """\
run: demo
seed: 0
domain: arm
tasks:
  - name: a
    params: {{resistance: {resistance}, goal: 0.0528}}
stages:
  - name: learn
    params: {{learners: 2, cycles: 2, alpha_theta: {alpha}}}
"""


@pytest.mark.parametrize(("resistance", "alpha", "culprits"), [
    (".inf", "0.003", ("tasks[0].params", "parameter 'resistance'", "finite")),
    ("-.inf", "0.003", ("tasks[0].params", "parameter 'resistance'")),
    (".nan", "0.003", ("tasks[0].params", "parameter 'resistance'")),
    ("3.0", ".inf", ("stages[0].params", "parameter 'alpha_theta'", "finite")),
], ids=["resistance-inf", "resistance-minus-inf", "resistance-nan", "alpha-theta-inf"])
def test_non_finite_manifest_values_refused(tmp_path, resistance, alpha, culprits):
    m = tmp_path / "m.yaml"
    m.write_text(MANIFEST.format(resistance=resistance, alpha=alpha))
    for command in ("run", "status"):
        assert_refused(invoke(command, m), str(m), *culprits)
    assert not (tmp_path / "artifacts").exists()


@pytest.mark.parametrize(("steps", "culprit"), [
    (("--alpha-w", "1e6", "--alpha-theta", "10"), "lower alpha_w (--alpha-w; now 1e+06"),
    (("--alpha-v", "1e8"), "lower alpha_v (--alpha-v; now 1e+08"),
], ids=["critic", "baseline"])
def test_every_learner_diverging_fails_naming_the_step_size(tmp_path, steps, culprit):
    out = tmp_path / "out"
    line = assert_refused(invoke("learn", *ARM, *TINY, *steps, "-o", out),
                          "every learner diverged", "learner 0 at cycle", "learner 1 at cycle",
                          culprit)
    assert "nan" not in line.lower()
    assert not out.exists()


class Poison(Hook):
    """Makes one learner's critic NaN at the start of one cycle (a diverged learner)."""

    def __init__(self, learner: int, cycle: int) -> None:
        self.learner, self.cycle, self.agent = learner, cycle, None

    def on_start(self, agent) -> None:
        self.agent = agent

    def on_cycle(self, cycle: int) -> None:
        if cycle == self.cycle:
            self.agent.w[self.learner] = np.nan


def test_a_diverged_learner_is_stopped_reported_and_never_the_champion():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    params = LearnParams(learners=3, cycles=4, eval_episodes=1, final_episodes=2, basis="tabular")
    with pytest.warns(ArmrlWarning, match=r"learner 1 at cycle 2 \(1 of 3 learners\)"):
        res = learn(env, params, np.random.default_rng(0), hooks=(Poison(1, 2),))
    assert res.diverged_cycle.tolist() == [-1, 2, -1]
    assert res.champion["learner"] != 1 and res.champion["diverged"] == [[1, 2]]
    assert np.isnan(res.mean_return[2:, 1]).all() and np.isfinite(res.mean_return[:, [0, 2]]).all()
    assert np.isfinite(res.mean_return[:2, 1]).all()
    assert np.isfinite(res.best_policy().theta).all() and np.isfinite(res.theta_final).all()
    assert not res.zero_success[2:, 1].any()


def test_no_divergence_no_warning_and_no_record():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    params = LearnParams(learners=2, cycles=2, eval_episodes=1, final_episodes=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ArmrlWarning)
        res = learn(env, params, np.random.default_rng(0))
    assert "diverged" not in res.champion and (res.diverged_cycle == -1).all()


def test_the_cli_prints_a_partial_divergence_as_one_warning_line(tmp_path, monkeypatch):
    import armrl.rl.learn as plain

    real = plain.learn

    def poisoned(env, params, rng, reward=None, hooks=(), progress=None):
        return real(env, params, rng, reward=reward, hooks=(*hooks, Poison(0, 1)),
                    progress=progress)

    monkeypatch.setattr(plain, "learn", poisoned)
    result = invoke("learn", *ARM, *TINY, "-o", tmp_path / "out")
    assert result.exit_code == 0, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("armrl: warning: weights non-finite: "
                                                   "learner 0 at cycle 1 (1 of 2 learners)")
    assert (tmp_path / "out" / "policy_best.joblib").exists()


def test_a_repeated_param_is_refused_not_silently_the_last(tmp_path):
    result = invoke("sample", "--env", "arm", "--param", "goal=0.05", "--param", "goal=0.1",
                    "--n", 10, "-o", tmp_path / "never.parquet")
    assert_refused(result, "--param goal: given twice", "'0.05'", "'0.1'")
    assert not (tmp_path / "never.parquet").exists()


def test_a_scheduler_without_the_dask_backend_is_refused_not_ignored(tmp_path):
    manifest = tmp_path / "m.yaml"
    manifest.write_text("run: r\nseed: 0\ndomain: arm\ntasks:\n  - name: t\nstages:\n"
                        "  - name: random\n    uses: sample\n    params: {n: 10}\n")
    assert_refused(invoke("run", manifest, "--scheduler", "tcp://127.0.0.1:1"),
                   "--scheduler", "--backend dask")
    assert not (tmp_path / "artifacts").exists()


def test_a_policy_of_nan_weights_is_refused_by_sample_with_nothing_written(tmp_path):
    """Before, `sample --policy` wrote NaN transitions (exit 0) that no reader accepts."""
    policy = arm_policy(tmp_path / "nan.joblib", float("nan"))
    out = tmp_path / "rollouts.parquet"
    assert_refused(invoke("sample", "--env", "arm", "--policy", policy, "--n", 50, "-o", out),
                   str(policy), "non-finite action")
    assert not out.exists()


def test_a_huge_sigma_is_named_when_the_learners_diverge(tmp_path):
    """Before, --sigma 1e300 was blamed on --alpha-w (only step sizes were candidates)."""
    result = invoke("learn", "--env", "arm", "--sigma", "1e300", "--learners", 2, "--cycles", 2,
                    "--eval-episodes", 1, "--final-episodes", 1, "-o", tmp_path / "out")
    line = assert_refused(result, "every learner diverged", "lower sigma (--sigma")
    assert "alpha" not in line


@pytest.mark.parametrize("command", ["learn", "fqi"])
def test_a_billion_tilings_are_refused_before_any_allocation(tmp_path, command):
    """Before, --tilings 1e9 had the kernel kill learn and fqi: the tile basis's own
    tables (T x d_s) were allocated before any memory estimate."""
    samples = tmp_path / "s.parquet"
    assert invoke("sample", "--env", "arm", "--n", 50, "-o", samples).exit_code == 0
    args = (["learn", "--env", "arm"] if command == "learn" else ["fqi", "--samples", samples])
    assert_refused(invoke(*args, "--tilings", 10**9, "-o", tmp_path / "out"),
                   "--tilings 1000000000", "GiB")
    assert not (tmp_path / "out").exists()


def test_a_trillion_evaluation_episodes_are_refused_before_running(tmp_path):
    """Before, `evaluate --episodes 1e12` ran on (its results alone would take 24 TB)."""
    policy = arm_policy(tmp_path / "zero.joblib", 0.0)
    assert_refused(invoke("evaluate", "--env", "arm", "--policy", policy, "--episodes",
                          10**12), "--episodes 1000000000000", "GiB")


def test_a_billion_tree_ensemble_is_refused_before_any_fit(tmp_path):
    """Before, `fqi --ensemble 1e9` ran on."""
    samples = tmp_path / "s.parquet"
    assert invoke("sample", "--env", "arm", "--n", 200, "-o", samples).exit_code == 0
    assert_refused(invoke("fqi", "--samples", samples, "--ensemble", 10**9, "-o",
                          tmp_path / "fqi"), "--ensemble 1000000000", "GiB")
    assert not (tmp_path / "fqi").exists()


def test_a_trillion_fqi_iterations_are_refused_before_any_fit(tmp_path):
    """Before, `fqi --n-init 1e12` ran on (about 0.1 s an iteration: 3,000 years)."""
    samples = tmp_path / "s.parquet"
    assert invoke("sample", "--env", "arm", "--n", 200, "-o", samples).exit_code == 0
    assert_refused(invoke("fqi", "--samples", samples, "--n-init", 10**12, "-o",
                          tmp_path / "fqi"), "--n-init 1000000000000", "days", "a month")
    assert not (tmp_path / "fqi").exists()
    ok = invoke("fqi", "--samples", samples, "--n-init", 2, "--n-fqi", 1, "-o",
                tmp_path / "ok")
    assert ok.exit_code == 0, ok.output


@pytest.mark.parametrize("option", ["--eval-episodes", "--final-episodes"])
def test_a_billion_evaluation_episodes_per_learner_are_refused_naming_the_option(tmp_path,
                                                                                 option):
    """Before, `learn --eval-episodes 1e9` ended in the generic 'out of memory'."""
    result = invoke("learn", "--env", "arm", option, 10**10, "-o", tmp_path / "out")
    assert_refused(result, f"{option} 10000000000", "evaluation episodes", "GiB")
    assert not (tmp_path / "out").exists()


def arm_policy(path, weight: float):
    """A linear policy artifact of the arm's default basis, every weight ``weight``."""
    import numpy as np

    from armrl.envs import make_env
    from armrl.io.provenance import of_env
    from armrl.rl.basis import make_basis
    from armrl.rl.params import DPGParams
    from armrl.rl.policies import LinearPolicy, save_policy

    env = make_env("arm")
    basis = make_basis(DPGParams().resolve(env))
    save_policy(path, LinearPolicy(basis, np.full((basis.n_features, 1), weight)), {},
                of_env(env))
    return path
