"""The ``learn`` stage's learner: COPDAC-Q, biased toward a policy or a model library.

:func:`learn_with_transfer` is :func:`armrl.rl.learn.learn` with the hooks of
Ch. 6-7 chosen from its arguments: none (the plain learner), a fixed policy
to bias toward (Alg. 6.2, Fig. 6.1), or a model library (the model-augmented
learner of Alg. 6.1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models import Library
from armrl.rl import learn as plain
from armrl.rl.basis import SETTINGS
from armrl.rl.hooks import Hook
from armrl.rl.learn import RewardFn
from armrl.rl.params import FQIParams, LearnParams
from armrl.rl.policies import Policy
from armrl.transfer.augmented import Augmentation, schedule_steps
from armrl.transfer.biasing import Biasing, FixedTarget


@dataclass
class LearnResult(plain.LearnResult):
    """The learner's result (:class:`armrl.rl.learn.LearnResult`) and, with a model
    library, ``bias_log``: one row per matching decision (Alg. 6.1), the columns of
    :data:`armrl.transfer.BIAS_COLUMNS`."""

    bias_log: dict[str, list] | None = None


def learn_with_transfer(env: ArmrlEnv, params: LearnParams, rng: np.random.Generator,
                        reward: RewardFn | None = None, bias: Policy | None = None,
                        library: Library | None = None, expert: Transitions | None = None,
                        progress: Callable[[int, int], None] | None = None) -> LearnResult:
    """Run the learners of ``params``, biased toward ``bias`` or ``library`` if given.

    Parameters
    ----------
    env, params, rng, reward, progress : as :func:`armrl.rl.learn.learn`.
    bias : a fixed policy every learner's gradient is biased toward (Alg. 6.2, eq. 6.6;
        thesis Fig. 6.1).
    library : the model-augmented learner of Alg. 6.1 instead: match, FQI, bias
        (:mod:`armrl.transfer.augmented`).
    expert : with ``library``, the new task's demonstrations: where they end decides
        which sources may match (``params.evidence``).

    Raises
    ------
    ParameterError
        Both ``bias`` and ``library`` given.
    """
    if bias is not None and library is not None:
        raise ParameterError("bias a learner toward a fixed policy or a model library, not both")
    hooks: list[Hook] = []
    augment = None
    if bias is not None or library is not None:
        biasing = Biasing(params.learners, params.w_input, params.w_decay)
        if bias is not None:
            hooks.append(FixedTarget(biasing, bias, with_critic=params.bias_critic))
        else:
            augment = _augmentation(env, params, rng, reward, library, biasing, expert)
            hooks.append(augment)
        hooks.append(biasing)  # last: the pull after the target is set (Alg. 6.1 step 11)
    result = plain.learn(env, params, rng, reward=reward, hooks=hooks, progress=progress)
    return LearnResult(**{f.name: getattr(result, f.name) for f in fields(result)},
                       bias_log=augment.log if augment is not None else None)


def _augmentation(env: ArmrlEnv, params: LearnParams, rng: np.random.Generator,
                  reward: RewardFn | None, library: Library, biasing: Biasing,
                  expert: Transitions | None) -> Augmentation:
    """The model-augmented learner's hook for ``params``' settings."""
    cfg = params.resolve(env)  # the learners' gamma and basis, for the world's FQI
    box = ({"box_low": cfg["basis_low"], "box_high": cfg["basis_high"]}
           if "box_from" in cfg else {})  # the world's pi_linear on the learners' own box
    fqi = FQIParams(n_init=params.fqi_n_init, n_fqi=params.fqi_n_fqi, gamma=cfg["gamma"],
                    basis=cfg["basis"], bins=cfg["bins"],
                    **{name: cfg.get(name) for name in SETTINGS}, **box)
    own = _labeller(env, reward) if params.world_reward == "own" else None
    return Augmentation(env, library, biasing, fqi, schedule_steps(params.schedule), rng,
                        bias_critic=params.bias_critic, own_reward=own,
                        evidence=params.evidence, demos=expert,
                        stored=params.theta_m == "stored")


def _labeller(env: ArmrlEnv, reward: RewardFn | None) -> Callable[[Transitions], np.ndarray]:
    """Samples -> the learner's own reward for them (``reward``, else the environment's)."""
    if reward is not None:
        return lambda tr: np.asarray(reward(tr.s, tr.a), dtype=float)
    return lambda tr: env.outcome(tr.s, tr.a, tr.s2)[0]
