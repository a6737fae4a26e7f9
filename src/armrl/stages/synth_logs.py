"""Stage ``synth_logs``: raw haptic logs of simulated people (docs/design.md §3.2, §4.3).

Writes a raw log folder in the docs/design.md §3.2 layout, by default the thesis's
collection (§3.3.6: 5 goals x 5 resistances x 10 trials), with the ground
truth of every trial beside it (``<trial>.truth.parquet``: pen position,
velocity, acceleration and applied force at 1 kHz) and a ``synthetic.json``
that labels the folder as synthetic and records how it was made.  The whole
folder is written atomically.  The simulated person is
:mod:`armrl.haptics.subject`.
"""

from __future__ import annotations

import itertools
import json
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from armrl import __version__
from armrl.errors import ParameterError
from armrl.haptics.kinematics import PhantomGeometry
from armrl.haptics.subject import AXES, PEN_MASS, SubjectModel, draw_person, simulate_trial
from armrl.io.atomic import atomic_dir, atomic_write_text, check_replaceable
from armrl.io.rawlogs import TrialData, TrialEntry, write_index, write_trial
from armrl.lazy import Deferred
from armrl.params import Choice, Interval, Items, validate_fields
from armrl.stages.base import Command, StageContext, StageSpec

# imported on first use (docs/design.md §14, "Start-up")
pa = Deferred("pyarrow")
pq = Deferred("pyarrow.parquet")

GOALS = (0.0528, 0.0726, 0.0792, 0.1017, 0.1081)  # m (thesis §3.3.6)
RESISTANCES = (0.0, 0.5, 1.5, 2.5, 3.0)  # N s/m (thesis §3.3.6)
REACH_GOALS = ((0.05, 0.02, 0.0), (0.06, -0.03, 0.02), (0.07, 0.03, -0.03),
               (0.09, -0.04, -0.03), (0.1, 0.03, 0.03))
"""Five goal points in space (m, x first) 0.054-0.109 m from home, about the thesis's
goal distances in five directions: the reach benchmarks' protocol (``bench/reach.py``,
``bench/preprocess.py --reach``); their first two coordinates are its goals in the plane."""
TRUTH_SUFFIX = ".truth.parquet"
LABEL_NAME = "synthetic.json"


@dataclass(frozen=True)
class SynthLogsParams:
    """Parameters of ``synth_logs``.

    Attributes
    ----------
    goals : goal positions (m from home); default the thesis's five.  With ``goal_y``,
        each goal point's x.
    goal_y : each goal point's y (m), one per goal: reaches in the plane (the ``reach``
        task's goals); empty (the default): the 1-D task.
    goal_z : each goal point's z (m), one per goal, with ``goal_y``: reaches in space.
    resistances : resistance constants k (N s/m); default the thesis's five.
    trials : trials per subject, goal and resistance.
    subjects : number of simulated people (ids s01, s02, ...).
    format : trial file format, ``"csv"`` or ``"parquet"``.
    angles : also log the joint angles ``q1..q3`` (docs/design.md §3.2 makes them optional).
    sample_rate : logging rate (Hz).
    mass : pen mass (kg); l1, l2 : link lengths (m).
    model : the simulated person's population parameters.
    collection : in a manifest, ``"task"`` (only the task's own goal and resistance, the
        default) or ``"all"`` (every goal x resistance of the parameters).
    """

    goals: tuple[float, ...] = GOALS
    goal_y: tuple[float, ...] = ()
    goal_z: tuple[float, ...] = ()
    resistances: tuple[float, ...] = RESISTANCES
    trials: int = 10
    subjects: int = 1
    format: str = "csv"
    angles: bool = False
    sample_rate: float = 1000.0
    mass: float = PEN_MASS
    l1: float = PhantomGeometry.l1
    l2: float = PhantomGeometry.l2
    model: SubjectModel = field(default_factory=SubjectModel)
    collection: str = "task"

    constraints: ClassVar = {
        "collection": Choice(("task", "all")),
        "goals": Items(Interval(0.005, 0.14)), "goal_y": Items(Interval(-0.07, 0.07), 0),
        "goal_z": Items(Interval(-0.07, 0.07), 0), "resistances": Items(Interval(0.0, 10.0)),
        "trials": Interval(1, 10_000), "subjects": Interval(1, 99),
        "format": Choice(("csv", "parquet")), "sample_rate": Interval(100.0, 100_000.0),
        "mass": Interval(1e-4, 10.0), "l1": Interval(0.01, 2.0), "l2": Interval(0.01, 2.0),
    }

    def __post_init__(self) -> None:
        validate_fields(self, "synth_logs")
        for name in ("goal_y", "goal_z"):
            given = getattr(self, name)
            if given and len(given) != len(self.goals):
                raise ParameterError(f"synth_logs: parameter '{name}': one per goal "
                                     f"({len(self.goals)}), got {len(given)}")
        if self.goal_z and not self.goal_y:
            raise ParameterError("synth_logs: parameter 'goal_z': a goal in space needs its "
                                 "goal_y too")

    @property
    def points(self) -> list[tuple[float, ...]]:
        """Each goal's coordinates, x first (one coordinate for the 1-D task)."""
        return list(zip(self.goals, *(c for c in (self.goal_y, self.goal_z) if c),
                        strict=True))

    def label(self) -> dict:
        """The parameters as ``synthetic.json`` records them (a 1-D collection's without
        the empty goal-point fields: its label is the one written before they existed)."""
        out = asdict(self)
        for name in ("goal_y", "goal_z"):
            if not out[name]:
                del out[name]
        return out


