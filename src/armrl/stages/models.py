"""Stage ``models`` and ``armrl models add|match|show``: the model library (SPEC 4.6)."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from armrl.envs import make_env
from armrl.errors import InputDataError
from armrl.io.atomic import atomic_write_text
from armrl.io.transitions import Transitions, concat_transitions, read_transitions
from armrl.models import (
    Library,
    MatchingMatrix,
    ModelParams,
    NewModel,
    add_models,
    fit_model,
    matching_matrix,
    open_library,
    open_or_create,
)
from armrl.params import Choice, Interval, build_params
from armrl.rl.policies import load_policy
from armrl.stages.base import InputSpec, StageContext, StageSpec
from armrl.stages.fqi import rewards_for


@dataclass(frozen=True)
class ModelsAddParams(ModelParams):
    """Parameters of ``models add`` (the model's, plus the library's).

    Attributes
    ----------
    kind : ``"transition"``, ``"reward"`` or ``"both"``.
    max_size : models per list (a new library only).
    fixed_reward : the shortcut of §6.4 (a new library only): no reward list; each
        transition model keeps its task's best policy, returned by a match.
    name : the models' name in the lists (default: the task's name).
    """

    kind: str = "both"
    max_size: int = 10
    fixed_reward: bool = False
    name: str | None = None

    constraints: ClassVar = {**ModelParams.constraints,
                             "kind": Choice(("transition", "reward", "both")),
                             "max_size": Interval(1)}


def read_batches(paths: list, reward: str | os.PathLike | None = None) -> Transitions:
    """Join transition files, relabelled with a reward artifact or ``"true"`` if given."""
    tr = concat_transitions([read_transitions(p) for p in paths], [str(p) for p in paths])
    if reward is not None:
        if not tr.domain:
            raise InputDataError(f"{paths[0]}: metadata names no domain")
        env = make_env(tr.domain, **{k: v for k, v in tr.params.items() if k != "tasks"})
        tr.r = rewards_for(tr, env, reward, str(paths[0]))
    return tr


def add_to_library(lib_dir: str | os.PathLike, batch: Transitions, params: ModelsAddParams,
                   name: str, rng: np.random.Generator, policy=None,
                   out: str | os.PathLike | None = None, source: dict | None = None
                   ) -> tuple[Library, list[str]]:
    """Fit the models of one task and add them (Alg. 6.4); returns the library and notes."""
    lib = open_or_create(lib_dir, params.max_size, params.fixed_reward)
    kinds = ["transition", "reward"] if params.kind == "both" else [params.kind]
    if lib.fixed_reward:
        kinds = [k for k in kinds if k == "transition"]
    new = [NewModel(name, fit_model(batch, kind, params, rng), batch,
                    policy=policy if kind == "transition" else None, source=source or {})
           for kind in kinds]
    return add_models(lib, new, out)


def models_add_command(lib_dir: str, samples: list[str], *, reward: str | None,
                       policy: str | None, seed: int, **values) -> list[str]:
    """``armrl models add``."""
    params = build_params(ModelsAddParams, values, "models add")
    name = params.name or Path(samples[0]).stem
    pol = load_policy(policy) if policy else None
    _, notes = add_to_library(lib_dir, read_batches(samples, reward), params, name,
                              np.random.default_rng(seed), pol,
                              source={"samples": samples, "reward": reward, "policy": policy})
    return notes


def models_match_command(lib_dir: str, samples: list[str], kind: str,
                         reward: str | None = None) -> MatchingMatrix:
    """``armrl models match``: one row per sample file."""
    lib = open_library(lib_dir)
    batches = [read_batches([p], reward) for p in samples]
    return matching_matrix(lib, kind, batches, [Path(p).stem for p in samples])


def describe_library(lib_dir: str) -> str:
    """``armrl models show``."""
    lib = open_library(lib_dir)
    lines = [f"{lib.folder}: model library ({'fixed reward, ' if lib.fixed_reward else ''}"
             f"max {lib.max_size['transition']} per list)"]
    for kind, entries in lib.entries.items():
        lines.append(f"  {kind} list: {len(entries)}/{lib.max_size[kind]}")
        for e in entries:
            m = lib.model(e)
            tree = m.tree
            lines.append(f"    {e.name}: {m.params['model']} on {', '.join(m.params['inputs'])}"
                         f" (depth {tree.max_depth}, {tree.n_leaves} leaves), {e.n_samples} "
                         f"samples, baseline {m.baseline:.3f}, p_reject {m.reject_below:.3f}"
                         + (", with policy" if e.policy else ""))
    return "\n".join(lines)


def run(ctx: StageContext) -> dict:
    paths = [p for key in ("samples", "more_samples") if (p := ctx.inputs.get(key))]
    batch = read_batches(paths, ctx.inputs.get("reward") or "true")
    policy = load_policy(ctx.inputs["policy"]) if ctx.inputs.get("policy") else None
    previous = ctx.inputs.get("library")
    matrices = {}
    if previous:  # how this task matches the library its learners used (Tables 6.1-6.4)
        lib = open_library(previous)
        matrices = {kind: matching_matrix(lib, kind, [batch], [ctx.task]).as_dict()
                    for kind in ("transition", "reward") if lib.entries[kind]}
    atomic_write_text(ctx.outputs["matching"], json.dumps(matrices, indent=2) + "\n")
    lib_dir = previous if previous else ctx.outputs["library"]
    _, notes = add_to_library(lib_dir, batch, ctx.params, ctx.params.name or ctx.task,
                              ctx.rng(), policy, out=ctx.outputs["library"],
                              source={"task": ctx.task})
    return {"notes": notes, "best_match": {k: m["best"][0] for k, m in matrices.items()}}


STAGE = StageSpec(
    name="models",
    help="add the task's transition and reward models to the library (Alg. 6.4)",
    params=ModelsAddParams,
    run=run,
    outputs={"library": "library", "matching": "matching.json"},
    inputs={"library": InputSpec("the library so far (e.g. prev/models.library)", optional=True),
            "samples": InputSpec("the task's transitions"),
            "more_samples": InputSpec("more of the task's transitions", optional=True),
            "reward": InputSpec("the task's reward artifact (else the true reward)",
                                optional=True),
            "policy": InputSpec("the task's best policy (kept for the fixed-reward shortcut)",
                                optional=True)},
)


@dataclass(frozen=True)
class MatchParams:
    """Parameters of the ``match`` stage.

    Attributes
    ----------
    kind : which list to match: ``"transition"`` or ``"reward"``.
    """

    kind: str = "transition"

    constraints: ClassVar = {"kind": Choice(("transition", "reward"))}


def run_match(ctx: StageContext) -> dict:
    batch = read_batches([ctx.inputs["samples"]], ctx.inputs.get("reward")
                         or ("true" if ctx.params.kind == "reward" else None))
    matrix = matching_matrix(open_library(ctx.inputs["library"]), ctx.params.kind, [batch],
                             [ctx.task])
    atomic_write_text(ctx.outputs["matching"], json.dumps(matrix.as_dict(), indent=2) + "\n")
    return {"best": matrix.best[0], "rejected": matrix.rejected[0]}


MATCH_STAGE = StageSpec(
    name="match",
    help="one row of a matching matrix: the task's transitions against a library",
    params=MatchParams,
    run=run_match,
    outputs={"matching": "matching.json"},
    inputs={"library": InputSpec("the model library"),
            "samples": InputSpec("the task's transitions to match"),
            "reward": InputSpec("reward artifact to relabel with (reward matching)",
                                optional=True)},
)
