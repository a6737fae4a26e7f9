"""Gradient biasing (thesis Alg. 6.2, eq. 6.3 and 6.6; Alg. 6.1 steps 3, 6 and 11;
docs/design.md §11.1).

    theta_{k+1} = theta_k + alpha_theta * grad_k + lambda_k * (theta_M - theta_k)   eq. 6.6
    lambda_k    = w_input * exp(-(k - 1) * w_decay)                              eq. 6.3

``lambda_k`` is *not* multiplied by the learning rate (Alg. 6.2 reads so;
with rates that learn, that makes the thesis's values do nothing:
docs/design.md §11.2).  ``k`` counts each learner's learning steps and restarts at 1 when
the biasing policy changes (§6.2.4), or resumes at a given step (the
model-augmented learner's returning matches, :mod:`armrl.transfer.augmented`).

As hooks of the learner (:mod:`armrl.rl.hooks`): COPDAC-Q's own update is
Alg. 6.2's step 1 (the vanilla gradient, applied with its rate), and
:class:`Biasing` adds step 2's pull after it.  Unlike Alg. 6.1, where step 11
(biasing) and step 13 (the vanilla gradient) exclude each other, the pull
applies at every learning step while a target is set, to the whole of theta.
"""

from __future__ import annotations

import numpy as np

from armrl.rl.basis import Basis
from armrl.rl.dpg import CopdacQ
from armrl.rl.hooks import Hook, LearnStep, Pull
from armrl.rl.policies import LinearPolicy, Policy, linearize_policy


def lambda_schedule(k: np.ndarray, w_input: float, w_decay: float) -> np.ndarray:
    """Eq. 6.3: the biasing rate at learning step ``k`` (1-based)."""
    return w_input * np.exp(-(np.asarray(k, dtype=float) - 1.0) * w_decay)


