"""Raw haptic logs to demonstration transitions (thesis §3.3.4; docs/design.md §4.2): the
computation behind the ``preprocess`` stage.

Per trial: joint angular velocities -> pen velocity through the Jacobian at
the current joint angles (logged, or integrated from the home angles) ->
centred moving average -> integrate to positions -> downsample to ``rate``
-> acceleration by differencing the velocity -> action -> drop the first
``drop`` steps (reaction time) and cut at the button press.  Every trial is
one episode of ``Transitions`` (domain ``"arm"``, states ``x, xdot``, action
``f``) with the per-row columns ``subject, resistance, goal, trial`` and
``t`` (s in the raw log).

With ``axes`` ``"xy"`` or ``"xyz"`` (by default the index's goal coordinates: a
collection of reaches to goal points) the same steps run on each of those axes and
every trial is an episode of the ``reach`` task: states ``x, y[, z], xdot, ydot[,
zdot]``, actions ``fx, fy[, fz]``, per-row goal columns ``goal`` (x), ``goal_y`` (and
``goal_z``).  A goal with fewer coordinates than the axes lies at 0 on the others (a
1-D trial read in the plane reaches for (goal, 0)); one with more is projected (its
other coordinates are dropped, with a warning).

The action is the force the subject applied, ``f = m*xddot + k*xdot``
(``action="applied"``), so that the arm simulator (docs/design.md §2.2) reproduces the
demonstrated velocities exactly; ``action="net"`` gives the thesis's
``m*xddot``.  The moving average is centred (the thesis does not say; a
trailing one would delay the velocity by ``(window-1)/2`` samples).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from armrl.envs.registry import ARM_WORKSPACE, REACH_WORKSPACE
from armrl.errors import ArmrlWarning, InputDataError, ParameterError
from armrl.haptics.kinematics import PhantomGeometry, cartesian_velocity
from armrl.haptics.subject import AXES, PEN_MASS
from armrl.io.rawlogs import LogChecks, RawTrial, SkippedTrial, TrialEntry, read_raw_logs
from armrl.io.transitions import Transitions
from armrl.params import Choice, Interval, Items, validate_fields

STATE_NAMES = ("x", "xdot")
ACTION_NAMES = ("f",)
SPLIT_KEYS = ("subject", "resistance", "goal", "goal_y", "goal_z", "trial")
AXES_WORDS = ("auto", "x", "xy", "xyz")
GOAL_COLUMNS = ("goal", "goal_y", "goal_z")  # a goal's coordinates, x first, per row


@dataclass(frozen=True)
class PreprocessParams:
    """Parameters of ``preprocess`` (defaults: the thesis's, docs/design.md §4.2).

    Attributes
    ----------
    action : ``"applied"`` (m*xddot + k*xdot) or ``"net"`` (m*xddot, the thesis's).
    axes : the pen's axes kept: ``"x"`` (the arm task), ``"xy"`` or ``"xyz"`` (the
        ``reach`` task in the plane or in space); ``"auto"``: as many as the index's
        goals have coordinates.
    window : moving-average window (samples at ``sample_rate``).
    rate : output rate (Hz); ``sample_rate / rate`` must be a whole number.
    drop : steps dropped at the start of each trial (reaction time).
    on_error : ``"fail"`` on the first bad trial, or ``"skip"`` it and report why.
    split_by : per-row columns to split the output by (e.g. resistance, goal);
        empty: one output.
    sample_rate : rate of the raw logs (Hz).
    mass : pen mass (kg); l1, l2 : link lengths (m).
    home : joint angles (rad) at the start of a trial, when the log has no q1..q3.
    t_tolerance : largest deviation of a raw time step, as a fraction of the period.
    max_joint_speed : largest plausible |dq| (rad/s); above it the log is
        taken to be in degrees and refused.
    select : in a manifest, ``"task"`` keeps the trials of the task's resistance and
        goal (the default, for a folder holding a whole collection); ``"all"`` keeps
        every trial.
    """

    action: str = "applied"
    axes: str = "auto"
    window: int = 10
    rate: float = 200.0
    drop: int = 30
    on_error: str = "fail"
    split_by: tuple[str, ...] = ()
    sample_rate: float = 1000.0
    mass: float = PEN_MASS
    l1: float = PhantomGeometry.l1
    l2: float = PhantomGeometry.l2
    home: tuple[float, float, float] = (0.0, 0.0, 0.0)
    t_tolerance: float = 0.1
    max_joint_speed: float = 10.0
    select: str = "task"

    constraints: ClassVar = {
        "select": Choice(("task", "all")),
        "action": Choice(("applied", "net")), "axes": Choice(AXES_WORDS),
        "window": Interval(1, 1000),
        "rate": Interval(1.0, 100_000.0), "drop": Interval(0), "on_error": Choice(("fail", "skip")),
        "split_by": Items(Choice(SPLIT_KEYS), 0, str), "sample_rate": Interval(1.0, 1_000_000.0),
        "mass": Interval(1e-4, 10.0), "l1": Interval(0.01, 2.0), "l2": Interval(0.01, 2.0),
        "home": Items(Interval(-np.pi, np.pi), 3), "t_tolerance": Interval(0.0, 0.5),
        "max_joint_speed": Interval(1e-3),
    }

    def __post_init__(self) -> None:
        validate_fields(self, "preprocess")
        ratio = self.sample_rate / self.rate
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(f"preprocess: parameter 'rate': sample_rate / rate must be a "
                                 f"whole number >= 1, got {self.sample_rate:g} / {self.rate:g}")

    @property
    def factor(self) -> int:
        """Raw samples per output step."""
        return round(self.sample_rate / self.rate)


@dataclass(frozen=True)
class TrialSummary:
    """One preprocessed trial, for the summary table.

    Attributes
    ----------
    file, subject, resistance, goal, trial : from the index (goal: the goal point, x
        first, on the ``reach`` task's axes).
    steps : transitions kept; time_to_goal : s from the first kept step to the
        first state inside the goal region and stopped (docs/design.md §2.2), NaN if never;
    peak_velocity : largest pen speed (m/s; |xdot| on one axis).
    """

    file: str
    subject: str
    resistance: float
    goal: float | tuple[float, ...]
    trial: int
    steps: int
    time_to_goal: float
    peak_velocity: float


@dataclass
class PreprocessReport:
    """What ``preprocess`` read, kept and skipped."""

    folder: Path
    trials: list[TrialSummary] = field(default_factory=list)
    skipped: list[SkippedTrial] = field(default_factory=list)
    outputs: list[Path] = field(default_factory=list)

    @property
    def trials_read(self) -> int:
        """Trials listed in the index (kept + skipped)."""
        return len(self.trials) + len(self.skipped)

    def as_dict(self) -> dict:
        """A JSON-able summary (for stage records), with one row per task (no path: a
        record's bytes do not depend on where the run's folder is)."""
        steps = np.array([s.steps for s in self.trials])
        return {"trials_read": self.trials_read,
                "trials_kept": len(self.trials),
                "skipped": [{"file": s.file, "reason": s.reason} for s in self.skipped],
                "transitions": int(steps.sum()),
                "median_steps": float(np.median(steps)) if steps.size else None,
                "tasks": [_task_row(k, g, group)
                          for (k, g), group in _by_task(self.trials).items()]}

    def render(self) -> str:
        """The summary table: per task, trials, steps, time to goal, peak velocity; skips."""
        return render_report(self.as_dict(), self.folder)


def render_report(d: dict, folder: str | os.PathLike) -> str:
    """:meth:`PreprocessReport.as_dict` of the raw log ``folder`` as the summary table
    printed by ``armrl preprocess``."""
    goals = [",".join(f"{g:g}" for g in np.atleast_1d(row["goal"])) for row in d["tasks"]]
    w = max([7, *map(len, goals)])  # a goal point: its coordinates, x first
    lines = [f"{folder}: {d['trials_read']} trials read, {d['trials_kept']} kept, "
             f"{len(d['skipped'])} skipped",
             f"{'resistance':>10} {'goal':>{w}} {'trials':>6} {'steps (min-max)':>17} "
             f"{'to goal s':>9} {'peak m/s':>8}"]
    for row, goal in zip(d["tasks"], goals, strict=True):
        to_goal = f"{'-':>9}" if row["to_goal_s"] is None else f"{row['to_goal_s']:9.2f}"
        steps = f"{row['median_steps']:.0f} ({row['min_steps']}-{row['max_steps']})"
        lines.append(f"{row['resistance']:10g} {goal:>{w}} {row['trials']:6d} "
                     f"{steps:>17} {to_goal} {row['peak_m_s']:8.3f}")
    lines.extend(f"skipped {s['file']}: {s['reason']}" for s in d["skipped"])
    return "\n".join(lines)


def _task_row(k: float, g: float | tuple[float, ...], group: list[TrialSummary]) -> dict:
    steps = np.array([s.steps for s in group])
    reach = np.array([s.time_to_goal for s in group])
    return {"resistance": k, "goal": g if isinstance(g, float) else list(g),
            "trials": len(group),
            "median_steps": float(np.median(steps)), "min_steps": int(steps.min()),
            "max_steps": int(steps.max()),
            "to_goal_s": float(np.nanmedian(reach)) if np.isfinite(reach).any() else None,
            "peak_m_s": float(np.median([s.peak_velocity for s in group]))}


def preprocess(raw_dir: str | os.PathLike, params: PreprocessParams = PreprocessParams()
               ) -> tuple[Transitions, PreprocessReport]:
    """Demonstration transitions from a raw log folder (docs/design.md §4.2).

    Parameters
    ----------
    raw_dir : folder with ``trials.csv`` and the trial files (docs/design.md §3.2).
    params : how to preprocess.

    Returns
    -------
    transitions : every kept trial as one episode (ids 0, 1, ... in index order).
    report : trials read, kept (steps, time to goal, peak velocity), skipped and why.

    Raises
    ------
    InputDataError
        Bad input under ``on_error="fail"`` (see :mod:`armrl.io.rawlogs`; here
        also a trial that ends before the dropped prefix), or no good trial.
    """
    checks = LogChecks(sample_rate=params.sample_rate, t_tolerance=params.t_tolerance,
                       max_joint_speed=params.max_joint_speed, goal_range=ARM_WORKSPACE,
                       side_range=REACH_WORKSPACE[1])
    logs = read_raw_logs(raw_dir, params.on_error, checks)
    axes = _axes(raw_dir, params.axes, logs.trials)
    geometry = PhantomGeometry(params.l1, params.l2)
    report = PreprocessReport(Path(raw_dir), skipped=list(logs.skipped))
    parts = []
    for trial in logs.trials:
        try:
            part = trial_transitions(trial, params, geometry, axes)
        except InputDataError as exc:
            if params.on_error == "fail":
                raise
            report.skipped.append(SkippedTrial(trial.entry.file, str(exc)))
            continue
        parts.append((trial.entry, part))
        report.trials.append(_summarize(trial, part, params, len(axes)))
    if not parts:
        raise InputDataError(f"{raw_dir}: no good trial to preprocess "
                             f"({len(report.skipped)} skipped: {report.skipped[0].reason})")
    return _concatenate(parts, len(axes)), report


def _axes(raw_dir: str | os.PathLike, word: str, trials: list[RawTrial]) -> tuple[int, ...]:
    """The pen axes (0 = x, 1 = y, 2 = z) that ``axes`` keeps; ``"auto"``: the goals'."""
    dims = {len(trial.entry.goal_point) for trial in trials}
    d = len(word) if word != "auto" else max(dims, default=1)
    if dims and max(dims) > d:
        warnings.warn(f"{raw_dir}: axes {AXES_WORDS[d]}: the goals have {max(dims)} "
                      f"coordinates; the demonstrations are their projection on "
                      f"{', '.join(AXES[:d])}", ArmrlWarning, stacklevel=3)
    return tuple(range(d))


def pen_states(trial: RawTrial, params: PreprocessParams, geometry: PhantomGeometry,
               axes: tuple[int, ...] = (0,)
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pen time, position and velocity on ``axes`` at ``rate``, from the log start to the
    button press.

    docs/design.md §4.2 steps: Jacobian at the joint angles, centred moving average,
    trapezoidal integration from home (0), downsampling; on each axis alike.

    Returns
    -------
    t : (K,); x, xdot : (K, len(axes)), K = samples up to and including the press /
    factor.

    Raises
    ------
    InputDataError
        If the subject never pressed the button.
    """
    # imported here, not at the top: every armrl command imports this module
    from scipy.integrate import cumulative_trapezoid
    from scipy.ndimage import uniform_filter1d

    data, path = trial.data, trial.path
    pressed = np.flatnonzero(data.button == 1)
    if not pressed.size:
        raise InputDataError(f"{path}: rows 0-{len(data.t) - 1}, column 'button': never 1 "
                             f"(no end-of-trial press to cut at)")
    q = data.q
    if q is None:
        q = np.asarray(params.home) + cumulative_trapezoid(data.dq, data.t, axis=0, initial=0.0)
    xdot = cartesian_velocity(q, data.dq, geometry)[:, list(axes)]
    # centred: for an even window the average covers i - w/2 .. i + w/2 - 1
    xdot = uniform_filter1d(xdot, size=params.window, mode="nearest", axis=0)
    x = cumulative_trapezoid(xdot, data.t, initial=0.0, axis=0)
    keep = np.arange(0, pressed[0] + 1, params.factor)
    return data.t[keep], x[keep], xdot[keep]


def trial_transitions(trial: RawTrial, params: PreprocessParams, geometry: PhantomGeometry,
                      axes: tuple[int, ...] = (0,)) -> dict[str, np.ndarray]:
    """One trial's transitions on ``axes`` as arrays ``t, s, a, s2`` (after the drop and
    the cut): states (positions, then velocities), one applied force per axis.

    Raises
    ------
    InputDataError
        If the trial ends (button press) before the dropped prefix is over.
    """
    t, x, xdot = pen_states(trial, params, geometry, axes)
    if len(t) < params.drop + 2:
        press = int(np.flatnonzero(trial.data.button == 1)[0])
        raise InputDataError(
            f"{trial.path}: row {press}, column 'button': the trial ends {len(t) - 1} steps "
            f"after its start ({params.rate:g} Hz), not after the {params.drop} dropped steps")
    dt = 1.0 / params.rate
    xddot = np.diff(xdot, axis=0) / dt
    f = params.mass * xddot
    if params.action == "applied":
        f = f + trial.entry.resistance * xdot[:-1]
    s = np.column_stack([x, xdot])
    first = params.drop
    return {"t": t[first:-1], "s": s[first:-1], "a": f[first:], "s2": s[first + 1:]}


def task_params(resistance: np.ndarray, goal: np.ndarray, *sides: np.ndarray) -> dict:
    """Environment params of rows with these resistances and goals (``sides``: a goal
    point's y and z columns, for the ``reach`` task: its goal is the list of them).

    ``{"resistance": k, "goal": g}`` for one task; otherwise the constant one
    (if any) plus ``"tasks": [{"resistance": k, "goal": g}, ...]`` in sorted order.
    """
    unique = np.unique(np.column_stack([resistance, goal, *sides]).astype(np.float64), axis=0)
    pairs = [(float(row[0]), float(row[1]) if not sides else [float(g) for g in row[1:]])
             for row in unique]
    if len(pairs) == 1:
        return {"resistance": pairs[0][0], "goal": pairs[0][1]}
    params: dict = {}
    for j, name in enumerate(("resistance", "goal")):
        values = {json_key(p[j]) for p in pairs}
        if len(values) == 1:
            params[name] = pairs[0][j]
    params["tasks"] = [{"resistance": k, "goal": g} for k, g in pairs]
    return params


def _summarize(trial: RawTrial, part: dict[str, np.ndarray], params: PreprocessParams,
               d: int) -> TrialSummary:
    """The trial's summary row: distances and speeds Euclidean over its ``d`` axes (the
    arm's and the reach task's goal region are alike: 0.0054 m, 0.01 m/s)."""
    from armrl.envs.arm import ArmEnv  # here: the simulator's import costs preprocess --help

    s = np.vstack([part["s"], part["s2"][-1:]])
    e = trial.entry
    goal = goal_on_axes(e, d)
    speed = np.linalg.norm(s[:, d:], axis=1)  # |xdot| exactly on one axis
    inside = ((np.linalg.norm(s[:, :d] - goal, axis=1) <= ArmEnv.goal_tolerance)
              & (speed <= ArmEnv.velocity_tolerance))
    first = np.flatnonzero(inside)
    return TrialSummary(file=e.file, subject=e.subject, resistance=e.resistance,
                        goal=e.goal if d == 1 else tuple(goal), trial=e.trial,
                        steps=len(part["t"]),
                        time_to_goal=first[0] / params.rate if first.size else float("nan"),
                        peak_velocity=float(speed.max()))


def goal_on_axes(entry: TrialEntry, d: int) -> np.ndarray:
    """The entry's goal on the first ``d`` axes: its coordinates, 0 where it has none."""
    point = np.zeros(d)
    given = entry.goal_point[:d]
    point[:len(given)] = given
    return point


def json_key(value: float | list[float]) -> float | tuple[float, ...]:
    """A task param as a set member (a goal point is a list)."""
    return tuple(value) if isinstance(value, list) else value


def _concatenate(parts: list[tuple[TrialEntry, dict[str, np.ndarray]]],
                 d: int = 1) -> Transitions:
    """Kept trials as consecutive episodes on ``d`` axes (1: the arm task, 2 or 3: the
    reach task), with their index values as per-row columns."""
    sizes = np.array([len(p["t"]) for _, p in parts])
    n = int(sizes.sum())
    episode = np.repeat(np.arange(len(parts)), sizes)
    starts = np.cumsum(sizes) - sizes
    step = np.arange(n) - np.repeat(starts, sizes)
    terminated = np.zeros(n, dtype=bool)
    terminated[starts + sizes - 1] = True  # the button press ends the episode
    entries = [e for e, _ in parts]
    goals = np.array([goal_on_axes(e, d) for e in entries])
    extra = {
        "subject": np.repeat(np.array([e.subject for e in entries], dtype=object), sizes),
        "resistance": np.repeat([e.resistance for e in entries], sizes).astype(np.float64),
        **{col: np.repeat(goals[:, j], sizes) for j, col in enumerate(GOAL_COLUMNS[:d])},
        "trial": np.repeat([e.trial for e in entries], sizes).astype(np.int64),
        "t": np.concatenate([p["t"] for _, p in parts]),
    }
    names = (STATE_NAMES, ACTION_NAMES, "arm") if d == 1 else (
        AXES[:d] + tuple(f"{a}dot" for a in AXES[:d]), tuple(f"f{a}" for a in AXES[:d]),
        "reach")
    return Transitions(
        episode=episode, step=step,
        s=np.concatenate([p["s"] for _, p in parts]), a=np.concatenate([p["a"] for _, p in parts]),
        s2=np.concatenate([p["s2"] for _, p in parts]), r=np.full(n, np.nan),
        terminated=terminated, truncated=np.zeros(n, dtype=bool),
        state_names=names[0], action_names=names[1], domain=names[2],
        params=task_params(*(extra[c] for c in ("resistance", *GOAL_COLUMNS[:d]))),
        extra=extra)


def take_rows(tr: Transitions, rows: np.ndarray) -> Transitions:
    """The transitions ``rows`` of ``tr``, with their own task params."""
    extra = {name: values[rows] for name, values in tr.extra.items()}
    params = task_params(*(extra[c] for c in ("resistance", *GOAL_COLUMNS) if c in extra)) \
        if {"resistance", "goal"} <= set(extra) else dict(tr.params)
    return Transitions(episode=tr.episode[rows], step=tr.step[rows], s=tr.s[rows], a=tr.a[rows],
                       s2=tr.s2[rows], r=tr.r[rows], terminated=tr.terminated[rows],
                       truncated=tr.truncated[rows], state_names=tr.state_names,
                       action_names=tr.action_names, domain=tr.domain, params=params,
                       extra=extra)


def _by_task(trials: list[TrialSummary]
             ) -> dict[tuple[float, float | tuple[float, ...]], list[TrialSummary]]:
    groups: dict[tuple[float, float], list[TrialSummary]] = {}
    for s in sorted(trials, key=lambda s: (s.resistance, s.goal)):
        groups.setdefault((s.resistance, s.goal), []).append(s)
    return groups
