"""Stage ``models`` and ``armrl models add|match|show``: the model library (docs/design.md §10)."""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from armrl import models
from armrl.errors import ArmrlWarning, ParameterError
from armrl.io.atomic import atomic_write_text
from armrl.io.provenance import of_transitions
from armrl.io.transitions import Transitions
from armrl.models.params import ModelParams
from armrl.params import Choice, Interval
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec

if TYPE_CHECKING:
    from armrl.models import Library

from armrl.stages.samples import (
    REWARD_HELP,
    REWARD_WORDS,
    read_demonstrations,
    read_samples,
    rewards_for,
    samples_env,
)

EXAMPLES = """\
  armrl models add lib/ --samples k3.0.parquet --reward reward.joblib --name k3.0
  armrl models add lib/ --samples k0.0.parquet --kind transition --model lg --inputs 3
  armrl models match lib/ --samples a.parquet --samples b.parquet --kind transition --json
  armrl models match lib/ --samples new.parquet --expert new_demos.parquet --kind all
  armrl models show lib/"""


@dataclass(frozen=True)
class ModelsAddParams(ModelParams):
    """Parameters of ``models add`` (the model's, plus the library's).

    Attributes
    ----------
    kind : ``"transition"``, ``"reward"`` or ``"both"`` (and, with the task's
        demonstrations given as ``expert``, its demonstration model either way).
    max_size : models per list (a new library only).
    fixed_reward : the shortcut of §6.4 (a new library only): no reward list; each
        transition model keeps its task's best policy, returned by a match.
    name : the models' name in the lists (default: the task's name; on the command
        line the first samples file's name).
    """

    kind: str = "both"
    max_size: int = 10
    fixed_reward: bool = False
    name: str | None = None

    constraints: ClassVar = {**ModelParams.constraints,
                             "kind": Choice(("transition", "reward", "both")),
                             "max_size": Interval(1)}


def read_batches(paths: list, reward: str | os.PathLike | None = None) -> Transitions:
    """Join transition files, their rewards relabelled as the ``reward`` input says
    (:mod:`armrl.stages.samples`)."""
    tr = read_samples(paths)
    tr.r = rewards_for(tr, samples_env(tr), reward, str(paths[0]))
    return tr


def add_to_library(lib_dir: str | os.PathLike, batch: Transitions, params: ModelsAddParams,
                   name: str, rng: np.random.Generator, policy=None,
                   out: str | os.PathLike | None = None, source: dict | None = None,
                   demos: Transitions | None = None, where: str = "samples"
                   ) -> tuple[Library, list[str]]:
    """Fit the models of one task and add them (Alg. 6.4); returns the library and notes.
    With the task's ``demos``, its demonstration model too (docs/design.md §10.8).
    Holds the lock of the library written, so concurrent adds to one library wait for
    each other (each adds to what the one before wrote).  Samples of another domain than
    the library's are refused (named ``where``) before anything is fitted."""
    with models.library_lock(out or lib_dir):
        lib = models.open_or_create(lib_dir, params.max_size, params.fixed_reward)
        lib.check_domain(of_transitions(batch), where)
        kinds = ["transition", "reward"] if params.kind == "both" else [params.kind]
        if lib.fixed_reward:
            kinds = [k for k in kinds if k == "transition"]
        new = [models.NewModel(name, models.fit_model(batch, kind, params, rng), batch,
                        policy=policy if kind == "transition" else None, source=source or {})
               for kind in kinds]
        if demos is not None:
            model = models.fit_demonstration_model(demos, params.end_floor, params.end_radius)
            new.append(models.NewModel(name, model, demos, source=source or {}))
        return models.add_models(lib, new, out)


def describe_library(lib_dir: str) -> str:
    """``armrl models show``."""
    lib = models.open_library(lib_dir)
    lines = [f"{lib.folder}: model library ({'fixed reward, ' if lib.fixed_reward else ''}"
             f"max {lib.max_size['transition']} per list)"]
    for kind, entries in lib.entries.items():
        lines.append(f"  {kind} list: {len(entries)}/{lib.max_size[kind]}")
        lines += [f"    {e.name}: {_describe(lib.model(e), e)}" for e in entries]
    return "\n".join(lines)


