"""Knowledge transfer from past tasks (thesis Ch. 6-7): gradient biasing and the
model-augmented learner, as hooks of the plain learner (:mod:`armrl.rl.learn`).

Alg. 6.1, step by step, here:

====  ==========================================  =========================================
step  Alg. 6.1                                    where
====  ==========================================  =========================================
1     T <- {}                                     ``Augmentation.on_start`` (per learner)
2     pi_0 <- INIT-POLICY                         the learner: theta = 0 (:mod:`armrl.rl.dpg`)
3     lambda_0 <- INIT-BIASING-RATE               ``Biasing.set_target`` (a new target: k = 0)
4     for each environment step k                 the learner's learning episodes
5     T <- T u {transition_k}                     ``Augmentation.on_step``
6     lambda_k (eq. 6.3)                          ``Biasing.apply``
7     SHOULD-RUN-PROCEDURE(k)                     :func:`~armrl.transfer.augmented.on_schedule`
8     SELECT-MODEL (Alg. 6.3 steps 1-2)           :func:`armrl.models.match`
9     CONTINUOUS-FQI (Alg. 5.4) on Alg. 6.3       :func:`~armrl.transfer.world.world_samples`,
      steps 3-5's samples                         :func:`armrl.rl.fqi.fitted_q_iteration`
10    LINEARIZE-POLICY (Alg. 6.5)                 :func:`~armrl.transfer.biasing.policy_weights`
11    GRADIENT-BIASING (Alg. 6.2, eq. 6.6)        ``Biasing.on_step``
13    VANILLA-POLICY-GRADIENT                     COPDAC-Q's update (:mod:`armrl.rl.dpg`)
====  ==========================================  =========================================

Steps 11 and 13 are not exclusive here: every learning step makes COPDAC-Q's
update, and then the pull toward theta_M while a target is set (docs/design.md §11.1).
"""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "Augmentation": "augmented",
    "BIAS_COLUMNS": "augmented",
    "Biasing": "biasing",
    "FixedTarget": "biasing",
    "LearnResult": "learn",
    "learn_with_transfer": "learn",
    "stored_policy": "world",
    "world_samples": "world",
})
__all__ = sorted(__dir__())
