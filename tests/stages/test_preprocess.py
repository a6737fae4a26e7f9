"""Stage preprocess (docs/design.md §4.2): hand-made logs, round trip against the synthetic
ground truth, consistency with the arm simulator, human-like statistics, bad input, skip,
split, outputs."""

import os
import shutil

import numpy as np
import pytest
from scipy.signal import find_peaks
from scipy.stats import spearmanr

from armrl.envs import make_env
from armrl.errors import InputDataError, ParameterError
from armrl.haptics.demonstrations import PreprocessParams, preprocess, task_params
from armrl.io.rawlogs import INDEX_NAME, TrialData, TrialEntry, write_index, write_trial
from armrl.io.transitions import read_transitions
from armrl.params import build_params
from armrl.stages.preprocess import run_preprocess, split_transitions
from armrl.stages.synth_logs import SynthLogsParams, read_truth, synth_logs, truth_path

L1, M = 0.215, 0.0843
RESISTANCES = (0.0, 0.5, 1.5, 2.5, 3.0)
GOALS = (0.0528, 0.0726, 0.0792, 0.1017, 0.1081)


@pytest.fixture(scope="module")
def raw(tmp_path_factory):
    """A synthetic collection: the thesis's goals and resistances, two trials each (50 trials)."""
    folder = tmp_path_factory.mktemp("pre") / "RAW"
    seed = int(os.environ.get("ARMRL_TEST_SEED", "0"))  # to check other seeds by hand
    synth_logs(folder, SynthLogsParams(goals=GOALS, resistances=RESISTANCES, trials=2), seed)
    return folder


@pytest.fixture(scope="module")
def demos(raw):
    return preprocess(raw)


def episodes(tr):
    for ep in np.unique(tr.episode):
        yield ep, tr.episode == ep


# -- a log whose answer is known by hand --------------------------------------------------

def rotation_log(folder, omega=0.5, n=1000, press=800, resistance=2.0):
    """Only the base turns, at a constant rate: x = l1*sin(w t), xdot = l1*w*cos(w t)."""
    t = np.arange(n) / 1000.0
    dq = np.column_stack([np.full(n, omega), np.zeros(n), np.zeros(n)])
    write_trial(folder / "rot.csv", TrialData(t, dq, (np.arange(n) >= press).astype(np.int8)))
    write_index(folder, [TrialEntry("rot.csv", "s07", resistance, 0.1, 3)])


def test_constant_base_rotation_gives_the_hand_computed_states_and_forces(tmp_path):
    omega, k = 0.5, 2.0
    rotation_log(tmp_path, omega, resistance=k)
    tr, report = preprocess(tmp_path, PreprocessParams(window=1, drop=30))
    t = tr.extra["t"]
    # states at 200 Hz from step 30 (t = 0.15 s) to the press at row 800 (t = 0.8 s)
    np.testing.assert_allclose(t, np.arange(30, 160) * 0.005)
    np.testing.assert_allclose(tr.s[:, 1], L1 * omega * np.cos(omega * t), rtol=1e-12)
    np.testing.assert_allclose(tr.s[:, 0], L1 * np.sin(omega * t), atol=1e-9)  # trapezoid
    np.testing.assert_allclose(tr.s2[-1, 0], L1 * np.sin(omega * 0.8), atol=1e-9)
    v, v2 = tr.s[:, 1], tr.s2[:, 1]
    np.testing.assert_allclose(tr.a[:, 0], M * (v2 - v) / 0.005 + k * v, rtol=1e-12)
    assert report.trials[0].steps == len(tr) == 130


def test_moving_average_is_centred_not_trailing(tmp_path):
    # q1 accelerating uniformly (dq1 = c t): the pen velocity ramps up; a centred average of
    # 10 samples lags it by half a sample (0.5 ms), a trailing one would lag by 4.5 ms
    n, c = 1000, 2.0
    t = np.arange(n) / 1000.0
    dq = np.column_stack([c * t, np.zeros(n), np.zeros(n)])
    write_trial(tmp_path / "acc.csv", TrialData(t, dq, (np.arange(n) >= 900).astype(np.int8)))
    write_index(tmp_path, [TrialEntry("acc.csv", "s", 0.0, 0.1, 1)])
    raw, _ = preprocess(tmp_path, PreprocessParams(window=1))
    smooth, _ = preprocess(tmp_path, PreprocessParams(window=10))
    early = raw.extra["t"] <= 0.6  # where the ramp is nearly straight (q1 < 0.36 rad)
    v, v10 = raw.s[early, 1], smooth.s[early, 1]
    slope = np.gradient(v, 0.005)
    np.testing.assert_allclose(v10, v - slope * 0.0005, atol=1e-5)
    assert np.abs(slope * 0.0045).min() > 1e-4  # what a trailing average would be off by


