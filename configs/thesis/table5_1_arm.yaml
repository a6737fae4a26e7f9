# Table 5.1 (thesis §5.3): continuous FQI on the arm, rows 0-2.
# Per row: a DPG expert on the true reward (the Ch. 4 best policy) -> s_e expert
# transitions; s_r random transitions (uniform random starts, 10-step episodes);
# a CT-CSIRL reward (Ch. 4) from 10 synthetic demonstrations (synth_logs ->
# preprocess) and 3000 random transitions; FQI on random + expert samples
# relabelled with the IRL reward; pi_tree and pi_linear evaluated on the true
# reward (100 episodes).  bench/table5.py runs this protocol over several sample
# sets (true reward and CT-CSIRL reward) beside Ernst's FQI.
run: table5_1_arm
description: continuous FQI on the arm (Table 5.1), IRL rewards, true-reward evaluation
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - name: row0
    params: {resistance: 0.5, goal: 0.1081}
    stages: {random: {n: 10000}, expert: {n: 5000}, fqi: {n_init: 100, n_fqi: 5}}
  - name: row1
    params: {resistance: 1.5, goal: 0.1017}
    stages: {random: {n: 5000}, expert: {n: 5000}, fqi: {n_init: 50, n_fqi: 20}}
  - name: row2
    params: {resistance: 3.0, goal: 0.0726}
    stages: {random: {n: 5000}, expert: {n: 5000}, fqi: {n_init: 50, n_fqi: 20}}
stages:
  - name: raw
    uses: synth_logs
    params: {trials: 10}
  - name: demos
    uses: preprocess
    inputs: {raw: raw.raw}
  - name: irl_random
    uses: sample
    params: {n: 3000, episode_steps: 10}
  - name: irl
    params: {algorithm: ct-csirl, max_depth: 20}
    inputs: {expert: demos.transitions, random: irl_random.transitions}
  - name: expert
    params: {basis: tabular, learners: 20, cycles: 500, eval_episodes: 10}
  - name: random
    uses: sample
    params: {episode_steps: 10}
  - name: fqi
    params: {basis: tabular, max_depth: 30}
    inputs: {samples: random.transitions, more_samples: expert.transitions,
             reward: irl.reward}
  - name: eval_tree
    uses: evaluate
    params: {episodes: 100}
    inputs: {policy: fqi.pi_tree}
  - name: eval_tabular
    uses: evaluate
    params: {episodes: 100}
    inputs: {policy: fqi.pi_linear}
