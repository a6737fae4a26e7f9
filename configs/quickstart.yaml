# armrl quickstart: from raw haptic logs to learned policies, for two arm tasks.
#   synth_logs -> preprocess -> (random samples) -> irl (CT-CSIRL) -> learn on the IRL reward
# The raw logs are SYNTHETIC (simulated people, `armrl synth-logs`): no recordings
# ship with armrl.  To use real PHANToM recordings, give each task
# `inputs: {raw: path/to/raw}` and bind preprocess's raw input to `input:raw`.
run: quickstart
description: raw logs -> demonstrations -> CT-CSIRL reward -> DPG learners, two arm tasks
seed: 0
domain: arm
artifacts: ../artifacts   # relative to this file: <repo>/artifacts/quickstart/...
tasks:
  - name: k0.0_g0.0528
    params: {resistance: 0.0, goal: 0.0528}
  - name: k3.0_g0.0792
    params: {resistance: 3.0, goal: 0.0792}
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
    params: {learners: 10, cycles: 40, eval_episodes: 5}
    inputs: {reward: irl.reward}
