"""The ``import`` and ``export`` stages in a manifest (docs/datasets.md): sampled
transitions exported as a Minari dataset and imported back are the same bytes, and a
second run executes nothing."""

import pytest

from armrl.pipeline import run, status
from tests.pipeline.helpers import write_manifest

pytest.importorskip("minari")

DOC = {
    "run": "io", "seed": 0, "domain": "pendulum", "artifacts": "artifacts",
    "tasks": [{"name": "g10"}, {"name": "g9", "params": {"g": 9.81}}],
    "stages": [
        {"name": "random", "uses": "sample", "params": {"n": 300, "episode_steps": 20}},
        {"name": "minari", "uses": "export", "params": {"dataset_id": "armrl/pendulum-v0",
                                                        "format": "parquet"},
         "inputs": {"transitions": "random.transitions"}},
        {"name": "back", "uses": "import", "inputs": {"dataset": "minari.dataset"}},
    ],
}


def test_export_then_import_in_a_manifest_gives_back_the_same_bytes(tmp_path):
    m = write_manifest(tmp_path, DOC)
    first = run(m)
    assert first.exit_code == 0
    assert first.ran == [f"{t}/{s}" for s in ("random", "minari", "back") for t in ("g10", "g9")]
    for task in ("g10", "g9"):
        folder = tmp_path / "artifacts" / "io" / task
        assert (folder / "minari" / "minari" / "armrl" / "pendulum-v0" / "data" /
                "metadata.json").is_file()
        assert (folder / "back" / "transitions.parquet").read_bytes() == \
            (folder / "random" / "transitions.parquet").read_bytes()
    assert run(m).ran == []
    assert {s.state for s in status(m)} == {"up to date"}


def test_a_changed_export_parameter_reruns_export_and_import_only(tmp_path):
    m = write_manifest(tmp_path, DOC)
    run(m)
    arrow = {**DOC, "stages": [DOC["stages"][0],
                                   {**DOC["stages"][1], "params": {
                                       "dataset_id": "armrl/pendulum-v0", "format": "arrow"}},
                                   DOC["stages"][2]]}
    write_manifest(tmp_path, arrow)
    assert run(m).ran == [f"{t}/{s}" for s in ("minari", "back") for t in ("g10", "g9")]
    back = tmp_path / "artifacts" / "io" / "g9"
    assert (back / "back" / "transitions.parquet").read_bytes() == \
        (back / "random" / "transitions.parquet").read_bytes()
