import numpy as np
import pytest
import yaml

from armrl.envs import make_env
from armrl.errors import InputDataError
from armrl.io.transitions import write_transitions
from armrl.pipeline import run
from armrl.report import curve_stats, make_report, plot_paths, plot_trajectories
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
    assert len(make_report(tmp_path / "artifacts" / "r")) == 3  # its own folder again: fine
    user = tmp_path / "notes"
    user.mkdir()
    (user / "k0_curves.png").write_text("mine")
    with pytest.raises(InputDataError, match="is not an armrl report folder"):
        make_report(tmp_path / "artifacts" / "r", user)
    assert [p.name for p in user.iterdir()] == ["k0_curves.png"]
    assert (user / "k0_curves.png").read_text() == "mine"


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


@pytest.mark.parametrize("goal", [(0.06, 0.03), (0.06, 0.03, -0.02)])
def test_a_reach_path_is_drawn_in_the_plane_or_as_three_projections(tmp_path, goal):
    env = make_env("reach", goal=goal)
    path = tmp_path / "trajectories.parquet"
    tr = sample_random(env, 60, np.random.default_rng(0), episode_steps=20)
    write_transitions(path, tr)
    demos = tmp_path / "demos.parquet"
    write_transitions(demos, sample_random(env, 40, np.random.default_rng(1), episode_steps=20))
    fig = plot_paths(path, demos, "reach")
    pairs = [("x", "y")] if len(goal) == 2 else [("x", "y"), ("x", "z"), ("y", "z")]
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes] == [
        (f"{a} (m)", f"{b} (m)") for a, b in pairs]
    for ax, (a, b) in zip(fig.axes, pairs, strict=True):
        i, j = tr.state_names.index(a), tr.state_names.index(b)
        lines = ax.get_lines()[:-1]  # the last is home's marker
        assert len(lines) == 2 + 3  # two demonstrations, three episodes
        drawn = np.concatenate([line.get_xdata() for line in lines[2:]])
        np.testing.assert_array_equal(drawn, tr.s[:, i])  # the states, episode by episode
        np.testing.assert_array_equal(lines[-1].get_ydata(), tr.s[tr.episode == 2, j])
        circle = ax.patches[0]
        assert circle.center == (goal[i], goal[j]) and circle.radius == 0.0054
    arm = tmp_path / "arm.parquet"
    write_transitions(arm, sample_random(make_env("arm"), 20, np.random.default_rng(0)))
    assert plot_paths(arm, None, "arm") is None  # one axis: the time plot says it all


def test_the_evidence_lines_say_which_list_accepted_or_rejected_each_source(tmp_path):
    from armrl.io.tables import write_table
    from armrl.report import evidence_lines

    nan = float("nan")
    path = tmp_path / "bias.parquet"
    write_table(path, {
        "source": np.array(["near", "near", "far"]),
        "demonstration_margin": np.array([1.1, 1.1, -3.0]),
        "ends_margin": np.array([nan, 0.5, nan]),
        "transition_margin": np.array([0.2, -0.4, nan]),
        "reward_margin": np.array([0.1, nan, nan]),
        "biasing": np.array([True, False, False])})
    far, near = evidence_lines("learn", path)
    assert far == ("learn: source far: demonstrations reject 100% of 1 (median margin -3.00); "
                   "biased on 0% of 1 decisions")
    assert near.startswith("learn: source near: demonstrations reject 0% of 2 (median margin "
                           "+1.10); learners' own ends reject 0% of 1")
    assert "transition list reject 50% of 2" in near and near.endswith("biased on 50% of 2 "
                                                                       "decisions")


def test_a_library_learner_is_compared_with_the_plain_one_over_both_windows(tmp_path):
    from armrl.io.tables import write_table
    from armrl.report import TaskRuns, _comparisons

    curves = {}
    for stage, level in (("learn", -100.0), ("learn_plain", -200.0)):
        cycle = np.repeat(np.arange(120), 2)
        curves[stage] = tmp_path / f"{stage}.parquet"
        write_table(curves[stage], {"learner": np.tile([0, 1], 120), "cycle": cycle,
                                    "mean_return": np.where(cycle < 100, level, level / 2)})
    runs = TaskRuns("t", curves=curves, bias={"learn": tmp_path / "bias.parquet"})
    assert _comparisons(runs) == ["learn (library) vs learn_plain: cycles 1-100 -100.0 vs "
                                  "-200.0 (+50.0%), last 20 cycles -50.0 vs -100.0 (+50.0%)"]


def test_the_page_lists_tasks_in_the_manifest_s_order_under_an_overview_table(tmp_path):
    """Tasks named against their order ('zeta' first): the page follows the manifest, and
    its overview table has one row per learning stage in that order, with its numbers."""
    import html.parser

    learners = {"learners": 2, "cycles": 3, "eval_episodes": 1, "final_episodes": 1}
    doc = {"run": "r", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "zeta", "params": {"goal": 0.0528}},
                     {"name": "alpha", "params": {"goal": 0.1081}}],
           "stages": [{"name": "learn_b", "uses": "learn", "params": learners},
                      {"name": "learn_a", "uses": "learn", "params": learners}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    assert run(tmp_path / "m.yaml").exit_code == 0
    make_report(tmp_path / "artifacts" / "r")

    class Page(html.parser.HTMLParser):
        def __init__(self):
            super().__init__()
            self.headings, self.rows, self.tag = [], [], None

        def handle_starttag(self, tag, attrs):
            self.tag = tag
            if tag == "tr":
                self.rows.append([])

        def handle_data(self, data):
            if self.tag == "h2":
                self.headings.append(data)
            elif self.tag in ("td", "th"):
                self.rows[-1].append(data)

        def handle_endtag(self, tag):
            self.tag = None

    page = Page()
    page.feed((tmp_path / "artifacts/r/report/index.html").read_text())
    assert page.headings == ["Overview", "zeta", "alpha"]
    header, *rows = page.rows
    assert header[:3] == ["task", "learners", "library"]
    assert [row[:3] for row in rows] == [["zeta", "learn_b", "no"], ["zeta", "learn_a", "no"],
                                        ["alpha", "learn_b", "no"], ["alpha", "learn_a", "no"]]
    cols = curve_stats(tmp_path / "artifacts/r/zeta/learn_b/curve.parquet")
    assert rows[0][4] == f"{np.mean(cols[-1]):.1f}"  # all cycles: the mean over learners
