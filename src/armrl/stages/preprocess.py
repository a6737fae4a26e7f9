"""Stage ``preprocess``: raw haptic logs to demonstration transitions, written as one file
or one file per group (thesis §3.3.4; the computation is :mod:`armrl.haptics.demonstrations`,
docs/design.md §4.2)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError, ParameterError
from armrl.haptics.demonstrations import (
    GOAL_COLUMNS,
    PreprocessParams,
    PreprocessReport,
    preprocess,
    render_report,
    take_rows,
)
from armrl.io.atomic import atomic_dir, atomic_write_text, check_replaceable
from armrl.io.transitions import Transitions, write_transitions
from armrl.stages.base import OUTPUT_MARK, Command, InputSpec, StageContext, StageSpec


def split_transitions(tr: Transitions, by: tuple[str, ...]) -> dict[str, Transitions]:
    """Split transitions into groups of equal per-row values of the columns ``by``.

    Parameters
    ----------
    tr : transitions with the per-row columns named in ``by`` (in ``tr.extra``).
    by : column names, e.g. ``("resistance", "goal")``.

    Returns
    -------
    ``{name: Transitions}`` in order of first appearance, ``name`` like
    ``"resistance=0.5_goal=0.0528"`` (a goal point: ``"goal=0.06,0.03,-0.02"``, ``goal``
    naming all its coordinates); each group keeps its episode ids and gets
    the task params of its rows (see :func:`task_params`).

    Raises
    ------
    ParameterError
        If a column is not among ``tr.extra``.
    """
    for col in by:
        if col not in tr.extra:
            raise ParameterError(f"split_by: no per-row column '{col}' (have: "
                                 f"{', '.join(sorted(tr.extra)) or 'none'})")
    if not by:
        return {"all": tr}
    codes, labels = [], []
    for col in by:
        values = _split_column(tr, col)
        uniq, inverse = np.unique(values, axis=0 if values.ndim > 1 else None,
                                  return_inverse=True)
        codes.append(inverse.reshape(-1))
        labels.append([",".join(map(_label, np.atleast_1d(u))) for u in uniq])
    combos, first, group = np.unique(np.column_stack(codes), axis=0, return_index=True,
                                     return_inverse=True)
    group = group.reshape(-1)
    out = {}
    for g in np.argsort(first):  # one pass per group
        name = "_".join(f"{c}={labels[j][combos[g, j]]}" for j, c in enumerate(by))
        out[name] = take_rows(tr, np.flatnonzero(group == g))
    return out


def write_demonstrations(tr: Transitions, out: str | os.PathLike,
                         split_by: tuple[str, ...] = ()) -> list[Path]:
    """Write ``tr`` atomically: one Parquet file at ``out``, or with ``split_by``
    a folder ``out`` holding ``<group>.parquet`` per group of :func:`split_transitions`.

    Returns
    -------
    The paths written.
    """
    out = Path(out)
    if not split_by:
        write_transitions(out, tr)
        return [out]
    groups = split_transitions(tr, split_by)
    check_split_folder(out)
    with atomic_dir(out) as tmp:
        for name, group in groups.items():
            write_transitions(tmp / f"{name}.parquet", group)
        atomic_write_text(tmp / OUTPUT_MARK, json.dumps({"written_by": "armrl preprocess"})
                          + "\n")
    return [out / f"{name}.parquet" for name in groups]


def check_split_folder(out: str | os.PathLike) -> None:
    """``--split-by`` replaces its folder whole: only one armrl wrote (or a new one)."""
    check_replaceable(out, OUTPUT_MARK, "a folder 'armrl preprocess --split-by' wrote")


def run_preprocess(raw_dir: str | os.PathLike, out: str | os.PathLike,
                   params: PreprocessParams | None = None) -> PreprocessReport:
    """:func:`preprocess` then :func:`write_demonstrations`; nothing is written on error."""
    params = params or PreprocessParams()
    tr, report = preprocess(raw_dir, params)
    report.outputs = write_demonstrations(tr, out, params.split_by)
    return report


def _split_column(tr: Transitions, col: str) -> np.ndarray:
    """The per-row values ``col`` splits by: for ``goal`` on the reach task, the whole
    goal point (rows of its coordinates)."""
    if col == "goal" and "goal_y" in tr.extra:
        return np.column_stack([tr.extra[c] for c in GOAL_COLUMNS if c in tr.extra])
    return np.asarray(tr.extra[col])


def _label(value: object) -> str:
    """A per-row value as it appears in a group name (shortest float repr, ints as ints)."""
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def run(ctx: StageContext) -> dict:
    params = ctx.params
    if params.split_by and ctx.task is not None:
        raise ParameterError("preprocess: parameter 'split_by': a manifest stage writes one "
                             "file; give each task its own stage instead")
    if params.split_by and ctx.outputs.get("transitions"):
        check_split_folder(ctx.outputs["transitions"])  # before the computation
    axes = _task_axes(ctx)
    if axes is not None and params.axes not in ("auto", axes):
        raise ParameterError(f"preprocess: parameter 'axes': task {ctx.task} moves on "
                             f"{axes}, not {params.axes}")
    tr, report = preprocess(ctx.inputs["raw"], params)
    if axes is not None and len(tr.state_names) != 2 * len(axes):
        raise InputDataError(f"{ctx.inputs['raw']}: its goals have "
                             f"{len(tr.state_names) // 2} coordinates, task {ctx.task} moves "
                             f"on {axes} (parameter 'axes': {axes})")
    if params.select == "task":
        tr = _task_trials(tr, ctx)
    written = write_demonstrations(tr, ctx.outputs["transitions"], params.split_by)
    return {**report.as_dict(), "episodes_written": tr.n_episodes,
            "transitions_written": len(tr), "files_written": len(written)}


def _task_axes(ctx: StageContext) -> str | None:
    """The axes a manifest task moves on: ``"x"`` for the arm, ``"xy"`` / ``"xyz"`` for a
    reach by its goal's length; None outside a manifest."""
    if ctx.task is None:
        return None
    return "xyz"[:len(np.atleast_1d(ctx.env_params["goal"]))]


