# armrl quickstart: random transitions for two arm tasks.
# Later issues extend this to the whole Alg. 3.1 sequence.
run: quickstart
description: random samples for two arm tasks (resistance x goal)
seed: 0
domain: arm
artifacts: ../artifacts   # relative to this file: <repo>/artifacts/quickstart/...
tasks:
  - name: k0.0_g0.0528
    params: {resistance: 0.0, goal: 0.0528}
  - name: k3.0_g0.0792
    params: {resistance: 3.0, goal: 0.0792}
stages:
  - name: random
    uses: sample
    params: {n: 3000, episode_steps: 10}
