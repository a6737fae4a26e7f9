# armrl quickstart: the whole task sequence of Alg. 3.1 on three arm tasks.
#
# Per task, in order:
#   raw (synth_logs) -> demos (preprocess) -> irl (CT-CSIRL, with random samples)
#   -> learn: DPG learners on the IRL reward, biased by the model library built from
#      the tasks before (Alg. 6.1: match, FQI, gradient biasing); the first task has none
#   -> rollout of the task's best policy -> models: its transition and reward models,
#      and where its demonstrations end, added to the library (Alg. 6.4), which the
#      next task's learners use (a source whose demonstrations end far from this
#      task's is not matched: docs/design.md §10.8).
#   learn_plain is the same learner without the library, for comparison.
# The raw logs are SYNTHETIC (simulated people, `armrl synth-logs`).  For real PHANToM
# recordings give each task `inputs: {raw: path/to/raw}` and bind demos to `input:raw`.
run: quickstart
description: Alg. 3.1 on three arm tasks from synthetic raw logs
seed: 0
domain: arm
artifacts: ../artifacts   # relative to this file: <repo>/artifacts/quickstart/...
tasks:
  - name: k3.0_g0.0792
    params: {resistance: 3.0, goal: 0.0792}
  - name: k3.0_g0.0726
    params: {resistance: 3.0, goal: 0.0726}
  - name: k3.0_g0.1017
    params: {resistance: 3.0, goal: 0.1017}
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
    params: &learners {learners: 10, cycles: 60, eval_episodes: 5}
    inputs: {reward: irl.reward, library: prev/models.library, expert: demos.transitions}
  - name: learn_plain
    uses: learn
    seed_from: learn   # the library learners' seed: a paired comparison
    params: *learners
    inputs: {reward: irl.reward}
  - name: rollout
    uses: sample
    params: {n: 1000}
    inputs: {policy: learn.policy_best}
  - name: models
    params: {max_depth: 3, max_size: 10}
    inputs: {library: prev/models.library, samples: random.transitions,
             more_samples: rollout.transitions, reward: irl.reward,
             policy: learn.policy_best, expert: demos.transitions}
