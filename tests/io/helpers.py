"""Helpers shared by the dataset tests (Minari, imitation)."""

import numpy as np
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