def test_logged_angles_are_used_instead_of_integrating(tmp_path):
    n = 600
    t = np.arange(n) / 1000.0
    dq = np.column_stack([np.full(n, 0.4), np.zeros(n), np.zeros(n)])
    q = np.column_stack([np.full(n, np.pi / 2), np.zeros(n), np.zeros(n)])  # base turned 90 deg
    write_trial(tmp_path / "q.csv", TrialData(t, dq, (np.arange(n) >= 500).astype(np.int8), q))
    write_index(tmp_path, [TrialEntry("q.csv", "s", 0.0, 0.1, 1)])
    tr, _ = preprocess(tmp_path, PreprocessParams(window=1))
    np.testing.assert_allclose(tr.s[:, 1], 0.0, atol=1e-15)  # cos(q1) = 0: no motion along x


def test_home_angles_start_the_integration(tmp_path):
    rotation_log(tmp_path, omega=0.5)
    tr, _ = preprocess(tmp_path, PreprocessParams(window=1, home=(0.3, 0.0, 0.0)))
    t = tr.extra["t"]
    np.testing.assert_allclose(tr.s[:, 1], L1 * 0.5 * np.cos(0.3 + 0.5 * t), rtol=1e-12)


# -- the synthetic collection ---------------------------------------------------------------

def test_every_trial_is_one_episode_with_its_index_values(demos, raw):
    tr, report = demos
    assert tr.n_episodes == report.trials_read == 50 and report.skipped == []
    assert tr.domain == "arm" and tr.state_names == ("x", "xdot") and tr.action_names == ("f",)
    assert set(tr.extra) == {"subject", "resistance", "goal", "trial", "t"}
    for ep, m in episodes(tr):
        summary = report.trials[ep]
        assert np.all(tr.extra["resistance"][m] == summary.resistance)
        assert np.all(tr.extra["goal"][m] == summary.goal)
        np.testing.assert_array_equal(tr.step[m], np.arange(m.sum()))
        assert tr.terminated[m][-1] and not tr.terminated[m][:-1].any()
        np.testing.assert_array_equal(tr.s[m][1:], tr.s2[m][:-1])  # a chain of states
    assert not tr.truncated.any() and np.isnan(tr.r).all()
    assert len(tr.params["tasks"]) == 25


def test_round_trip_matches_the_ground_truth_for_every_resistance(demos, raw):
    # acceptance: position within 1 mm RMS, velocity within 5 mm/s RMS,
    # force within 10 % RMS of its range, for every resistance
    tr, report = demos
    pooled = {k: {"x": [], "xdot": [], "f": [], "f_true": []} for k in RESISTANCES}
    for ep, m in episodes(tr):
        truth = read_truth(truth_path(raw / report.trials[ep].file))
        rows = np.rint(tr.extra["t"][m] * 1000).astype(int)  # downsampled ground truth
        p = pooled[report.trials[ep].resistance]
        p["x"].append(tr.s[m, 0] - truth["x"][rows])
        p["xdot"].append(tr.s[m, 1] - truth["xdot"][rows])
        p["f"].append(tr.a[m, 0] - truth["f"][rows])
        p["f_true"].append(truth["f"][rows])
    for k, p in pooled.items():
        rms = {name: np.sqrt(np.mean(np.concatenate(p[name]) ** 2)) for name in ("x", "xdot", "f")}
        f_true = np.concatenate(p["f_true"])
        assert rms["x"] < 0.001, (k, rms)
        assert rms["xdot"] < 0.005, (k, rms)
        assert rms["f"] < 0.1 * (f_true.max() - f_true.min()), (k, rms)


def test_replaying_the_actions_in_the_arm_simulator_tracks_the_states(demos):
    # acceptance: from a demonstration's first state, its actions give its states
    # (error after 50 steps below 2 mm)
    tr, report = demos
    assert np.abs(tr.a).max() < 1.0 and np.abs(tr.s[:, 1]).max() < 0.5  # nothing clipped
    for ep, m in episodes(tr):
        env = make_env("arm", resistance=report.trials[ep].resistance,
                       goal=report.trials[ep].goal, start="zero")
        obs, _ = env.reset(options={"state": tr.s[m][0]})
        for a in tr.a[m][:50]:
            obs, *_ = env.step(a)
        assert abs(obs[0] - tr.s2[m][49, 0]) < 0.002
        assert abs(obs[1] - tr.s2[m][49, 1]) < 1e-9  # the applied force reproduces velocity