def _task_trials(tr: Transitions, ctx: StageContext) -> Transitions:
    """The trials of the manifest task's resistance and goal (every coordinate of a goal
    point)."""
    if ctx.task is None:
        raise ParameterError("preprocess: parameter 'select': 'task' needs a manifest task")
    k, g = ctx.env_params["resistance"], np.atleast_1d(ctx.env_params["goal"])
    match = np.isclose(tr.extra["resistance"], k)
    for c, value in zip(GOAL_COLUMNS[:len(g)], g, strict=True):  # run() matched the axes
        match &= np.isclose(tr.extra[c], value)
    rows = np.flatnonzero(match)
    if not rows.size:
        goal = ",".join(f"{v:g}" for v in g)
        raise InputDataError(f"{ctx.inputs['raw']}: no trial with resistance {k:g} and "
                             f"goal {goal} (task {ctx.task})")
    return take_rows(tr, rows)


def _render(summary: dict, ctx: StageContext) -> str:
    out = ctx.outputs["transitions"]
    return render_report(summary, ctx.inputs["raw"]) + "\n" + (
        f"wrote {out}" if summary["files_written"] == 1 and not ctx.params.split_by
        else f"wrote {summary['files_written']} file{'s' * (summary['files_written'] > 1)} "
        f"to {out}")


STAGE = StageSpec(
    name="preprocess",
    domains=("arm", "reach"),
    help="Turn raw haptic logs (joint velocities at 1 kHz) into demonstration transitions.",
    params=PreprocessParams,
    run=run,
    outputs={"transitions": "transitions.parquet"},
    inputs={"raw": InputSpec("raw log folder (trials.csv + trial files)")},
    command=Command(
        "preprocess", argument="raw", output="transitions", output_kind="any",
        fixed={"select": "all"}, seeded=False, render=_render,
        output_help="Demonstrations Parquet file (a folder with --split-by).",
        examples="""\
  armrl preprocess raw/ -o demos.parquet
  armrl preprocess raw/ -o demos/ --split-by resistance,goal --on-error skip
  armrl preprocess raw/ -o demos.parquet --action net --window 10 --rate 200 --drop 30
  armrl preprocess raw3d/ -o reach.parquet       # goal points: the reach task's axes"""),
)
