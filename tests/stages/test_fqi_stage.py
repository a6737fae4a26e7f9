import json

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.tables import read_table
from armrl.pipeline import run
from armrl.rl.params import FQIParams


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def test_fqi_command_writes_both_policies_that_evaluate_accepts(tmp_path):
    env = ["--env", "arm", "--param", "resistance=0.5", "--param", "goal=0.1081"]
    invoke("sample", *env, "--n", 600, "-o", tmp_path / "random.parquet")
    result = invoke("fqi", "--samples", tmp_path / "random.parquet", "--reward", "true",
                    "--n-init", 3, "--n-fqi", 2, "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    cols, meta = read_table(tmp_path / "fqi/iterations.parquet",
                            required=("phase", "bellman_residual", "changed"))
    assert list(cols["phase"]) == ["init"] * 3 + ["fqi"] * 3
    summary = json.loads((tmp_path / "fqi/summary.json").read_text())
    assert summary["transitions"] == 600 and summary["gamma"] == 0.99
    for name in ("pi_tree", "pi_linear"):
        ev = invoke("evaluate", *env, "--policy", tmp_path / f"fqi/{name}.joblib",
                    "--episodes", 3, "--json")
        assert ev.exit_code == 0 and "mean_return" in json.loads(ev.output)
        smp = invoke("sample", *env, "--policy", tmp_path / f"fqi/{name}.joblib", "--n", 50,
                     "-o", tmp_path / f"{name}.parquet")
        assert smp.exit_code == 0