@pytest.fixture(scope="module")
def larger(tmp_path_factory):
    """Four trials per task (100 trials), for statistics."""
    folder = tmp_path_factory.mktemp("stats") / "RAW"
    seed = int(os.environ.get("ARMRL_TEST_SEED", "0"))
    synth_logs(folder, SynthLogsParams(trials=4), seed + 100)
    return preprocess(folder)


def test_steps_per_trial_are_about_150_to_300(larger):
    steps = np.array([s.steps for s in larger[1].trials])
    assert 150 <= np.median(steps) <= 300
    assert np.mean((steps >= 150) & (steps <= 300)) >= 0.8, np.sort(steps)


def test_velocity_has_a_single_dominant_peak(larger):
    tr = larger[0]
    for _, m in episodes(tr):
        v = tr.s[m, 1]
        peaks, _ = find_peaks(v, prominence=0.1 * v.max())
        heights = np.sort(v[peaks])[::-1]
        assert len(heights) >= 1 and (len(heights) == 1 or heights[1] < 0.5 * heights[0])


def test_peak_velocity_rises_with_distance(larger):
    trials = larger[1].trials
    for k in RESISTANCES:
        goal = np.array([s.goal for s in trials if s.resistance == k])
        peak = np.array([s.peak_velocity for s in trials if s.resistance == k])
        assert spearmanr(goal, peak).statistic > 0.6, (k, goal, peak)
        means = [peak[goal == g].mean() for g in (0.0528, 0.0792, 0.1081)]
        assert means[0] < means[1] < means[2], (k, means)


def test_most_trials_reach_the_goal_region(larger):
    reach = np.array([s.time_to_goal for s in larger[1].trials])
    assert np.isfinite(reach).mean() > 0.9


def test_net_action_is_mass_times_acceleration(raw):
    applied, _ = preprocess(raw, PreprocessParams(action="applied"))
    net, _ = preprocess(raw, PreprocessParams(action="net"))
    np.testing.assert_allclose(applied.a[:, 0] - net.a[:, 0],
                               applied.extra["resistance"] * applied.s[:, 1], atol=1e-12)


def test_drop_removes_steps_from_the_start(raw):
    tr30, r30 = preprocess(raw)
    tr10, r10 = preprocess(raw, PreprocessParams(drop=10))
    assert [a.steps - b.steps for a, b in zip(r10.trials, r30.trials, strict=True)] == [20] * 50
    m = tr10.episode == 0
    np.testing.assert_array_equal(tr10.s[m][20], tr30.s[tr30.episode == 0][0])


def test_same_input_same_output(raw, demos):
    again, _ = preprocess(raw)
    np.testing.assert_array_equal(again.s, demos[0].s)
    np.testing.assert_array_equal(again.a, demos[0].a)


def test_report_renders_the_summary_table(demos):
    text = demos[1].render()
    assert "50 trials read, 50 kept, 0 skipped" in text
    assert "resistance" in text and "peak m/s" in text and "to goal s" in text
    assert len(text.splitlines()) == 2 + 25
    assert demos[1].as_dict()["trials_kept"] == 50


# -- output files, split -----------------------------------------------------------------

def test_writes_readable_transitions_with_the_extra_columns(raw, tmp_path):
    report = run_preprocess(raw, tmp_path / "demos.parquet")
    back = read_transitions(tmp_path / "demos.parquet")
    assert report.outputs == [tmp_path / "demos.parquet"]
    assert back.n_episodes == 50 and list(back.extra["subject"][:1]) == ["s01"]
    np.testing.assert_array_equal(back.extra["trial"][:3], [1, 1, 1])


def test_split_by_task_gives_one_file_per_task_with_its_params(raw, tmp_path):
    report = run_preprocess(raw, tmp_path / "tasks",
                            PreprocessParams(split_by=("resistance", "goal")))
    assert len(report.outputs) == 25
    one = read_transitions(tmp_path / "tasks" / "resistance=0.5_goal=0.0792.parquet")
    assert one.params == {"resistance": 0.5, "goal": 0.0792}
    assert one.n_episodes == 2 and np.all(one.extra["goal"] == 0.0792)


