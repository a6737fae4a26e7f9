"""A simulated person doing the thesis's Fitts' task on the PHANToM (thesis §3.3.3, §3.3.6).

One trial, in order:

1. **Reaction delay**, log-normal around ``reaction_median`` (250 ms).
2. **Primary sub-movement**: a minimum-jerk reach (Flash & Hogan 1985) whose
   duration follows Fitts' law (Shannon form) for the target width
   2 x 0.0054 m, lengthened in proportion to the resistance (people slow
   down under a viscous load), times a per-trial log-normal factor.  The
   aimed endpoint falls short by ``undershoot`` of the distance and scatters
   with a standard deviation that grows with the average speed ``D/T``
   (Schmidt et al. 1979), hence with the distance.  If the reach so planned
   needs more applied force than ``peak_force`` against the pen mass and the
   resistance, or a higher peak speed than ``peak_speed``, it is slowed down
   until it does not (these two keep the demonstrations inside the arm
   simulator's bounds, 1 N and 0.5 m/s, noise included).
3. **Signal-dependent motor noise** (Harris & Wolpert 1998): the executed
   velocity is the planned one times ``1 + eps(t)``, ``eps`` a Gaussian noise
   of standard deviation ``motor_noise`` through a cascade of first-order
   low-pass filters (30, 40, 40 ms: Harris & Wolpert's muscle-like 30/40 ms
   filter, plus one stage so that ``eps'`` is smooth too).  The force
   perturbation is then ``eps*f_planned + m*xdot_planned*eps'``: proportional
   to the motor command and zero at rest; it also scatters the endpoint, more
   for longer reaches.
4. **Corrective sub-movements** (Meyer et al. 1988): when a sub-movement ends
   outside the target, another minimum-jerk sub-movement from where it ended
   toward the target centre follows after a short latency (at most
   ``max_corrections``).
5. **Hold** in the target (log-normal), then the **button press**; the log
   goes on for ``tail`` s, in which the person starts moving back home.

The applied force is ``f = m*xddot + k*xdot`` (it compensates the resistance).
The pen's y and z wobble against the device's walls (smooth noise of
``wall_noise`` m, faded in with the primary reach).  Joint angles come from the
inverse kinematics and the log holds what the slot-timing sensors report
(:mod:`armrl.haptics.sensors`).  Every random draw comes from the generator
passed in.

A goal point of 2 or 3 coordinates (x, y[, z]; the ``reach`` task) makes every
sub-movement a straight minimum-jerk path in the plane or in space: its
duration from Fitts' law on the Euclidean distance, its force and speed limits
on the norms, its endpoint scattered on every axis, the motor noise drawn
independently per axis, and a correction follows while the endpoint lies
farther than 0.0054 m from the goal.  Only the axes the goal leaves free wobble
against a wall (z in the plane, none in space).  A goal of one coordinate is
the 1-D task, with the same random draws in the same order as a float goal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from armrl.haptics.kinematics import (
    DEFAULT_GEOMETRY,
    PhantomGeometry,
    inverse_kinematics,
    joint_velocity,
)
from armrl.haptics.minjerk import (
    PEAK_SPEED_SHAPE,
    effort_duration,
    fitts_duration,
    minimum_jerk_shape,
)
from armrl.haptics.noise import smooth_noise
from armrl.haptics.sensors import DEFAULT_ENCODER, SlotEncoder, sense_joint_velocities
from armrl.params import Interval, Items, validate_fields

AXES = ("x", "y", "z")
PEN_MASS = 0.0843  # kg (thesis §3.3.4)
GOAL_HALF_WIDTH = 0.0054  # m (thesis §3.3.5)
SAMPLE_RATE = 1000.0  # Hz, the data card's read rate (thesis §3.3.3)


@dataclass(frozen=True)
class SubjectModel:
    """Population parameters of the simulated person (our choices; references in the docs).

    Attributes
    ----------
    reaction_median : median reaction delay (s); reaction_sigma : its log-sd.
    fitts_a : Fitts' law intercept (s); fitts_b : slope (s/bit).
    target_width : W in Fitts' law (m), 2 x 0.0054.
    load_slowing : relative lengthening of a sub-movement per unit resistance
        (per N s/m): the duration is ``fitts * (1 + load_slowing * k)``.
    duration_sigma : log-sd of the per-trial duration factor (clipped to 2 sd).
    peak_force : largest applied force (N) a person plans for a sub-movement.
    peak_speed : largest pen speed (m/s) a person plans for a sub-movement.
    undershoot : fraction of the remaining distance the aimed endpoint falls short.
    scatter_base : endpoint standard deviation at zero speed (m).
    scatter_slope : growth of the endpoint standard deviation with ``D/T`` (s).
    motor_noise : standard deviation of the multiplicative velocity noise.
    muscle_taus : time constants of the motor-noise filter cascade (s).
    correction_latency : median pause before a corrective sub-movement (s).
    hold_median : median hold in the target before the button press (s).
    timing_sigma : log-sd of the correction latency, the hold and the return delay.
    max_corrections : most corrective sub-movements per trial.
    wall_noise : standard deviation of y and z against the walls (m).
    wall_taus : time constants of the wall wobble filter (s).
    return_delay : median delay from the button press to the move back home (s).
    tail : recording length after the button press (s).
    person_sigma : log-sd of a person's reaction median and Fitts' a and b
        around the population values.
    """

    reaction_median: float = 0.25
    reaction_sigma: float = 0.2
    fitts_a: float = 0.2
    fitts_b: float = 0.13
    load_slowing: float = 0.15
    target_width: float = 2.0 * GOAL_HALF_WIDTH
    duration_sigma: float = 0.08
    peak_force: float = 0.7
    peak_speed: float = 0.38
    undershoot: float = 0.02
    scatter_base: float = 0.0005
    scatter_slope: float = 0.025
    motor_noise: float = 0.05
    muscle_taus: tuple[float, ...] = (0.03, 0.04, 0.04)
    correction_latency: float = 0.05
    hold_median: float = 0.12
    timing_sigma: float = 0.3
    max_corrections: int = 3
    wall_noise: float = 0.0005
    wall_taus: tuple[float, ...] = (0.1, 0.1)
    return_delay: float = 0.15
    tail: float = 0.3
    person_sigma: float = 0.1

    constraints: ClassVar = {
        **{name: Interval(0.0) for name in (
            "reaction_median", "reaction_sigma", "fitts_a", "duration_sigma", "undershoot",
            "scatter_base", "scatter_slope", "motor_noise", "correction_latency", "hold_median",
            "timing_sigma", "wall_noise", "return_delay", "tail", "person_sigma",
            "load_slowing")},
        "fitts_b": Interval(1e-6), "target_width": Interval(1e-6), "peak_force": Interval(1e-6),
        "peak_speed": Interval(1e-3),
        "muscle_taus": Items(Interval(1e-4), 1), "wall_taus": Items(Interval(1e-4), 1),
        "max_corrections": Interval(0, 10),
    }

    def __post_init__(self) -> None:
        validate_fields(self, "subject model")


@dataclass(frozen=True)
class Person:
    """One simulated person: the parameters that differ between people."""

    reaction_median: float  # s
    fitts_a: float  # s
    fitts_b: float  # s/bit


def draw_person(model: SubjectModel, rng: np.random.Generator) -> Person:
    """A person whose reaction median and Fitts' a, b scatter log-normally around the model's."""
    f = np.exp(model.person_sigma * rng.standard_normal(3))
    return Person(float(model.reaction_median * f[0]), float(model.fitts_a * f[1]),
                  float(model.fitts_b * f[2]))


@dataclass
class SimulatedTrial:
    """One simulated trial: the raw log (at ``sample_rate``) and its ground truth.

    Attributes
    ----------
    t : (n,) s; dq : (n, 3) sensor readings (rad/s); button : (n,) int8 0/1;
    q : (n, 3) true joint angles (rad).
    truth : name -> (n,) array: ``t, x, y, z, xdot, ydot, zdot, xddot, f`` (pen
        position m, velocity m/s, acceleration m/s^2, applied force N) and
        ``q1..q3`` (rad), ``dq1..dq3`` (rad/s, exact).
    events : movement onset, button time (s), number of corrective sub-movements.
    """

    t: np.ndarray
    dq: np.ndarray
    button: np.ndarray
    q: np.ndarray
    truth: dict[str, np.ndarray]
    events: dict[str, float] = field(default_factory=dict)


@dataclass
class _Plan:
    """Sub-movements on the fine grid: start index and executed velocity samples."""

    starts: list[int] = field(default_factory=list)
    velocities: list[np.ndarray] = field(default_factory=list)
    primary_duration: float = 0.0
    corrections: int = 0


def simulate_trial(goal: float | Sequence[float], resistance: float, person: Person,
                   rng: np.random.Generator,
                   model: SubjectModel = SubjectModel(),
                   geometry: PhantomGeometry = DEFAULT_GEOMETRY, mass: float = PEN_MASS,
                   sample_rate: float = SAMPLE_RATE, encoder: SlotEncoder = DEFAULT_ENCODER,
                   oversample: int = 10) -> SimulatedTrial:
    """Simulate one reach from home to ``goal`` under ``resistance`` (see the module docstring).

    Parameters
    ----------
    goal : target position on x (m from home), or a goal point (x, y[, z]) (m);
        resistance : k (N s/m).
    person : who moves; rng : every random draw of the trial.
    model, geometry, mass, sample_rate, encoder : the person's model, the device.
    oversample : fine-grid points per logged sample (the continuous trajectory
        and the slot crossings are computed on the fine grid).

    Returns
    -------
    SimulatedTrial
    """
    goal = np.atleast_1d(np.asarray(goal, dtype=np.float64))
    d = len(goal)
    fs = sample_rate * oversample
    onset = _lognormal(rng, person.reaction_median, model.reaction_sigma)
    plan, x_end, t_last = _plan_reach(goal, resistance, onset, person, model, mass, fs, rng)
    t_button = t_last + _lognormal(rng, model.hold_median, model.timing_sigma)
    t_back = t_button + _lognormal(rng, model.return_delay, model.timing_sigma)
    _, back_v, _ = _submovement(-x_end, -x_end, resistance, person, model, mass, fs, rng)
    plan.starts.append(round(t_back * fs))
    plan.velocities.append(back_v)

    n_log = int(np.ceil((t_button + model.tail) * sample_rate)) + 1
    n_fine = (n_log - 1) * oversample + 1
    t_fine = np.arange(n_fine) / fs
    xdot = np.zeros((n_fine, d))  # the goal's axes
    for start, v in zip(plan.starts, plan.velocities, strict=True):
        stop = min(start + len(v), n_fine)
        if stop > start:
            xdot[start:stop] += v[:stop - start]
    # imported here, not at the top: every armrl command imports this module
    from scipy.integrate import cumulative_trapezoid

    x = cumulative_trapezoid(xdot, dx=1.0 / fs, initial=0.0, axis=0)
    xddot = np.gradient(xdot, 1.0 / fs, axis=0)

    fade = minimum_jerk_shape((t_fine - onset) / plan.primary_duration)[0]
    walls = [model.wall_noise * fade * smooth_noise(n_fine, 1.0 / fs, model.wall_taus, rng)
             for _ in range(3 - d)]  # the axes the goal leaves free, against the walls
    p = np.column_stack([x, *walls])
    pdot = np.column_stack([xdot, *(np.gradient(w, 1.0 / fs) for w in walls)])
    q = inverse_kinematics(p, geometry)
    dq_true = joint_velocity(q, pdot, geometry)

    t = np.arange(n_log) / sample_rate
    jitter = np.clip(encoder.jitter * rng.standard_normal(n_log), -3 * encoder.jitter,
                     3 * encoder.jitter)
    read_times = np.clip(t + jitter, 0.0, t[-1])
    dq = sense_joint_velocities(t_fine, q, read_times, encoder)

    log = slice(None, None, oversample)
    f = mass * xddot[log] + resistance * xdot[log]
    truth = {"t": t, "x": p[log, 0], "y": p[log, 1], "z": p[log, 2], "xdot": pdot[log, 0],
             "ydot": pdot[log, 1], "zdot": pdot[log, 2], "xddot": xddot[log, 0], "f": f[:, 0]}
    for i, axis in enumerate(AXES[1:d], start=1):  # the goal's other axes
        truth.update({f"{axis}ddot": xddot[log, i], f"f{axis}": f[:, i]})
    truth.update({f"q{j + 1}": q[log, j] for j in range(3)})
    truth.update({f"dq{j + 1}": dq_true[log, j] for j in range(3)})
    events = {"onset": onset, "button_time": t_button, "corrections": plan.corrections}
    return SimulatedTrial(t=t, dq=dq, button=(t >= t_button).astype(np.int8), q=q[log],
                          truth=truth, events=events)


def _plan_reach(goal: np.ndarray, resistance: float, onset: float, person: Person,
                model: SubjectModel, mass: float, fs: float,
                rng: np.random.Generator) -> tuple[_Plan, np.ndarray, float]:
    """Primary and corrective sub-movements toward ``goal`` (d,); returns the plan, end
    position (d,) and end time."""
    plan = _Plan()
    x, t0 = np.zeros_like(goal), onset
    for i in range(1 + model.max_corrections):
        remaining = goal - x
        duration, v, disp = _submovement(remaining, remaining * (1.0 - model.undershoot),
                                         resistance, person, model, mass, fs, rng)
        plan.starts.append(round(t0 * fs))
        plan.velocities.append(v)
        if i == 0:
            plan.primary_duration = duration
        x += disp
        t0 = (plan.starts[-1] + len(v) - 1) / fs
        if _length(x - goal) <= GOAL_HALF_WIDTH:
            break
        if i < model.max_corrections:
            plan.corrections += 1
            t0 += _lognormal(rng, model.correction_latency, model.timing_sigma)
    return plan, x, t0


def _submovement(distance: np.ndarray, aim: np.ndarray, resistance: float, person: Person,
                 model: SubjectModel, mass: float, fs: float,
                 rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray]:
    """One noisy minimum-jerk sub-movement toward ``aim`` (d,) (m) for a target
    ``distance`` (d,) away, along the straight line.

    Returns its duration (s), executed velocity (n, d) on the fine grid (from rest
    to rest) and the displacement (d,) it actually makes (m).
    """
    d = _length(distance)
    fitts = fitts_duration(d, model.target_width, person.fitts_a, person.fitts_b)
    factor = np.exp(np.clip(model.duration_sigma * rng.standard_normal(), -2 * model.duration_sigma,
                            2 * model.duration_sigma))
    duration = fitts * (1.0 + model.load_slowing * resistance) * factor
    scatter = model.scatter_base + model.scatter_slope * d / duration
    amplitude = aim + scatter * rng.standard_normal(len(aim))
    reach = _length(amplitude)
    # never plan more force than peak_force, nor more speed than peak_speed
    duration = max(duration, effort_duration(reach, resistance, mass, model.peak_force),
                   PEAK_SPEED_SHAPE * reach / model.peak_speed)
    n = max(int(np.ceil(duration * fs)), 2)  # rounded up: the limits hold on the grid
    duration = n / fs
    _, ds, _ = minimum_jerk_shape(np.arange(n + 1) / n)
    eps = np.column_stack([model.motor_noise * smooth_noise(n + 1, 1.0 / fs, model.muscle_taus,
                                                             rng) for _ in aim])
    v = amplitude / duration * ds[:, None] * (1.0 + eps)
    from scipy.integrate import trapezoid  # imported here: see simulate_trial

    return duration, v, trapezoid(v, dx=1.0 / fs, axis=0)


def _length(v: np.ndarray) -> float:
    """The Euclidean length of ``v``: ``|v|`` exactly for one coordinate (sqrt(x*x) is |x|
    in binary floating point)."""
    return float(np.sqrt(np.dot(v, v)))


def _lognormal(rng: np.random.Generator, median: float, sigma: float) -> float:
    return float(median * np.exp(sigma * rng.standard_normal()))
