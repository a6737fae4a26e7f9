"""Stage ``import``: a Minari dataset or an ``imitation`` trajectory folder as armrl
transitions (docs/datasets.md)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import ClassVar

from armrl.envs import make_env
from armrl.envs.registry import resolve_params
from armrl.errors import ArmrlError, InputDataError
from armrl.io.imitation_format import is_imitation_folder, read_imitation
from armrl.io.minari_format import find_dataset, read_minari
from armrl.io.names import GYM_PREFIX
from armrl.io.transitions import Transitions, write_transitions
from armrl.params import Choice
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec
from armrl.stages.sample import summarize

SOURCES = ("auto", "minari", "imitation")


@dataclass(frozen=True)
class ImportParams:
    """Parameters of ``import``.

    Attributes
    ----------
    format : what DATASET is: ``minari`` (a dataset folder, its ``data/`` folder or a
        dataset id under MINARI_DATASETS_PATH), ``imitation`` (a saved trajectory
        folder), or ``auto`` (whichever it is).
    domain : the environment to record when the dataset names none (a registered name
        or gym:<id>; its state and action counts must fit).
    """

    format: str = "auto"
    domain: str | None = None

    constraints: ClassVar = {"format": Choice(SOURCES)}


def import_dataset(source: str | Path, params: ImportParams) -> Transitions:
    """The transitions of a Minari dataset or an imitation trajectory folder."""
    where = str(source)
    data = find_dataset(where) if params.format in ("auto", "minari") else None
    if data is not None:
        tr = read_minari(data, where)
    elif params.format in ("auto", "imitation") and is_imitation_folder(Path(source)):
        tr = read_imitation(Path(source), where)
    else:
        wanted = {"auto": "a Minari dataset (folder or id) or an imitation trajectory folder",
                  "minari": "a Minari dataset folder, or a dataset id under "
                            "MINARI_DATASETS_PATH",
                  "imitation": "an imitation trajectory folder"}[params.format]
        raise InputDataError(f"{where}: not {wanted}")
    if tr.domain and params.domain is None:
        _check_task(tr, where)
        return tr
    if params.domain is None:
        raise InputDataError(f"{where}: names no environment; give --domain NAME")
    env = make_env(params.domain)
    if (len(env.state_names), len(env.action_names)) != (len(tr.state_names),
                                                         len(tr.action_names)):
        raise InputDataError(f"{where}: {len(tr.state_names)} observations and "
                             f"{len(tr.action_names)} actions do not fit {params.domain}'s "
                             f"{env.state_names} and {env.action_names}")
    return replace(tr, domain=env.name, params=env.params, state_names=env.state_names,
                   action_names=env.action_names)


def _check_task(tr: Transitions, where: str) -> None:
    """The task the dataset's metadata names is one armrl can make: a NaN, a string or an
    out-of-range parameter would give a file every later command refuses (a wrapped
    ``gym:<id>`` is made by its command, whose keywords only gymnasium knows)."""
    if tr.domain.startswith(GYM_PREFIX):
        return
    try:
        resolve_params(tr.domain, {k: v for k, v in tr.params.items() if k != "tasks"})
    except ArmrlError as exc:
        raise InputDataError(f"{where}: metadata names the task {tr.domain} "
                             f"{tr.params}: {exc}") from None


def run(ctx: StageContext) -> dict:
    tr = import_dataset(ctx.inputs["dataset"], ctx.params)
    write_transitions(ctx.outputs["transitions"], tr)
    return {**summarize(tr), "domain": tr.domain}


def _render(summary: dict, ctx: StageContext) -> str:
    return (f"imported {summary['transitions']} transitions ({summary['episodes']} episodes) "
            f"of {summary['domain']} from {ctx.inputs['dataset']} to "
            f"{ctx.outputs['transitions']}")


STAGE = StageSpec(
    name="import",
    help="Import a Minari dataset or imitation trajectories as transitions.",
    params=ImportParams,
    run=run,
    outputs={"transitions": "transitions.parquet"},
    inputs={"dataset": InputSpec("Minari dataset folder or id, or imitation trajectory "
                                 "folder")},
    command=Command(
        "import", argument="dataset", output="transitions", seeded=False, render=_render,
        output_help="Transitions Parquet file.", examples="""\
  armrl import ~/.minari/datasets/mujoco/pendulum/expert-v0 -o expert.parquet
  MINARI_DATASETS_PATH=data armrl import armrl/pendulum-random-v0 -o random.parquet
  armrl import ppo_rollouts/ --format imitation -o demos.parquet"""),
)
