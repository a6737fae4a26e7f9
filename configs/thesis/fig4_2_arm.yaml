# Fig. 4.2 and 4.3 (thesis §4.5.3-4.5.4): CT-CSIRL on the arm.
# Per task: 10 synthetic demonstrations (synth_logs -> preprocess, the task's own goal and
# resistance), 3000 random transitions (uniform random starts, 10-step episodes), a
# CT-CSIRL reward (score and reward trees of depth 20), then 20 learners x 500 cycles x
# 10 evaluation episodes from random starts on that reward (learn_ct) and on the true
# sparse reward (learn_true).  Fig. 4.2(a) is the last 50 cycles of learn_ct's
# curve.parquet over the 25 resistance x goal tasks.  Fig. 4.2(b): the same reward
# pipeline on k 3.0, goal 0.1017, 2 learners x 1000 cycles x 3 evaluation episodes from
# the zero state (the real-data start).  Fig. 4.3: k 0.0, goal 0.0528, one learner x 300
# cycles from the zero state; learn writes the zero-state trajectories after the first
# episode, at the first success and of the best policy, and `armrl report` draws them
# against the demonstrations.  bench/fig4_2.py runs Fig. 4.2 and prints the table.
run: fig4_2_arm
description: CT-CSIRL rewards on the arm, 25 tasks, random and zero starts (Fig. 4.2, 4.3)
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - {name: k0.0_g0.0528, params: {resistance: 0.0, goal: 0.0528}}
  - {name: k0.0_g0.0726, params: {resistance: 0.0, goal: 0.0726}}
  - {name: k0.0_g0.0792, params: {resistance: 0.0, goal: 0.0792}}
  - {name: k0.0_g0.1017, params: {resistance: 0.0, goal: 0.1017}}
  - {name: k0.0_g0.1081, params: {resistance: 0.0, goal: 0.1081}}
  - {name: k0.5_g0.0528, params: {resistance: 0.5, goal: 0.0528}}
  - {name: k0.5_g0.0726, params: {resistance: 0.5, goal: 0.0726}}
  - {name: k0.5_g0.0792, params: {resistance: 0.5, goal: 0.0792}}
  - {name: k0.5_g0.1017, params: {resistance: 0.5, goal: 0.1017}}
  - {name: k0.5_g0.1081, params: {resistance: 0.5, goal: 0.1081}}
  - {name: k1.5_g0.0528, params: {resistance: 1.5, goal: 0.0528}}
  - {name: k1.5_g0.0726, params: {resistance: 1.5, goal: 0.0726}}
  - {name: k1.5_g0.0792, params: {resistance: 1.5, goal: 0.0792}}
  - {name: k1.5_g0.1017, params: {resistance: 1.5, goal: 0.1017}}
  - {name: k1.5_g0.1081, params: {resistance: 1.5, goal: 0.1081}}
  - {name: k2.5_g0.0528, params: {resistance: 2.5, goal: 0.0528}}
  - {name: k2.5_g0.0726, params: {resistance: 2.5, goal: 0.0726}}
  - {name: k2.5_g0.0792, params: {resistance: 2.5, goal: 0.0792}}
  - {name: k2.5_g0.1017, params: {resistance: 2.5, goal: 0.1017}}
  - {name: k2.5_g0.1081, params: {resistance: 2.5, goal: 0.1081}}
  - {name: k3.0_g0.0528, params: {resistance: 3.0, goal: 0.0528}}
  - {name: k3.0_g0.0726, params: {resistance: 3.0, goal: 0.0726}}
  - {name: k3.0_g0.0792, params: {resistance: 3.0, goal: 0.0792}}
  - {name: k3.0_g0.1017, params: {resistance: 3.0, goal: 0.1017}}
  - {name: k3.0_g0.1081, params: {resistance: 3.0, goal: 0.1081}}
  - name: zero_k3.0_g0.1017
    params: {resistance: 3.0, goal: 0.1017, start: zero}
    stages:
      learn_ct: &zero {learners: 2, cycles: 1000, eval_episodes: 3, start: zero}
      learn_true: *zero
  - name: fig4_3_k0.0_g0.0528
    params: {resistance: 0.0, goal: 0.0528, start: zero}
    stages:
      learn_ct: &single {learners: 1, cycles: 300, eval_episodes: 3, start: zero}
      learn_true: *single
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
  - name: learn_ct
    uses: learn
    params: &learners {basis: tabular, learners: 20, cycles: 500, eval_episodes: 10}
    inputs: {reward: irl.reward}
  - name: learn_true
    uses: learn
    params: *learners
