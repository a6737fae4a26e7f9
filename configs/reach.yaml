# armrl in space: Alg. 3.1's task sequence on four reaches to goal points in 3-D (the
# `reach` task, docs/design.md; issue 25).  The stage list is configs/quickstart.yaml's,
# with the learners on the true reward (shaped by the distance to the goal, the reach
# task's default: docs/learner.md) instead of the CT-CSIRL reward; CT-CSIRL makes each
# task's reward model (the score's agreement, the reach task's default: learners on it
# reach 91.6% of the time in space against 96.5% on the true reward, docs/irl.md).
#
# Per task, in order:
#   raw (synth_logs: simulated people reaching for the task's point in space) -> demos
#   (preprocess: states x, y, z, xdot, ydot, zdot; forces fx, fy, fz) -> irl (CT-CSIRL)
#   -> learn: learners biased by the model library of the tasks before (Alg. 6.1) ->
#   rollout of its best policy -> models: its transition and reward models and where its
#   demonstrations end, added to the library for the next task.
#   learn_plain is the same learner without the library (the same seed: paired).
# The tasks: near_a; near_b, 6.6 mm from near_a (its source); far, 94 mm away (never
# matched); near_a_k0, near_a's point at another resistance (the dynamics differ).
# The raw logs are SYNTHETIC.  What a run printed: README, "Reaching in space".
run: reach
description: Alg. 3.1 on four reaches to goal points in space
seed: 0
domain: reach
artifacts: ../artifacts   # relative to this file: <repo>/artifacts/reach/...
tasks:
  - name: near_a
    params: {resistance: 3.0, goal: [0.06, 0.03, -0.02]}
  - name: near_b
    params: {resistance: 3.0, goal: [0.065, 0.033, -0.017]}
  - name: far
    params: {resistance: 3.0, goal: [0.1, -0.04, 0.03]}
  - name: near_a_k0
    params: {resistance: 0.0, goal: [0.06, 0.03, -0.02]}
stages:
  - name: raw
    uses: synth_logs
    params: {trials: 10}
  - name: demos
    uses: preprocess
    inputs: {raw: raw.raw}
  - name: random
    uses: sample
    params: {n: 3000, episode_steps: 10}
  - name: irl
    params: {algorithm: ct-csirl, max_depth: 20}
    inputs: {expert: demos.transitions, random: random.transitions}
  - name: learn
    params: &learners {learners: 10, cycles: 150, eval_episodes: 5}
    inputs: {library: prev/models.library, expert: demos.transitions}
  - name: learn_plain
    uses: learn
    seed_from: learn   # the library learners' seed: a paired comparison
    params: *learners
  - name: rollout
    uses: sample
    params: {n: 1000}
    inputs: {policy: learn.policy_best}
  - name: models
    params: {max_depth: 3, max_size: 10}
    inputs: {library: prev/models.library, samples: random.transitions,
             more_samples: rollout.transitions, reward: irl.reward,
             policy: learn.policy_best, expert: demos.transitions}
