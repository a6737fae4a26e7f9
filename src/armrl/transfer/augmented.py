"""The model-augmented learner (thesis Alg. 6.1, Ch. 7): match, solve, set the target.

A hook of the learner (:mod:`armrl.rl.hooks`), placed before the
:class:`~armrl.transfer.biasing.Biasing` whose targets it sets.  Each learner
records the transitions it learns from (Alg. 6.1 steps 1 and 5); at its
learning steps k on the schedule (step 7: powers of two, as §7.2 chose) they
are matched against the model library (step 8, Alg. 6.3 with §7.2's
rejection); the matched model world's samples (:mod:`armrl.transfer.world`)
are solved by continuous FQI (step 9, Alg. 5.4) and linearised onto the
learner's basis (step 10, Alg. 6.5) to theta_M, which the gradient is biased
toward from then on (step 11, eq. 6.6: the Biasing hook).

A new match restarts lambda (step 3, §6.2.4); a rejection stops biasing.  A
match the learner has been biased by before is not new: when it returns
(after a rejection or another match), lambda goes on as if it had been
running since the learner first chose it.  Beyond the thesis, which resets on
every change: §7.3 blames exactly those resets for the far source's harm
(Fig. 7.3; "the most impactful biasing steps are applied on the rare
occasions that it does choose to bias"), and a returning match is no better
informed choice among the models, the reason §6.2.4 gives for the reset.  The
FQI result of each (transition, reward) pair is cached: the same match gives
the same samples, so it is solved once.

Which sources may match at all is decided first, beyond the thesis (docs/design.md
§10.8): a source whose demonstration model rejects where the new task's own
demonstrations end (before any learning step) or where this learner's episodes
terminated (as they arrive) is not a candidate in either list.  With
``evidence="demonstrations"`` (the default) that evidence judges the goal of every
source it accepted, the transition list the dynamics, and for those sources the
reward list only chooses the reward model (its likelihood test cannot tell near
goals from far ones); a source no evidence has judged yet (no demonstrations given,
no termination yet) keeps the reward list's veto.  ``"all"`` lets the reward list
veto always; ``"models"`` matches on the transition and reward lists alone, as Alg.
6.3.

``own_reward`` (beyond the thesis, off by default) labels the matched world's samples
with the learner's own reward (the reward it learns on) instead of the matched reward
model's: only the transition knowledge (the samples, their ends) is transferred, and the
reward list then only decides whether to bias.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models import (
    Library,
    Match,
    admissible_sources,
    demonstration_evidence,
    end_states,
    match,
)
from armrl.rl.dpg import CopdacQ
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.hooks import SCHEDULES, Hook, LearnStep, Recording
from armrl.rl.params import FQIParams
from armrl.transfer.biasing import Biasing, lambda_schedule, policy_critic, policy_weights
from armrl.transfer.world import stored_policy, world_samples

# bias.parquet: one row per matching decision, name -> dtype.  A margin is the best
# model's median log-likelihood minus its p_reject (below 0 rejected, §7.2; NaN where
# that list was not reached); lambda is the one of the learner's next step.  The
# demonstration and ends columns are the evidence about ``source`` (the best transition
# candidate, else the source nearest by demonstrations): where the task's demonstrations
# end and where this learner's episodes terminated, on its demonstration model (NaN: no
# such evidence or model); ``admissible`` counts the sources no evidence rejected (-1:
# every source, ``evidence="models"``).
BIAS_COLUMNS: dict[str, type] = {
    "learner": np.int64, "cycle": np.int64, "step": np.int64, "transition_model": str,
    "reward_model": str, "transition_score": float, "reward_score": float,
    "transition_margin": float, "reward_margin": float, "source": str,
    "demonstration_score": float, "demonstration_margin": float, "ends_score": float,
    "ends_margin": float, "admissible": np.int64, "biasing": bool, "lambda": float}
EVIDENCE = ("demonstrations", "all", "models")
NO_EVIDENCE = (float("nan"), float("nan"))


def schedule_steps(schedule: str) -> tuple[str, int]:
    """``"pow2"`` or ``"every:N"`` (every N learning steps)."""
    if schedule == "pow2":
        return "pow2", 0
    kind, _, n = schedule.partition(":")
    if kind == "every" and n.isdigit() and int(n) > 0:
        return "every", int(n)
    raise ParameterError(f"schedule: expected 'pow2' or 'every:N', got {schedule!r}")


def on_schedule(k: np.ndarray, schedule: tuple[str, int]) -> np.ndarray:
    """Alg. 6.1 step 7, SHOULD-RUN-PROCEDURE: which learners' step counts ``k``
    (1-based) run the matching procedure."""
    kind, n = schedule
    if kind == "pow2":
        return (k > 0) & ((k & (k - 1)) == 0)
    return (k > 0) & (k % n == 0)


class Recorded:
    """Alg. 6.1's T, per learner: the transitions it has learned from (grown by doubling)."""

    FIELDS = ("s", "a", "s2", "r", "terminated")

    def __init__(self, env: ArmrlEnv, n_learners: int, capacity: int = 1024) -> None:
        self.env, self.capacity = env, capacity
        d_s, d_a = len(env.state_names), len(env.action_names)
        L = n_learners
        self.steps = np.zeros(L, dtype=np.int64)  # transitions of each learner so far
        self._buf = {"s": np.empty((L, capacity, d_s)), "a": np.empty((L, capacity, d_a)),
                     "s2": np.empty((L, capacity, d_s)), "r": np.empty((L, capacity)),
                     "terminated": np.empty((L, capacity), bool)}

    def add(self, step: LearnStep, rows: np.ndarray) -> None:
        """Alg. 6.1 step 5 for the learners ``rows``: T <- T u {transition_k}."""
        self.reserve(1)
        at = self.steps[rows]
        for key in self.FIELDS:
            self._buf[key][rows, at] = getattr(step, key)[rows]
        self.steps[rows] += 1

    def batch(self, i: int) -> Transitions:
        """Learner ``i``'s transitions so far, as one batch to match."""
        n = int(self.steps[i])
        buf = {key: self._buf[key][i, :n] for key in self.FIELDS}
        return Transitions(episode=np.zeros(n), step=np.arange(n), truncated=np.zeros(n, bool),
                           state_names=self.env.state_names,
                           action_names=self.env.action_names, **buf)

    def reserve(self, room: int) -> None:
        """Room for ``room`` more transitions per learner (doubling the capacity)."""
        while self.steps.max() + room > self.capacity:
            self._grow()

    def buffers(self) -> tuple:
        """The buffers, in :attr:`FIELDS` order (written in place by compiled episodes)."""
        return tuple(self._buf[key] for key in self.FIELDS)

    def _grow(self) -> None:
        self.capacity *= 2
        for key, arr in self._buf.items():
            new = np.empty((arr.shape[0], self.capacity, *arr.shape[2:]), dtype=arr.dtype)
            new[:, : arr.shape[1]] = arr
            self._buf[key] = new


