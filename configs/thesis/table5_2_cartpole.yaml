# Table 5.2 (thesis §5.3): continuous FQI on cart-pole, pole masses 0.1 / 1.0 / 2.0.
# Per mass: a DPG expert on the true reward (the Ch. 4 best policy) -> 1000 expert
# transitions; 2000 random transitions (uniform random starts, 10-step episodes);
# FQI (N_init 20, N_FQI 5) on both with the true reward (cart-pole's reward is
# known: the thesis's Fig. 4.1 IRL rewards are for discrete cart-pole); pi_tree
# and pi_linear evaluated on the true reward (100 episodes).
# bench/table5.py runs this protocol over several sample sets beside Ernst's FQI.
run: table5_2_cartpole
description: continuous FQI on cart-pole (Table 5.2), true reward
seed: 0
domain: cartpole
artifacts: ../../artifacts
tasks:
  - {name: m0.1, params: {pole_mass: 0.1}}
  - {name: m1.0, params: {pole_mass: 1.0}}
  - {name: m2.0, params: {pole_mass: 2.0}}
stages:
  - name: expert
    params: {basis: tabular, learners: 20, cycles: 100, eval_episodes: 10, n: 1000}
  - name: random
    uses: sample
    params: {n: 2000, episode_steps: 10}
  - name: fqi
    params: {basis: tabular, n_init: 20, n_fqi: 5, max_depth: 30}
    inputs: {samples: random.transitions, more_samples: expert.transitions}
  - name: eval_tree
    uses: evaluate
    params: {episodes: 100}
    inputs: {policy: fqi.pi_tree}
  - name: eval_tabular
    uses: evaluate
    params: {episodes: 100}
    inputs: {policy: fqi.pi_linear}