def test_fqi_linearises_onto_the_basis_its_options_name(tmp_path):
    invoke("sample", "--env", "arm", "--n", 300, "-o", tmp_path / "random.parquet")
    result = invoke("fqi", "--samples", tmp_path / "random.parquet", "--n-init", 1,
                    "--n-fqi", 1, "--basis", "tiles", "--tilings", 4, "--bins", "6,5",
                    "-o", tmp_path / "fqi", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert (summary["basis"], summary["bins"], summary["tilings"]) == ("tiles", [6, 5], 4)
    from armrl.rl.policies import load_policy

    policy = load_policy(tmp_path / "fqi/pi_linear.joblib")
    assert policy.basis.kind == "tiles" and policy.basis.n_features == 4 * 7 * 6
    bad = invoke("fqi", "--samples", tmp_path / "random.parquet", "--tilings", 0,
                 "-o", tmp_path / "bad")
    assert bad.exit_code == 2 and "--tilings" in bad.stderr and not (tmp_path / "bad").exists()


def test_fqi_refuses_unknown_own_rewards_and_recomputes_the_true_ones_by_default(tmp_path):
    invoke("sample", "--env", "arm", "--n", 100, "-o", tmp_path / "t.parquet")
    table = pq.read_table(tmp_path / "t.parquet")
    import pyarrow as pa

    col = table.column_names.index("r")
    table = table.set_column(col, "r", pa.array([None] * 100, pa.float64()))
    pq.write_table(table, tmp_path / "demos.parquet")
    result = invoke("fqi", "--samples", tmp_path / "demos.parquet", "--reward", "own",
                    "-o", tmp_path / "f")
    assert result.exit_code == 2 and "row 0, column 'r': unknown reward" in result.stderr
    assert not (tmp_path / "f").exists()
    for reward in (["--reward", "true"], []):  # the true reward is the default
        again = invoke("fqi", "--samples", tmp_path / "demos.parquet", *reward,
                       "--n-init", 1, "--n-fqi", 0, "-o", tmp_path / "f", "--json")
        assert again.exit_code == 0, again.output
        assert json.loads(again.stdout)["transitions"] == 100


def test_fqi_as_a_manifest_stage(tmp_path):
    doc = {"run": "f", "seed": 0, "domain": "cartpole", "artifacts": "artifacts",
           "tasks": [{"name": "m1", "params": {"pole_mass": 1.0}}],
           "stages": [{"name": "random", "uses": "sample", "params": {"n": 500}},
                      {"name": "fqi", "params": {"n_init": 2, "n_fqi": 1},
                       "inputs": {"samples": "random.transitions"}},
                      {"name": "check", "uses": "evaluate", "params": {"episodes": 5},
                       "inputs": {"policy": "fqi.pi_linear"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.ran == ["m1/random", "m1/fqi", "m1/check"], report.failed
    np.testing.assert_equal(run(tmp_path / "m.yaml").ran, [])


def test_fqi_command_takes_the_split_and_rule_and_records_them(tmp_path):
    from armrl.errors import ParameterError
    from armrl.rl.policies import load_policy
    from armrl.stages import STAGES, command_context

    def fqi(out, **values):
        ctx = command_context(STAGES["fqi"], {"n_init": 2, "n_fqi": 1, **values},
                              {"samples": (str(tmp_path / "r.parquet"),), "reward": "true"},
                              output=str(out))
        return STAGES["fqi"].run(ctx)

    invoke("sample", "--env", "cartpole", "--n", 300, "-o", tmp_path / "r.parquet")
    fqi(tmp_path / "f", split="ternary", rule="midpoint")
    pi = load_policy(tmp_path / "f/pi_tree.joblib")
    assert pi.rule == "midpoint" and pi.leaf_action is not None
    fqi(tmp_path / "g")
    assert load_policy(tmp_path / "g/pi_tree.joblib").rule == "data"
    with pytest.raises(ParameterError, match="split"):
        fqi(tmp_path / "h", split="quaternary")
    assert not (tmp_path / "h").exists()


def test_a_pi_linear_basis_too_large_to_fill_is_refused_before_the_fits(tmp_path):
    """pi_linear on 8 x 100,001^2 tiles cannot be filled: one line naming the options,
    before any Q-tree is fitted (the fits would be lost with it)."""
    from tests.reliability.helpers import assert_refused

    invoke("sample", "--env", "arm", "--n", 300, "-o", tmp_path / "random.parquet")
    result = invoke("fqi", "--samples", tmp_path / "random.parquet", "--bins", "100000,100000",
                    "--n-init", 1000, "-o", tmp_path / "fqi")
    assert_refused(result, "pi_linear on", "--bins")
    assert not (tmp_path / "fqi").exists()


def test_fqi_with_histogram_split_search_is_the_bins_tree_and_refuses_what_it_cannot_do(
        tmp_path):
    """``--split-search hist`` grows the Q-trees from binned features (docs/fqi.md): the
    same Q-trees as the exact search on the same global bins, recorded in the sidecar; a
    ternary split or an ensemble is refused in one line before any work."""
    from armrl.io.transitions import read_transitions
    from armrl.rl.fqi import fitted_q_iteration
    from armrl.rl.params import FQIParams
    from armrl.stages.samples import samples_env

    samples = tmp_path / "random.parquet"
    invoke("sample", "--env", "arm", "--n", 500, "-o", samples)
    result = invoke("fqi", "--samples", samples, "--n-init", 2, "--n-fqi", 2,
                    "--split-search", "hist", "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    sidecar = json.loads((tmp_path / "fqi/pi_tree.joblib.json").read_text())
    assert sidecar["params"]["split_search"] == "hist"
    default = invoke("fqi", "--samples", samples, "--n-init", 1, "--n-fqi", 0,
                     "-o", tmp_path / "exact")
    assert default.exit_code == 0
    assert "split_search" not in json.loads(
        (tmp_path / "exact/pi_tree.joblib.json").read_text())["params"]

    tr = read_transitions(samples)
    env = samples_env(tr)
    hist = fitted_q_iteration(tr, env, FQIParams(n_init=2, n_fqi=2, split_search="hist"),
                              np.random.default_rng(0))
    from armrl.rl import fqi as fqi_module
    from armrl.trees import TreeParams

    def bins(**kwargs):  # the exact search, restricted to the same global bins
        return TreeParams(**{**kwargs, "split_search": "exact", "thresholds": "bins"})

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(fqi_module, "TreeParams", bins)
        exact = fitted_q_iteration(tr, env, FQIParams(n_init=2, n_fqi=2, split_search="hist"),
                                   np.random.default_rng(0))
    assert exact.model.params["thresholds"] == "bins" and "split_search" not in \
        exact.model.params
    np.testing.assert_array_equal(hist.model.feature, exact.model.feature)
    np.testing.assert_allclose(hist.model.threshold, exact.model.threshold)
    np.testing.assert_allclose(hist.pi_linear.theta, exact.pi_linear.theta, atol=1e-12)

    for extra, message in ((["--split", "ternary"], "needs --split binary"),
                           (["--ensemble", 3], "give --ensemble 1")):
        bad = invoke("fqi", "--samples", samples, "--split-search", "hist", *extra,
                     "-o", tmp_path / "bad")
        assert bad.exit_code == 2 and message in bad.stderr and "Traceback" not in bad.output
        assert not (tmp_path / "bad").exists()


def test_an_ensemble_over_several_action_dimensions_runs_and_refuses_the_uniform_rule(tmp_path):
    """A reach in the plane has two forces: the ensemble's greedy action is a coordinate-wise
    maximum (docs/design.md §6.5), which needs the midpoint rule, refused before any fit."""
    env = ["--env", "reach", "--param", "goal=0.06,0.03"]
    assert invoke("sample", *env, "--n", 300, "-o", tmp_path / "r.parquet").exit_code == 0
    fqi = ["fqi", "--samples", tmp_path / "r.parquet", "--ensemble", 3, "--n-init", 1,
           "--n-fqi", 2]
    result = invoke(*fqi, "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    ev = invoke("evaluate", *env, "--policy", tmp_path / "fqi/pi_tree.joblib", "--episodes", 2,
                "--json")
    assert ev.exit_code == 0 and "mean_return" in json.loads(ev.output)
    refused = invoke(*fqi, "--rule", "uniform", "-o", tmp_path / "fqi_uniform")
    assert refused.exit_code == 2 and "--rule uniform" in refused.stderr
    assert not (tmp_path / "fqi_uniform").exists()


def test_fqi_jobs_default_to_the_cores_and_are_recorded_nowhere(tmp_path):
    """-j changes how fast, never what: the artifacts of -j 1 and of the default are equal
    byte for byte, and no record names the threads."""
    env = ["--env", "mountaincar"]
    assert invoke("sample", *env, "--n", 400, "-o", tmp_path / "r.parquet").exit_code == 0
    fqi = ["fqi", "--samples", tmp_path / "r.parquet", "--ensemble", 3, "--n-init", 2,
           "--n-fqi", 2]
    for name, extra in (("one", ["-j", 1]), ("default", [])):
        result = invoke(*fqi, *extra, "-o", tmp_path / name)
        assert result.exit_code == 0, result.output
    for f in sorted(p.name for p in (tmp_path / "one").iterdir()):
        assert (tmp_path / "one" / f).read_bytes() == (tmp_path / "default" / f).read_bytes(), f
    assert "n_jobs" not in (tmp_path / "default/pi_tree.joblib.json").read_text()
    assert FQIParams().n_jobs is None
