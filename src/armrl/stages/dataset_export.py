"""Stage ``export``: armrl transitions as a Minari dataset (docs/datasets.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.io.minari_format import FORMATS, check_dataset_id, datasets_root, write_minari
from armrl.io.transitions import Transitions, read_transitions
from armrl.params import Choice
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec


@dataclass(frozen=True)
class ExportParams:
    """Parameters of ``export``.

    Attributes
    ----------
    dataset_id : the Minari dataset id, NAMESPACE/NAME-vN (required).
    format : Minari's data format: arrow, parquet or hdf5 (hdf5 needs h5py).
    root : the datasets folder the dataset is written under (default: MINARI_DATASETS_PATH,
        else ~/.minari/datasets).
    """

    dataset_id: str | None = None
    format: str = "arrow"
    root: str | None = None

    constraints: ClassVar = {"format": Choice(FORMATS)}


def spaces_of(tr: Transitions) -> tuple[Any, Any, Any]:
    """Gymnasium Box spaces (float64: the values as stored) and EnvSpec (None for armrl's
    own domains) of the transitions' domain."""
    import gymnasium

    if tr.domain:
        env = make_env(tr.domain, **tr.params)
        obs, act = env.observation_space, env.action_space
        low, high, a_low, a_high = obs.low, obs.high, act.low, act.high
        spec = getattr(getattr(env, "gym_env", None), "spec", None)
    else:
        low = np.full(len(tr.state_names), -np.inf)
        a_low = np.full(len(tr.action_names), -np.inf)
        high, a_high, spec = -low, -a_low, None
    box = gymnasium.spaces.Box
    return box(low, high, dtype=np.float64), box(a_low, a_high, dtype=np.float64), spec


def run(ctx: StageContext) -> dict:
    params = ctx.params
    if params.dataset_id is None:
        raise ParameterError("export: parameter 'dataset_id': required (NAMESPACE/NAME-vN)")
    check_dataset_id(params.dataset_id)
    path = Path(ctx.inputs["transitions"])
    tr = read_transitions(path)
    root = ctx.outputs.get("dataset") or datasets_root(params.root)
    obs, act, spec = spaces_of(tr)
    target = write_minari(tr, params.dataset_id, Path(root), params.format, (obs, act), spec,
                          str(path))
    return {"transitions": len(tr), "episodes": tr.n_episodes, "domain": tr.domain,
            "dataset": str(target)}


def _render(summary: dict, ctx: StageContext) -> str:
    return (f"exported {summary['transitions']} transitions ({summary['episodes']} episodes) "
            f"of {summary['domain'] or 'no domain'} to {summary['dataset']}")


STAGE = StageSpec(
    name="export",
    help="Export transitions as a Minari dataset (needs the minari extra).",
    params=ExportParams,
    run=run,
    outputs={"dataset": "minari"},
    inputs={"transitions": InputSpec("transitions Parquet file")},
    command=Command(
        "export", argument="transitions", seeded=False, render=_render, examples="""\
  armrl export random.parquet --dataset-id armrl/pendulum-random-v0
  armrl export expert.parquet --dataset-id armrl/arm-expert-v0 --format hdf5 --root data/"""),
)
