# Fig. 6.1 (thesis §6.6.4): gradient biasing toward a fixed policy (Alg. 6.2, eq. 6.6).
# Three source tasks (resistance 3.0; goals 0.0726 near, 0.0528 medium, 0.1017 far)
# train DPG learners on the true reward; the target task (goal 0.0792) runs learners
# biased toward each source's kept policy, and unbiased ones.  `armrl report` draws
# the four curves of the target side by side.  bench/fig6_1.py runs the protocol with
# 120 learners per condition over two source sets and prints the gains.
run: fig6_1_biasing
description: biasing toward near / medium / far source policies (Fig. 6.1)
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - {name: g0.0726, params: {resistance: 3.0, goal: 0.0726}}
  - {name: g0.0528, params: {resistance: 3.0, goal: 0.0528}}
  - {name: g0.1017, params: {resistance: 3.0, goal: 0.1017}}
  - {name: target_g0.0792, params: {resistance: 3.0, goal: 0.0792}}
stages:
  - name: source
    uses: learn
    params: {basis: tabular, learners: 20, cycles: 300, eval_episodes: 5}
    tasks: [g0.0726, g0.0528, g0.1017]
  - name: no_biasing
    uses: learn
    params: &target {basis: tabular, bias_critic: false, learners: 40, cycles: 200, eval_episodes: 10,
                     w_input: 0.01, w_decay: 0.001}
    tasks: [target_g0.0792]
  - name: near
    uses: learn
    params: *target
    inputs: {bias: g0.0726/source.policy_best}
    tasks: [target_g0.0792]
  - name: medium
    uses: learn
    params: *target
    inputs: {bias: g0.0528/source.policy_best}
    tasks: [target_g0.0792]
  - name: far
    uses: learn
    params: *target
    inputs: {bias: g0.1017/source.policy_best}
    tasks: [target_g0.0792]
