# Fig. 4.1 (thesis §4.5.3): discrete cart-pole, pole masses 0.1 / 1.0 / 2.0.
# DPG expert on the true reward -> 3000 expert + 3000 random transitions ->
# D-CSIRL (raw and tabular features) and T-CSIRL rewards -> 20 learners x 20
# cycles x 10 evaluation episodes on each, beside learners on the true reward.
# bench/fig4_1.py runs this protocol over several seeds and prints the table.
# The learned rewards as the thesis fitted them (absorbing: zero); unset, armrl maps
# them onto [0, 1] here, the pole's fall the worst step (docs/irl.md, "The episode's end").
run: fig4_1_cartpole
description: T-CSIRL vs D-CSIRL rewards on discrete cart-pole (Fig. 4.1)
seed: 0
domain: cartpole
artifacts: ../../artifacts
tasks:
  - {name: m0.1, params: {pole_mass: 0.1, discrete: true}}
  - {name: m1.0, params: {pole_mass: 1.0, discrete: true}}
  - {name: m2.0, params: {pole_mass: 2.0, discrete: true}}
stages:
  - name: expert
    params: {basis: tabular, learners: 20, cycles: 100, eval_episodes: 10, n: 3000}
  - name: random
    uses: sample
    params: {n: 3000, episode_steps: 10}
  - name: irl_t
    uses: irl
    params: {algorithm: t-csirl, max_depth: 20, absorbing: zero}
    inputs: {expert: expert.transitions, random: random.transitions}
  - name: irl_d
    uses: irl
    params: {algorithm: d-csirl, features: raw, absorbing: zero}
    inputs: {expert: expert.transitions, random: random.transitions}
  - name: irl_d_tabular
    uses: irl
    params: {algorithm: d-csirl, features: tabular, absorbing: zero}
    inputs: {expert: expert.transitions, random: random.transitions}
  - name: learn_t
    uses: learn
    params: &learners {basis: tabular, learners: 20, cycles: 20, eval_episodes: 10}
    inputs: {reward: irl_t.reward}
  - name: learn_d
    uses: learn
    params: *learners
    inputs: {reward: irl_d.reward}
  - name: learn_d_tabular
    uses: learn
    params: *learners
    inputs: {reward: irl_d_tabular.reward}
  - name: learn_true
    uses: learn
    params: *learners