def _describe(m, e) -> str:
    """One line about a model of the library."""
    if m.kind == "demonstration":
        ends = ", ".join(f"{n} {mu:.4g} +- {sd:.2g}"
                         for n, mu, sd in zip(m.params["states"], m.mean, m.sd, strict=True))
        return f"ends at {ends} ({m.n_train} end states, radius {m.radius:g} sd)"
    tree = m.tree
    return (f"{m.params['model']} on {', '.join(m.params['inputs'])} (depth {tree.max_depth}, "
            f"{tree.n_leaves} leaves), {e.n_samples} samples, {m.score_kind} score, baseline "
            f"{m.baseline:.3f}, p_reject {m.reject_below:.3f}"
            + (", with policy" if e.policy else ""))


def run(ctx: StageContext) -> dict:
    from armrl.rl.policies import load_policy

    paths = ctx.paths("samples", "more_samples")
    batch = read_batches(paths, ctx.inputs.get("reward"))
    if len(batch) < 2 * ctx.params.min_leaf:
        warnings.warn(f"{paths[0]}: models fitted on {len(batch)} rows, fewer than 2 x "
                      f"min_leaf ({2 * ctx.params.min_leaf}): each is one leaf, whose "
                      "scores say little when matching", ArmrlWarning, stacklevel=2)
    policy = (load_policy(ctx.inputs["policy"], of_transitions(batch))
              if ctx.inputs.get("policy") else None)
    demos = (read_demonstrations([ctx.inputs["expert"]], batch.state_names)
             if ctx.inputs.get("expert") else None)
    previous = ctx.inputs.get("library")
    matrices = {}
    if ctx.outputs.get("matching"):  # how this task matches the library its learners used
        lib = models.open_library(previous) if previous else None  # (Tables 6.1-6.4)
        matrices = {kind: models.matching_matrix(lib, kind, [batch],
                                                 [ctx.task or "batch"]).as_dict()
                    for kind in ("transition", "reward") if lib and lib.entries[kind]}
        atomic_write_text(ctx.outputs["matching"], json.dumps(matrices, indent=2) + "\n")
    source = {"task": ctx.task} if ctx.task else {
        "samples": [str(p) for p in paths], "reward": _text(ctx.inputs.get("reward")),
        "policy": _text(ctx.inputs.get("policy"))}
    _, notes = add_to_library(previous or ctx.outputs["library"], batch, ctx.params,
                              ctx.params.name or ctx.task or Path(paths[0]).stem, ctx.rng(),
                              policy, out=ctx.outputs["library"], source=source, demos=demos,
                              where=str(paths[0]))
    return {"notes": notes, "best_match": {k: m["best"][0] for k, m in matrices.items()}}


def _text(value) -> str | None:
    return None if value is None else str(value)


STAGE = StageSpec(
    name="models",
    help="Make a task's models and add them to a library (created if absent; Alg. 6.4).",
    params=ModelsAddParams,
    run=run,
    outputs={"library": "library", "matching": "matching.json"},
    inputs={"library": InputSpec("the library so far (e.g. prev/models.library)", optional=True),
            "samples": InputSpec("the task's transitions (repeatable)", many=True),
            "more_samples": InputSpec("more of the task's transitions", optional=True,
                                      manifest_only=True),
            "reward": InputSpec(REWARD_HELP, optional=True, words=REWARD_WORDS),
            "policy": InputSpec("the task's best policy, kept with its transition model",
                                optional=True),
            "expert": InputSpec("the task's demonstrations: where they end becomes its "
                                "demonstration model", optional=True)},
    command=Command(
        "models add", argument="library", in_place=True, output="library",
        render=lambda summary, ctx: "\n".join(summary["notes"]), examples=EXAMPLES),
)


@dataclass(frozen=True)
class MatchParams:
    """Parameters of the ``match`` stage.

    Attributes
    ----------
    kind : which list to match: ``"transition"``, ``"reward"``, ``"demonstration"``
        (the ``expert`` files, by where their episodes end) or ``"all"``: every list
        there is something to match with, and the decision per batch (the sources that
        the demonstrations admit, then Alg. 6.3 among them; docs/design.md §10.8).
    """

    kind: str = "transition"

    constraints: ClassVar = {"kind": Choice(("transition", "reward", "demonstration", "all"))}


def run_match(ctx: StageContext) -> dict:
    """One row of the matching matrix per sample (or expert) file; ``all``: every list's
    matrix and the decisions."""
    lib = models.open_library(ctx.inputs["library"])
    kinds = _match_kinds(ctx, lib) if ctx.params.kind == "all" else [ctx.params.kind]
    matrices = {kind: _matrix(ctx, lib, kind) for kind in kinds}
    if ctx.params.kind == "all":
        result = {**matrices, "decisions": _decisions(ctx, lib)}
    else:
        result = matrices[ctx.params.kind]
    if ctx.outputs.get("matching"):
        atomic_write_text(ctx.outputs["matching"], json.dumps(result, indent=2) + "\n")
    return result


