"""The model-augmented learner (thesis Alg. 6.1, Ch. 7): match, solve, bias.

At every learner's learning steps k on the schedule (powers of two, as §7.2
chose), the transitions that learner has seen so far are matched against
the model library (Alg. 6.3 with §7.2's rejection); the matched model
world's samples are solved by continuous FQI (Alg. 5.4) and linearised
onto the learner's basis (Alg. 6.5) to theta_M, which the gradient is biased
toward (eq. 6.6).  A new match restarts lambda (§6.2.4); a rejection stops
biasing.  A match the learner has been biased by before is not new: when it
returns (after a rejection or another match), lambda goes on as if it had
been running since the learner first chose it.  Beyond the thesis, which
resets on every change: §7.3 blames exactly those resets for the far
source's harm (Fig. 7.3; "the most impactful biasing steps are applied on
the rare occasions that it does choose to bias"), and a returning match is
no better informed choice among the models, the reason §6.2.4 gives for the
reset.  The FQI result of each (transition, reward) pair is cached: the same
match gives the same samples, so it is solved once.

``own_reward`` (beyond the thesis, off by default) labels the matched world's samples
with the learner's own reward (the reward it learns on) instead of the matched reward
model's: only the transition knowledge (the samples, their ends) is transferred, and the
reward list then only decides whether to bias.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models import Library, match
from armrl.rl.basis import TabularBasis
from armrl.rl.biasing import Biasing, lambda_schedule, policy_weights
from armrl.rl.fqi import FQIParams, fitted_q_iteration


def schedule_steps(schedule: str) -> tuple[str, int]:
    """``"pow2"`` or ``"every:N"`` (every N learning steps)."""
    if schedule == "pow2":
        return "pow2", 0
    kind, _, n = schedule.partition(":")
    if kind == "every" and n.isdigit() and int(n) > 0:
        return "every", int(n)
    raise ParameterError(f"schedule: expected 'pow2' or 'every:N', got {schedule!r}")


def on_schedule(k: np.ndarray, schedule: tuple[str, int]) -> np.ndarray:
    """Which learners' step counts ``k`` (1-based) run the matching procedure."""
    kind, n = schedule
    if kind == "pow2":
        return (k > 0) & ((k & (k - 1)) == 0)
    return (k > 0) & (k % n == 0)