@dataclass
class SynthLogsSummary:
    """What ``synth_logs`` wrote.

    Attributes
    ----------
    folder : the raw log folder; entries : its index rows, in order.
    samples : (n_trials,) logged samples per trial.
    button_times : (n_trials,) s from the log start to the button press.
    corrections : (n_trials,) corrective sub-movements per trial.
    peak_force : (n_trials,) largest |applied force| (N) of each trial.
    peak_speed : (n_trials,) largest |pen velocity| (m/s) of each trial.
    """

    folder: Path
    entries: list[TrialEntry]
    samples: np.ndarray
    button_times: np.ndarray
    corrections: np.ndarray
    peak_force: np.ndarray
    peak_speed: np.ndarray

    def as_dict(self) -> dict:
        """A JSON-able summary (for stage records; no path: a record's bytes do not depend
        on where the run's folder is)."""
        return {"trials": len(self.entries),
                "samples": int(self.samples.sum()),
                "median_button_time_s": float(np.median(self.button_times)),
                "corrected_trials": int((self.corrections > 0).sum()),
                "max_force_n": float(self.peak_force.max()),
                "max_speed_m_s": float(self.peak_speed.max())}

    def render(self) -> str:
        """A few lines for the terminal."""
        return render_summary(self.as_dict(), self.folder)


def render_summary(d: dict, folder: str | os.PathLike) -> str:
    """:meth:`SynthLogsSummary.as_dict` of the log ``folder`` as a few lines for the
    terminal."""
    return (f"wrote {d['trials']} synthetic trials ({d['samples']} samples) to {folder}\n"
            f"button press after {d['median_button_time_s']:.2f} s (median); "
            f"{d['corrected_trials']} trials with a corrective sub-movement; "
            f"max |f| {d['max_force_n']:.2f} N, max speed {d['max_speed_m_s']:.2f} m/s")


def synth_logs(out_dir: str | os.PathLike, params: SynthLogsParams = SynthLogsParams(),
               seed: int = 0) -> SynthLogsSummary:
    """Write a synthetic raw log folder to ``out_dir``, atomically (format:
    docs/raw_logs.md).

    Trials are ordered by subject, resistance, goal, trial.  Each trial's
    random stream is keyed by (seed, subject, resistance, goal, trial): by the
    values (in micro-units), not their positions in the lists, so a trial does
    not change when other goals or resistances are added or removed.

    Returns
    -------
    SynthLogsSummary
    """
    check_replaceable(out_dir, LABEL_NAME, "a synth-logs folder")
    geometry = PhantomGeometry(params.l1, params.l2)
    entries, stats = [], []
    with atomic_dir(out_dir) as tmp:
        for si in range(params.subjects):
            person = draw_person(params.model, _rng(seed, si))
            for k, goal, ti in itertools.product(params.resistances, params.points,
                                                 range(params.trials)):
                rng = _rng(seed, si, _micro(k), *(_micro(g) for g in goal), ti)
                trial = simulate_trial(goal, k, person, rng, params.model, geometry,
                                       params.mass, params.sample_rate)
                name = "_".join(f"{g:g}" for g in goal)
                entries.append(_write(tmp, trial, params, TrialEntry(
                    f"s{si + 1:02d}_k{k:g}_g{name}_t{ti + 1:02d}.{params.format}",
                    f"s{si + 1:02d}", float(k), float(goal[0]), ti + 1, row=len(entries),
                    goal_yz=tuple(float(g) for g in goal[1:]))))
                stats.append((len(trial.t), trial.events["button_time"],
                              trial.events["corrections"],
                              *_peaks(trial.truth, AXES[:len(goal)])))
        write_index(tmp, entries)
        label = {"synthetic": True, "generator": "armrl synth-logs",
                 "armrl_version": __version__, "params": params.label(), "seed": seed}
        atomic_write_text(tmp / LABEL_NAME, json.dumps(label, indent=2, sort_keys=True) + "\n")
    columns = np.array(stats, dtype=np.float64).T
    return SynthLogsSummary(Path(out_dir), entries, columns[0].astype(np.int64), columns[1],
                            columns[2].astype(np.int64), columns[3], columns[4])