def _match_kinds(ctx: StageContext, lib: Library) -> list[str]:
    """The lists ``all`` matches: the non-empty ones it has batches for."""
    kinds = [k for k in ("transition", "reward") if lib.entries[k]]
    if ctx.inputs.get("expert") and lib.entries["demonstration"]:
        kinds.append("demonstration")
    return kinds


def _matrix(ctx: StageContext, lib: Library, kind: str) -> dict:
    """The matching matrix of one list, as JSON data."""
    if kind == "demonstration":
        paths = ctx.paths("expert")
        if not paths:
            raise ParameterError("kind demonstration: give the new task's demonstrations "
                                 "(--expert)")
        batches = [read_demonstrations([p], _demonstration_states(lib)) for p in paths]
    else:
        paths = ctx.paths("samples")
        batches = [_match_batch(lib, p, _reward_of(ctx, kind), kind) for p in paths]
    names = [ctx.task] if ctx.task else [Path(p).stem for p in paths]
    return models.matching_matrix(lib, kind, batches, names).as_dict()


def _decisions(ctx: StageContext, lib: Library) -> list[dict]:
    """Per samples batch: the sources the demonstrations admit, and what Alg. 6.3 matches
    among them (with every expert file's end states as evidence)."""
    ends = [models.end_states(read_demonstrations([p], _demonstration_states(lib)))
            for p in ctx.paths("expert")] if lib.entries["demonstration"] else []
    evidence = [models.demonstration_evidence(lib, e) for e in ends]
    admissible = models.admissible_sources(lib, *evidence)
    out = []
    for path in ctx.paths("samples"):
        found = models.match(lib, _match_batch(lib, path, _reward_of(ctx, "reward"), "reward"),
                      admissible)
        out.append({"batch": ctx.task or Path(path).stem, "admissible": sorted(admissible),
                    "transition": found.key[0], "reward": found.key[1],
                    "biases": found.transition is not None})
    return out


def _demonstration_states(lib: Library) -> tuple[str, ...]:
    """The state variables the library's demonstration models are over."""
    if not lib.entries["demonstration"]:
        raise ParameterError(f"{lib.folder}: the demonstration list is empty")
    model = lib.model(lib.entries["demonstration"][0])
    return tuple(name.removeprefix("s_") for name in model.params["states"])


def _reward_of(ctx: StageContext, kind: str):
    return ctx.inputs.get("reward") or ("true" if kind == "reward" else "own")


def _match_batch(lib: Library, path, reward, kind: str) -> Transitions:
    """A batch to match, of the library's domain; transition matching reads no rewards
    (they may be unknown)."""
    batch = read_samples([path])
    lib.check_domain(of_transitions(batch), str(path))
    if kind == "reward":
        batch.r = rewards_for(batch, samples_env(batch), reward, str(path))
    return batch


def _render_matrix(matrix: dict, ctx: StageContext) -> str:
    if "decisions" not in matrix:
        return _render_one(matrix)
    parts = [_render_one(m) for kind, m in matrix.items() if kind != "decisions"]
    for d in matrix["decisions"]:
        chosen = (f"biases toward transition {d['transition']} / reward {d['reward'] or '-'}"
                  if d["biases"] else "no match (no bias)")
        parts.append(f"decision for {d['batch']}: admitted by the demonstrations: "
                     f"{', '.join(d['admissible']) or 'none'}; {chosen}")
    return "\n\n".join(parts)


def _render_one(matrix: dict) -> str:
    arrays = {k: np.array(matrix[k]) for k in ("scores", "margins") if matrix.get(k) is not None}
    return models.MatchingMatrix(**{**matrix, **arrays}).render()


MATCH_STAGE = StageSpec(
    name="match",
    help="Print the matching matrix: batches x models (Tables 6.1-6.4).",
    params=MatchParams,
    run=run_match,
    outputs={"matching": "matching.json"},
    inputs={"library": InputSpec("the model library"),
            "samples": InputSpec("a batch of transitions to match (repeatable: one row each)",
                                 many=True),
            "reward": InputSpec(REWARD_HELP + "; for reward matching", optional=True,
                                words=REWARD_WORDS),
            "expert": InputSpec("the new task's demonstrations, for the demonstration list "
                                "(repeatable)", optional=True, many=True)},
    command=Command("models match", argument="library", seeded=False, render=_render_matrix,
                    examples=EXAMPLES),
)