class Augmentation(Hook, Recording):
    """The model-augmented procedure for lockstep learners (a hook; see the module).
    The compiled episodes record the transitions and call back where matching is due
    (:class:`~armrl.rl.hooks.Recording`).

    Parameters
    ----------
    env : the task (names, and FQI's action bounds).
    library : the models of past tasks.
    biasing : the hook after this one, whose targets a match sets.
    fqi : the FQI run on a matched world.
    schedule : from :func:`schedule_steps`.
    rng : the learner's generator (FQI draws from it).
    bias_critic : also bias the critic toward the one kept with a stored policy.
    own_reward : samples -> the learner's own reward for them (``world_reward="own"``).
    evidence : ``"demonstrations"`` (demonstration evidence decides the candidates, and
        the goal of those it accepted: for them the reward list chooses but does not
        veto), ``"all"`` (every list vetoes) or ``"models"`` (Alg. 6.3's lists alone).
    stored : theta_M is the matched source's kept policy where it has one, not FQI's.
    demos : the new task's demonstrations (their end states are evidence), if any.

    Attributes
    ----------
    log : one list per :data:`BIAS_COLUMNS` column, a row per matching decision.
    cache : theta_M per solved (transition, reward) pair.
    """

    def __init__(self, env: ArmrlEnv, library: Library, biasing: Biasing, fqi: FQIParams,
                 schedule: tuple[str, int], rng: np.random.Generator, *,
                 bias_critic: bool = False,
                 own_reward: Callable[[Transitions], np.ndarray] | None = None,
                 evidence: str = "demonstrations", demos: Transitions | None = None,
                 stored: bool = False) -> None:
        if evidence not in EVIDENCE:
            raise ParameterError(f"evidence: expected one of {EVIDENCE}, got {evidence!r}")
        self.env, self.library, self.biasing, self.fqi = env, library, biasing, fqi
        self.schedule, self.rng = schedule, rng
        self.bias_critic, self.own_reward = bias_critic, own_reward
        self.use_evidence, self.stored = evidence != "models", stored
        self.vouching = evidence == "demonstrations"  # accepted goals lift the reward veto
        # where the new task's demonstrations end, on each source's demonstration model
        self.demo_evidence = (demonstration_evidence(library, end_states(demos))
                              if self.use_evidence and demos is not None else {})
        self.log: dict[str, list] = {k: [] for k in BIAS_COLUMNS}
        self.cache: dict = {}
        self.cycle = 0

    def on_start(self, agent: CopdacQ) -> None:
        """Alg. 6.1 step 1 for each learner: T <- {}, no match yet."""
        L = len(agent.theta)
        self.basis, self.feasible = agent.basis, agent.feasible
        self.recorded = Recorded(self.env, L)
        self.current: list = [None] * L  # the match key each learner is biased by
        self.first_step: list[dict] = [{} for _ in range(L)]  # match key -> step first chosen

    def on_cycle(self, cycle: int) -> None:
        self.cycle = cycle  # for the log only

    def on_step(self, step: LearnStep, agent: CopdacQ) -> None:
        """Alg. 6.1 step 5 for the learners that took the step; steps 7-10 where due."""
        rows = np.flatnonzero(step.active)
        if rows.size == 0:
            return
        self.recorded.add(step, rows)
        for i in rows[on_schedule(self.recorded.steps[rows], self.schedule)]:
            self._match(int(i))

    def compiled_step(self) -> Recording:
        return self

    def tables(self, room: int) -> tuple:
        """:meth:`armrl.rl.hooks.Recording.tables` of the recorded transitions."""
        self.recorded.reserve(room)
        kind, every = self.schedule
        return (*self.recorded.buffers(), self.recorded.steps, SCHEDULES[kind], max(every, 1))

    def due(self, learners: np.ndarray) -> None:
        """Alg. 6.1 steps 8-10 for ``learners``, as :meth:`on_step` runs them."""
        for i in learners:
            self._match(int(i))

    def _match(self, i: int) -> None:
        """Alg. 6.1 steps 8-10 for learner ``i``, and its new target (step 3 restarts
        lambda; step 11 is the Biasing hook's)."""
        n = int(self.recorded.steps[i])
        batch = self.recorded.batch(i)
        ends = (demonstration_evidence(self.library, end_states(batch, episode_ends=False))
                if self.use_evidence else {})
        admissible = (admissible_sources(self.library, self.demo_evidence, ends)
                      if self.use_evidence else None)
        vouched = ({n for n in admissible if n in self.demo_evidence or n in ends}
                   if self.vouching else ())
        found = match(self.library, batch, admissible, vouched)  # step 8 (Alg. 6.3 1-2)
        theta_m = self._solve(found) if found.transition is not None else None  # 9-10
        if found.key != self.current[i]:  # a new match restarts lambda (§6.2.4)
            critic = self._critic(found) if theta_m is not None else None
            since = n - self.first_step[i].setdefault(found.key, n)  # 0 unless it returns
            self.biasing.set_target(np.array([i]), theta_m, critic, k=since)
            self.current[i] = found.key
        lam = float(lambda_schedule(self.biasing.k[i] + 1, self.biasing.w_input,
                                    self.biasing.w_decay)) if theta_m is not None else 0.0
        source = found.candidate or _nearest(self.demo_evidence or ends)
        row = {"learner": i, "cycle": self.cycle, "step": n,
               "transition_model": found.key[0] or "", "reward_model": found.key[1] or "",
               "transition_score": found.transition_score, "reward_score": found.reward_score,
               "transition_margin": found.transition_margin,
               "reward_margin": found.reward_margin, "source": source,
               "demonstration_score": self.demo_evidence.get(source, NO_EVIDENCE)[0],
               "demonstration_margin": self.demo_evidence.get(source, NO_EVIDENCE)[1],
               "ends_score": ends.get(source, NO_EVIDENCE)[0],
               "ends_margin": ends.get(source, NO_EVIDENCE)[1],
               "admissible": -1 if admissible is None else len(admissible),
               "biasing": theta_m is not None,
               "lambda": lam}
        for key in BIAS_COLUMNS:
            self.log[key].append(row[key])

    def _solve(self, found: Match) -> np.ndarray | None:
        """theta_M of a match (steps 9-10), cached per pair: FQI on the model world,
        linearised; or, in a fixed-reward library (§6.4: only there does a transition
        model match alone), the stored policy on our basis (None if none was kept); with
        ``stored``, that policy wherever the source kept one."""
        fixed = found.reward is None or (self.stored and found.transition.policy)
        key = (found.key[0], "own") if self.own_reward and not fixed else found.key
        if key not in self.cache:
            self.cache[key] = self._stored(found) if fixed else self._fqi(found)
        return self.cache[key]

    def _stored(self, found: Match) -> np.ndarray | None:
        policy = stored_policy(self.library, found.transition)
        return None if policy is None else self.feasible(policy_weights(policy, self.basis))

    def _fqi(self, found: Match) -> np.ndarray:
        """Continuous FQI (Alg. 5.4) on the matched world, LINEARIZE-POLICY'd (Alg. 6.5)."""
        if self.own_reward:  # the stored samples with our own labels (beyond the thesis)
            samples = self.library.samples(found.transition)
            reward = self.own_reward(samples)
        else:  # Alg. 6.3 steps 3-5: labelled by the matched reward model
            samples = world_samples(self.library, found)
            reward = samples.r
        result = fitted_q_iteration(samples, self.env, self.fqi, self.rng, reward=reward)
        return self.feasible(policy_weights(result.pi_linear, self.basis))

    def _critic(self, found: Match) -> dict | None:
        """The critic kept with the matched task's policy, if asked for and on our basis."""
        if not self.bias_critic or not found.transition.policy:
            return None
        return policy_critic(stored_policy(self.library, found.transition), self.basis)


def _nearest(evidence: dict[str, tuple[float, float]]) -> str:
    """The source with the best evidence score ("" if there is no evidence)."""
    return max(evidence, key=lambda name: evidence[name][0]) if evidence else ""