def _peaks(truth: dict[str, np.ndarray], axes: tuple[str, ...]) -> tuple[float, float]:
    """The largest |applied force| (N) and |pen velocity| (m/s) on any of the goal's axes
    (each axis has its own bound in the simulators)."""
    forces = ["f"] + [f"f{a}" for a in axes[1:]]
    return (max(float(np.abs(truth[c]).max()) for c in forces),
            max(float(np.abs(truth[f"{a}dot"]).max()) for a in axes))


def read_truth(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The ground truth written beside a synthetic trial (name -> (n,) array)."""
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def truth_path(trial_path: str | os.PathLike) -> Path:
    """Where the ground truth of a synthetic trial file lives."""
    trial_path = Path(trial_path)
    return trial_path.with_name(trial_path.stem + TRUTH_SUFFIX)


def _write(folder: Path, trial, params: SynthLogsParams, entry: TrialEntry) -> TrialEntry:
    """One trial's log file and its ground truth beside it."""
    write_trial(folder / entry.file, TrialData(trial.t, trial.dq, trial.button,
                                               trial.q if params.angles else None))
    _write_truth(truth_path(folder / entry.file), trial.truth)
    return entry


def _write_truth(path: Path, truth: dict[str, np.ndarray]) -> None:
    table = pa.table({name: pa.array(values, pa.float64()) for name, values in truth.items()})
    pq.write_table(table, path)


def _micro(value: float) -> int:
    """A goal coordinate (m) or resistance (N s/m) as a whole number of micro-units, for
    stream keys (which take no negative number: a negative y or z wraps past 2**32)."""
    return round(value * 1e6) % 2**32


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def run(ctx: StageContext) -> dict:
    params = ctx.params
    if params.collection == "task":
        if ctx.task is None:
            raise ParameterError("synth_logs: parameter 'collection': 'task' needs a manifest "
                                 "task; give 'all' with goals and resistances")
        goal = np.atleast_1d(ctx.env_params["goal"])  # a reach task's goal is a point
        params = replace(params, goals=(goal[0],), goal_y=tuple(goal[1:2]),
                         goal_z=tuple(goal[2:3]), resistances=(ctx.env_params["resistance"],))
    summary = synth_logs(ctx.outputs["raw"], params, ctx.seed)
    return {k: v for k, v in summary.as_dict().items() if not isinstance(v, list)}


STAGE = StageSpec(
    name="synth_logs",
    domains=("arm", "reach"),
    help="Write raw haptic logs of simulated people reaching for goals (synthetic).",
    params=SynthLogsParams,
    run=run,
    outputs={"raw": "raw"},
    command=Command(
        "synth-logs", output="raw", output_kind="folder", fixed={"collection": "all"},
        render=lambda summary, ctx: render_summary(summary, ctx.outputs["raw"]),
        output_help="Raw log folder to write (replaced whole; refused if it holds other data).",
        examples="""\
  armrl synth-logs -o raw/                       # the thesis's 5 goals x 5 resistances x 10
  armrl synth-logs -o raw/ --goals 0.0528,0.1081 --resistances 3.0 --trials 5 --seed 1
  armrl synth-logs -o raw3d/ --goals 0.06,0.08 --goal-y 0.03,0 --goal-z -0.02,0.04"""),
)