@dataclass
class Augmentation:
    """State of the model-augmented procedure for ``n_learners`` lockstep learners."""

    env: ArmrlEnv
    library: Library
    basis: TabularBasis
    biasing: Biasing
    fqi: FQIParams
    schedule: tuple[str, int]
    rng: np.random.Generator
    capacity: int = 1024
    bias_critic: bool = False
    own_reward: Callable[[Transitions], np.ndarray] | None = None
    log: dict[str, list] = field(default_factory=dict)
    cache: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        L = len(self.biasing.k)
        d_s, d_a = len(self.env.state_names), len(self.env.action_names)
        self.steps = np.zeros(L, dtype=np.int64)  # learning steps of each learner
        self._buf = {"s": np.empty((L, self.capacity, d_s)), "a": np.empty((L, self.capacity, d_a)),
                     "s2": np.empty((L, self.capacity, d_s)), "r": np.empty((L, self.capacity)),
                     "terminated": np.empty((L, self.capacity), bool)}
        self.current: list = [None] * L  # the match key each learner is biased by
        self.first_step: list[dict] = [{} for _ in range(L)]  # match key -> step first chosen
        self.log = {k: [] for k in ("learner", "cycle", "step", "transition_model",
                                    "reward_model", "transition_score", "reward_score",
                                    "transition_margin", "reward_margin",
                                    "biasing", "lambda", "fqi_time_s")}
        self.cycle = 0

    def observe(self, s, a, r, s2, terminated, active) -> None:
        """Record the active learners' transitions; run matching where the schedule says."""
        rows = np.flatnonzero(active)
        if rows.size == 0:
            return
        if self.steps.max() + 1 > self.capacity:
            self._grow()
        at = self.steps[rows]
        for key, value in (("s", s), ("a", a), ("s2", s2), ("r", r),
                           ("terminated", terminated)):
            self._buf[key][rows, at] = value[rows]
        self.steps[rows] += 1
        for i in rows[on_schedule(self.steps[rows], self.schedule)]:
            self._match(int(i))

    def _match(self, i: int) -> None:
        """Alg. 6.1 steps 8-11 for learner ``i``."""
        n = int(self.steps[i])
        batch = Transitions(
            episode=np.zeros(n), step=np.arange(n), s=self._buf["s"][i, :n],
            a=self._buf["a"][i, :n], s2=self._buf["s2"][i, :n], r=self._buf["r"][i, :n],
            terminated=self._buf["terminated"][i, :n], truncated=np.zeros(n, bool),
            state_names=self.env.state_names, action_names=self.env.action_names)
        found = match(self.library, batch, with_samples=False)
        t0 = time.perf_counter()
        theta_m = self._solve(found) if found.transition is not None else None
        if found.key != self.current[i]:  # a new match restarts lambda (§6.2.4)
            critic = self._critic(found) if theta_m is not None else None
            since = n - self.first_step[i].setdefault(found.key, n)  # 0 unless it returns
            self.biasing.set_target(np.array([i]), theta_m, critic, k=since)
            self.current[i] = found.key
        lam = float(lambda_schedule(self.biasing.k[i] + 1, self.biasing.w_input,
                                    self.biasing.w_decay)) if theta_m is not None else 0.0
        for key, value in (("learner", i), ("cycle", self.cycle), ("step", n),
                           ("transition_model", found.key[0] or ""),
                           ("reward_model", found.key[1] or ""),
                           ("transition_score", found.transition_score),
                           ("reward_score", found.reward_score),
                           ("transition_margin", found.transition_margin),
                           ("reward_margin", found.reward_margin),
                           ("biasing", theta_m is not None), ("lambda", lam),
                           ("fqi_time_s", time.perf_counter() - t0)):
            self.log[key].append(value)

    def _solve(self, found) -> np.ndarray:
        """theta_M of a match: FQI on the model world, linearised (cached per pair)."""
        key = (found.key[0], "own") if self.own_reward and found.policy is None else found.key
        if key in self.cache:
            return self.cache[key]
        if found.policy is not None:  # the fixed-reward shortcut (§6.4)
            theta = policy_weights(found.policy, self.basis)
        else:
            samples = self.library.samples(found.transition) if self.own_reward else \
                _world_samples(self.library, found)
            reward = self.own_reward(samples) if self.own_reward else samples.r
            result = fitted_q_iteration(samples, self.env, self.fqi, self.rng, reward=reward)
            theta = policy_weights(result.pi_tabular, self.basis)
        self.cache[key] = theta
        return theta

    def _critic(self, found) -> dict | None:
        """The critic kept with the matched task's policy, if asked for and on our basis."""
        if not self.bias_critic or not found.transition.policy:
            return None
        policy = self.library.policy(found.transition)
        same = getattr(policy, "basis", None) == self.basis
        return getattr(policy, "critic", None) if same else None

    def _grow(self) -> None:
        self.capacity *= 2
        for key, arr in self._buf.items():
            new = np.empty((arr.shape[0], self.capacity, *arr.shape[2:]), dtype=arr.dtype)
            new[:, : arr.shape[1]] = arr
            self._buf[key] = new


def _world_samples(lib: Library, found) -> Transitions:
    """Alg. 6.3 steps 3-5: the transition model's stored samples, rewards from the reward
    model."""
    samples = lib.samples(found.transition)
    reward_model = lib.model(found.reward)
    X = np.column_stack([samples.s, samples.a])[:, list(reward_model.inputs)]
    samples.r = reward_model.tree.predict(X).ravel()
    return samples