def gradient_biasing(theta: np.ndarray, theta_m: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """The biasing step of eq. 6.6: ``theta + lambda * (theta_M - theta)``, per learner.

    theta, theta_m : (L, F, d_a); lam : (L,)."""
    return theta + lam[:, None, None] * (theta_m - theta)


def policy_weights(policy: Policy, basis: Basis) -> np.ndarray:
    """theta_M of a policy on the learners' basis: its own weights if it is a linear
    policy on that basis, else LINEARIZE-POLICY (Alg. 6.5) over the basis's centres (the
    cell centres; for tiles, those of the tilings' common refinement)."""
    if isinstance(policy, LinearPolicy) and policy.basis == basis:
        return np.array(policy.theta, dtype=float)
    centers = basis.centers()
    return linearize_policy(basis, centers, np.asarray(policy.act(centers), dtype=float))


def policy_critic(policy: Policy, basis: Basis) -> dict | None:
    """The critic (``w``, ``v``) kept with a policy, if it has one on ``basis``."""
    same = getattr(policy, "basis", None) == basis
    return getattr(policy, "critic", None) if same else None


class Biasing(Hook, Pull):
    """Per-learner gradient biasing toward ``theta_M`` (one per learner, or none).

    As a hook, after each COPDAC-Q update: Alg. 6.1 step 6 (``lambda_k``) and step 11
    (the pull of eq. 6.6) for the learners that took the step; the compiled episodes
    run the same pull (:class:`~armrl.rl.hooks.Pull`).
    """

    def __init__(self, n_learners: int, w_input: float, w_decay: float) -> None:
        self.w_input, self.w_decay = w_input, w_decay
        self.k = np.zeros(n_learners)  # learning steps since the current theta_M was set
        self.theta_m: np.ndarray | None = None  # (L, F, d_a)
        self.on = np.zeros(n_learners, dtype=bool)
        self.critic_m: dict[str, np.ndarray] | None = None  # "w" (L, F, d_a), "v" (L, F)
        self.critic_on = np.zeros(n_learners, dtype=bool)

    def set_target(self, learners: np.ndarray, theta_m: np.ndarray | None,
                   critic: dict | None = None, k: np.ndarray | int = 0) -> None:
        """Bias ``learners`` toward ``theta_m`` (F, d_a) from now on (None: stop biasing),
        and their critic toward ``critic`` (``w``, ``v``) if given.  Their lambda schedule
        goes on from step ``k + 1`` (default: restarts at 1, a new target: Alg. 6.1
        step 3, INIT-BIASING-RATE)."""
        self.critic_on[learners] = False
        if theta_m is None:
            self.on[learners] = False
            return
        if self.theta_m is None:
            self.theta_m = np.zeros((len(self.k), *theta_m.shape))
        self.theta_m[learners] = theta_m
        self.on[learners] = True
        self.k[learners] = k
        if critic is not None:
            if self.critic_m is None:
                self.critic_m = {"w": np.zeros_like(self.theta_m),
                                 "v": np.zeros(self.theta_m.shape[:2])}
            self.critic_m["w"][learners] = critic["w"]
            self.critic_m["v"][learners] = critic["v"]
            self.critic_on[learners] = True

    def apply(self, theta: np.ndarray, active: np.ndarray, w: np.ndarray | None = None,
              v: np.ndarray | None = None) -> np.ndarray:
        """One biasing step for the active, biased learners (their critic ``w``, ``v`` too
        where a critic target is set); returns their lambda_k (L,)."""
        step = active & self.on
        self.k += step  # Alg. 6.1 step 6: k counts this learner's biased learning steps
        lam = np.where(step, lambda_schedule(np.maximum(self.k, 1), self.w_input,
                                             self.w_decay), 0.0)
        if step.any():
            theta[step] = gradient_biasing(theta[step], self.theta_m[step], lam[step])
        critic = step & self.critic_on
        if critic.any() and w is not None:
            w[critic] = gradient_biasing(w[critic], self.critic_m["w"][critic], lam[critic])
            v[critic] += lam[critic, None] * (self.critic_m["v"][critic] - v[critic])
        return lam

    def on_step(self, step: LearnStep, agent: CopdacQ) -> None:
        """The pull, in place on the agent's weights, after its own update."""
        self.apply(agent.theta, step.active, agent.w, agent.v)

    def compiled_step(self) -> Pull:
        return self

    def tables(self, horizon: int) -> tuple:
        """:meth:`armrl.rl.hooks.Pull.tables`: lambda from :func:`lambda_schedule` (numpy's
        exp, as :meth:`apply` computes it)."""
        ahead = self.k[:, None] + np.arange(1, horizon + 1)
        lam = lambda_schedule(np.maximum(ahead, 1), self.w_input, self.w_decay)
        theta_m = np.zeros((0, 0)) if self.theta_m is None else \
            self.theta_m.reshape(-1, self.theta_m.shape[-1])
        critic = self.critic_m or {"w": np.zeros((0, 1)), "v": np.zeros(0)}
        return (self.on, self.k, theta_m, lam, self.critic_on,
                critic["w"].reshape(-1, critic["w"].shape[-1]), critic["v"].reshape(-1))


class FixedTarget(Hook):
    """Every learner biased toward one fixed policy from its first step (Fig. 6.1).

    Put it before the :class:`Biasing` it sets: ``theta_M`` is the policy on the
    learners' basis, known once the learner starts; with ``with_critic`` the critic
    kept with the policy too (``bias_critic``, when it is on the same basis).
    """

    def __init__(self, biasing: Biasing, policy: Policy, with_critic: bool = False) -> None:
        self.biasing, self.policy, self.with_critic = biasing, policy, with_critic

    def on_start(self, agent: CopdacQ) -> None:
        critic = policy_critic(self.policy, agent.basis) if self.with_critic else None
        self.biasing.set_target(np.arange(len(agent.theta)),
                                agent.feasible(policy_weights(self.policy, agent.basis)), critic)
