"""Helpers shared by the dataset tests (Minari, imitation)."""

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from click.testing import CliRunner

from armrl.cli import cli


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def one_line_error(result, message):
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2, result.output
    assert len(lines) == 1 and lines[0].startswith("armrl: error: ") and message in lines[0], \
        result.stderr
    assert "Traceback" not in result.output


def episodes(lengths=(4, 6), seed=0, d_s=3):
    rng = np.random.default_rng(seed)
    out = []
    for i, n in enumerate(lengths):
        out.append({"observations": rng.uniform(-1, 1, (n + 1, d_s)),
                    "actions": rng.uniform(-2, 2, (n, 1)), "rewards": rng.normal(size=n),
                    "terminations": np.r_[np.zeros(n - 1, bool), i == 0],
                    "truncations": np.r_[np.zeros(n - 1, bool), i != 0]})
    return out


def make_dataset(dataset_id, eps, data_format="arrow", env="Pendulum-v1"):
    """A Minari dataset of episodes ``eps`` made by minari itself (needs minari)."""
    import gymnasium
    import minari
    from minari.data_collector import EpisodeBuffer

    buffers = [EpisodeBuffer(id=i, **ep) for i, ep in enumerate(eps)]
    box = gymnasium.spaces.Box
    d_s = eps[0]["observations"].shape[1]
    with pytest.warns(UserWarning):  # minari's advice on authors and descriptions
        minari.create_dataset_from_buffers(
            dataset_id, buffers, env=env, data_format=data_format,
            observation_space=box(-np.inf, np.inf, (d_s,), np.float64),
            action_space=box(-2.0, 2.0, (1,), np.float64))


def save_trajectories(folder, trajs, files=2):
    """What ``imitation.data.serialize.save`` writes (via ``datasets.save_to_disk``): the
    rows split over ``files`` Arrow stream files listed in state.json."""
    folder.mkdir()
    names = [f"data-{i:05d}-of-{files:05d}.arrow" for i in range(files)]
    for i, name in enumerate(names):
        part = trajs[i::files]
        table = pa.table({
            "obs": [t["obs"].tolist() for t in part],
            "acts": [t["acts"].tolist() for t in part],
            "infos": [[json.dumps({})] * len(t["acts"]) for t in part],
            "terminal": [t["terminal"] for t in part],
            **({"rews": [t["rews"].tolist() for t in part]} if "rews" in part[0] else {})})
        with pa.ipc.new_stream(folder / name, table.schema) as writer:
            writer.write_table(table)
    (folder / "state.json").write_text(json.dumps(
        {"_data_files": [{"filename": n} for n in names], "_fingerprint": "x"}))
    (folder / "dataset_info.json").write_text("{}")


def trajectories(rews=True):
    rng = np.random.default_rng(0)
    out = []
    for i, n in enumerate((3, 5, 2)):
        t = {"obs": rng.normal(size=(n + 1, 3)).astype(np.float32),
             "acts": rng.normal(size=(n, 1)).astype(np.float32), "terminal": i == 1}
        if rews:
            t["rews"] = rng.normal(size=n)
        out.append(t)
    return out


def shrunk_manifest(name: str, tmp_path, sizes: dict, **top) -> Path:
    """configs/<name> written into ``tmp_path`` with its artifacts there, the top-level
    keys ``top`` replaced and every stage parameter named in ``sizes`` that the stage
    sets replaced by its (small) value; returns the manifest's path."""
    import yaml

    doc = yaml.safe_load((Path(__file__).resolve().parents[2] / "configs" / name).read_text())
    doc.update(artifacts=str(tmp_path / "artifacts"), **top)
    for stage in doc["stages"]:
        params = stage.setdefault("params", {})
        params.update({k: v for k, v in sizes.items() if k in params})
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
