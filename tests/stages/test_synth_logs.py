"""Stage synth_logs: layout, labels, reproducibility, bounds, parameter checks, atomicity."""

import json

import numpy as np
import pytest

from armrl.errors import ParameterError
from armrl.io.rawlogs import INDEX_NAME, read_raw_logs
from armrl.params import build_params
from armrl.stages import synth_logs as stage
from armrl.stages.synth_logs import (
    GOALS,
    LABEL_NAME,
    RESISTANCES,
    SynthLogsParams,
    read_truth,
    synth_logs,
    truth_path,
)

SMALL = SynthLogsParams(goals=(0.0528, 0.1081), resistances=(0.0, 3.0), trials=2)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("raw") / "RAW"
    return folder, synth_logs(folder, SMALL)


def files_of(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_defaults_are_the_thesis_collection():
    p = SynthLogsParams()
    assert p.goals == GOALS == (0.0528, 0.0726, 0.0792, 0.1017, 0.1081)
    assert p.resistances == RESISTANCES == (0.0, 0.5, 1.5, 2.5, 3.0)
    assert (p.trials, p.subjects, p.format) == (10, 1, "csv")


def test_writes_a_valid_raw_log_folder_with_truth_and_label(small):
    folder, summary = small
    logs = read_raw_logs(folder)  # the reader accepts it
    assert len(logs.trials) == len(summary.entries) == 2 * 2 * 2
    assert {(t.entry.resistance, t.entry.goal) for t in logs.trials} == {
        (0.0, 0.0528), (0.0, 0.1081), (3.0, 0.0528), (3.0, 0.1081)}
    assert [t.entry.trial for t in logs.trials[:2]] == [1, 2]
    assert all(t.entry.subject == "s01" and t.data.q is None for t in logs.trials)
    for t in logs.trials:
        truth = read_truth(truth_path(t.path))
        np.testing.assert_array_equal(truth["t"], t.data.t)
    label = json.loads((folder / LABEL_NAME).read_text())
    assert label["synthetic"] is True and label["params"]["trials"] == 2
    assert "s01_k3_g0.1081_t02.csv" in files_of(folder)
    assert "wrote 8 synthetic trials" in summary.render()
    assert summary.as_dict()["trials"] == 8


def test_same_seed_same_bytes_other_seed_other_bytes(small, tmp_path):
    folder, _ = small
    synth_logs(tmp_path / "again", SMALL)
    assert files_of(tmp_path / "again") == files_of(folder)
    synth_logs(tmp_path / "other", SMALL, seed=1)
    other = files_of(tmp_path / "other")
    assert other[INDEX_NAME] == files_of(folder)[INDEX_NAME]
    assert other["s01_k0_g0.0528_t01.csv"] != files_of(folder)["s01_k0_g0.0528_t01.csv"]


def test_a_trial_does_not_change_when_the_collection_grows(small, tmp_path):
    folder, _ = small
    synth_logs(tmp_path / "more", SynthLogsParams(goals=(0.0528, 0.1081, 0.0792),
                                                  resistances=(0.0, 3.0), trials=3))
    name = "s01_k3_g0.1081_t02.csv"
    assert (tmp_path / "more" / name).read_bytes() == (folder / name).read_bytes()


def test_a_trial_does_not_change_when_another_goal_or_resistance_is_dropped(small, tmp_path):
    folder, _ = small
    synth_logs(tmp_path / "one", SynthLogsParams(goals=(0.1081,), resistances=(3.0,), trials=2))
    name = "s01_k3_g0.1081_t02.csv"
    assert (tmp_path / "one" / name).read_bytes() == (folder / name).read_bytes()


def test_the_manifest_stage_draws_from_its_own_seed(tmp_path):
    from armrl.stages import STAGES, StageContext

    def run(seed, goal):
        out = tmp_path / f"raw_{seed}_{goal}"
        ctx = StageContext(task="t", domain="arm", env_params={"resistance": 3.0, "goal": goal},
                           params=SynthLogsParams(trials=1), inputs={},
                           outputs={"raw": out}, seed=seed)
        STAGES["synth_logs"].run(ctx)
        return read_truth(next(out.glob("*.truth.parquet")))["f"]

    assert not np.array_equal(run(1, 0.0792), run(2, 0.0792))  # the seed is used
    np.testing.assert_array_equal(run(1, 0.0792), run(1, 0.0792))


def test_parquet_with_angles_and_several_subjects(tmp_path):
    params = SynthLogsParams(goals=(0.0792,), resistances=(0.5,), trials=1, subjects=2,
                             format="parquet", angles=True)
    synth_logs(tmp_path / "raw", params)
    logs = read_raw_logs(tmp_path / "raw")
    assert [t.entry.subject for t in logs.trials] == ["s01", "s02"]
    assert all(t.path.suffix == ".parquet" and t.data.q is not None for t in logs.trials)
    # two people differ
    assert len(logs.trials[0].data.t) != len(logs.trials[1].data.t)


def test_demonstrations_fit_the_simulator_bounds(small):
    # f in [-1, 1] N, xdot in [-0.5, 0.5] m/s, x in [-0.02, 0.15] m (docs/design.md §2.2)
    _, summary = small
    assert summary.peak_force.max() < 1.0
    assert summary.peak_speed.max() < 0.5


def test_a_failed_run_leaves_no_folder(tmp_path, monkeypatch):
    calls = []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) > 2:
            raise RuntimeError("boom")
        return real(*args, **kwargs)

    real = stage.simulate_trial
    monkeypatch.setattr(stage, "simulate_trial", failing)
    with pytest.raises(RuntimeError):
        synth_logs(tmp_path / "raw", SMALL)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("values", "field"), [
    ({"trials": 0}, "trials"), ({"format": "xls"}, "format"), ({"goals": ()}, "goals"),
    ({"goals": "0.05,far"}, "goals"), ({"resistances": (-1.0,)}, "resistances"),
    ({"subjects": 1.5}, "subjects"), ({"model": {"fitts_b": -1}}, "fitts_b"),
    ({"model": {"colour": 1}}, "colour"),
])
def test_bad_parameters_name_the_field(values, field):
    with pytest.raises(ParameterError, match=field):
        SynthLogsParams(**values)


def test_parameters_from_strings_as_the_cli_gives_them():
    p = build_params(SynthLogsParams, {"goals": "0.05, 0.07", "trials": "3"}, "synth_logs")
    assert p.goals == (0.05, 0.07) and p.trials == 3
    assert SynthLogsParams(model={"fitts_a": 0.3}).model.fitts_a == 0.3
