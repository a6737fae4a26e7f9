import numpy as np
import pytest
import yaml

from armrl.envs import make_env
from armrl.io.transitions import write_transitions
from armrl.pipeline import run
from armrl.report import curve_stats, make_report, plot_trajectories
from armrl.rl.rollout import sample_random


@pytest.mark.slow
def test_report_draws_curves_and_trajectories_of_a_run(tmp_path):
    doc = {
        "run": "r", "seed": 0, "domain": "arm", "artifacts": "artifacts",
        "tasks": [{"name": "k0", "params": {"resistance": 0.0, "goal": 0.0528}}],
        "stages": [
            {"name": "expert", "params": {"learners": 2, "cycles": 2, "eval_episodes": 1,
                                          "n": 200}},
            {"name": "learn", "params": {"learners": 3, "cycles": 3, "eval_episodes": 2,
                                         "start": "zero"}},
        ],
    }
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    assert run(tmp_path / "m.yaml").exit_code == 0
    files = make_report(tmp_path / "artifacts" / "r")
    names = sorted(p.name for p in files)
    assert names == ["index.html", "k0_curves.png", "k0_learn_trajectories.png"]
    assert all(p.stat().st_size > 1000 for p in files if p.suffix == ".png")
    page = (tmp_path / "artifacts/r/report/index.html").read_text()
    assert "k0_curves.png" in page and "learn: mean return over the last" in page
    cycles, median, q25, q75, mean = curve_stats(
        tmp_path / "artifacts/r/k0/learn/curve.parquet")
    assert cycles.tolist() == [0, 1, 2] and (q25 <= median).all() and (median <= q75).all()


@pytest.mark.parametrize(("domain", "params", "dt"), [
    ("arm", {}, 0.005), ("cartpole", {}, 0.02), ("mountaincar", {}, None),
    ("gym:Pendulum-v1", {}, 0.05),
])
def test_trajectory_time_axes_use_the_declared_time_step(tmp_path, domain, params, dt):
    if domain.startswith("gym:"):
        pytest.importorskip("gymnasium")
    env = make_env(domain, **params)
    path = tmp_path / "trajectories.parquet"
    write_transitions(path, sample_random(env, 40, np.random.default_rng(0), episode_steps=20))
    fig = plot_trajectories(path, None, domain)
    ax = fig.axes[0]
    x = np.concatenate([line.get_xdata() for line in ax.get_lines()])
    assert ax.get_xlabel() == ("step" if dt is None else "time (s)")
    np.testing.assert_allclose(x.max(), 19 * (1.0 if dt is None else dt))
