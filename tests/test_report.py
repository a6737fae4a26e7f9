import yaml

from armrl.pipeline import run
from armrl.report import curve_stats, make_report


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