def test_split_by_one_column_keeps_the_constant_param(demos):
    groups = split_transitions(demos[0], ("resistance",))
    assert list(groups) == [f"resistance={k!r}" for k in RESISTANCES]
    g = groups["resistance=3.0"]
    assert g.params["resistance"] == 3.0 and len(g.params["tasks"]) == 5
    assert sum(len(g) for g in groups.values()) == len(demos[0])


def test_split_by_an_unknown_column_is_refused(demos):
    with pytest.raises(ParameterError, match="colour"):
        split_transitions(demos[0], ("colour",))


def test_task_params_of_one_task():
    assert task_params(np.array([1.5, 1.5]), np.array([0.05, 0.05])) == {"resistance": 1.5,
                                                                        "goal": 0.05}


# -- bad input, skip -----------------------------------------------------------------------

def copy_of(raw, tmp_path):
    folder = tmp_path / "raw"
    shutil.copytree(raw, folder)
    return folder


def test_trial_shorter_than_the_dropped_prefix(tmp_path):
    rotation_log(tmp_path, press=120)  # press after 24 steps at 200 Hz; 30 are dropped
    with pytest.raises(InputDataError) as info:
        preprocess(tmp_path)
    msg = str(info.value)
    assert "rot.csv: row 120, column 'button'" in msg and "30 dropped steps" in msg
    assert "\n" not in msg


def test_trial_without_a_button_press(tmp_path):
    rotation_log(tmp_path, press=5000)
    with pytest.raises(InputDataError, match="column 'button': never 1"):
        preprocess(tmp_path)


def test_failed_preprocess_writes_no_output_file(raw, tmp_path):
    folder = copy_of(raw, tmp_path)
    bad = sorted(folder.glob("*_t02.csv"))[3]
    bad.write_text(bad.read_text().replace("\n0.01,", "\n0.02,"))  # t goes back at row 11
    out = tmp_path / "demos.parquet"
    with pytest.raises(InputDataError, match=bad.name):
        run_preprocess(folder, out)
    assert not out.exists() and not any(p.name.startswith(".armrl-tmp") for p in tmp_path.iterdir())


def test_skip_writes_the_good_trials_and_lists_each_skipped_one(raw, tmp_path):
    folder = copy_of(raw, tmp_path)
    index = (folder / INDEX_NAME).read_text().splitlines()
    cells = index[3].split(",")  # data row 2: its resistance is not a number
    cells[2] = "stiff"
    index[3] = ",".join(cells)
    (folder / INDEX_NAME).write_text("\n".join(index) + "\n")
    not_a_number = cells[0].strip('"')
    broken = sorted(folder.glob("s01_k3_*_t01.csv"))[0]  # a sample is inf
    lines = broken.read_text().splitlines()
    lines[200] = lines[200].split(",")[0] + ",inf,0,0,0"
    broken.write_text("\n".join(lines) + "\n")
    out = tmp_path / "demos.parquet"
    report = run_preprocess(folder, out, PreprocessParams(on_error="skip"))
    assert report.trials_read == 50 and len(report.trials) == 48
    reasons = {s.file: s.reason for s in report.skipped}
    assert set(reasons) == {not_a_number, broken.name}
    assert "row 2 (line 4), column 'resistance': 'stiff' is not a finite number" in reasons[
        not_a_number]
    assert "row 199 (line 201), column 'dq1': non-finite value inf" in reasons[broken.name]
    assert read_transitions(out).n_episodes == 48
    text = report.render()
    assert f"skipped {broken.name}: " in text and f"skipped {not_a_number}: " in text


def test_skip_with_nothing_good_fails(tmp_path):
    rotation_log(tmp_path, press=120)
    with pytest.raises(InputDataError, match="no good trial"):
        preprocess(tmp_path, PreprocessParams(on_error="skip"))


@pytest.mark.parametrize(("values", "field"), [
    ({"rate": 300.0}, "rate"), ({"window": 0}, "window"), ({"on_error": "ignore"}, "on_error"),
    ({"split_by": ("colour",)}, "split_by"), ({"action": "gross"}, "action"),
    ({"home": (0.0, 0.0)}, "home"), ({"drop": -1}, "drop"), ({"mass": 0.0}, "mass"),
])
def test_bad_parameters_name_the_field(values, field):
    with pytest.raises(ParameterError, match=field):
        PreprocessParams(**values)


def test_parameters_from_strings_as_the_cli_gives_them():
    p = build_params(PreprocessParams, {"split_by": "resistance,goal", "window": "5",
                                        "on_error": "skip"}, "preprocess")
    assert p.split_by == ("resistance", "goal") and p.window == 5 and p.factor == 5
