# A mixed task sequence (Alg. 3.1) on seven arm tasks: some have a near predecessor in
# the library, some have none.  Library learners (Alg. 6.1, with the demonstration
# evidence of docs/design.md §10.8) beside plain ones, 20 each, per task.
#
#   task            predecessor in the library            expected
#   k3.0_g0.0792    (the library is empty)                 -
#   k3.0_g0.0726    near: k3.0_g0.0792, 6.6 mm             faster
#   k0.0_g0.0528    none: other resistance, goals >= 20 mm  as plain
#   k3.0_g0.1017    none: nearest goal 22.5 mm              as plain
#   k3.0_g0.1081    near: k3.0_g0.1017, 6.4 mm             faster
#   k0.0_g0.0580    near: k0.0_g0.0528, 5.2 mm             faster
#   k1.5_g0.0792    none: resistance 1.5 from every model  as plain
#
# Per task: raw (synthetic) -> demos -> irl (CT-CSIRL) -> learn (with the library so far
# and this task's demonstrations) and learn_plain -> rollout of the kept policy ->
# models (transition, reward, and where the demonstrations end) added to the library.
# bench/sequence.py runs it over several seeds and prints the table; `armrl report`
# shows it per task.
run: sequence_mixed
description: Alg. 3.1 on seven arm tasks, near and unrelated predecessors mixed
seed: 0
domain: arm
artifacts: ../artifacts
tasks:
  - {name: k3.0_g0.0792, params: {resistance: 3.0, goal: 0.0792}}
  - {name: k3.0_g0.0726, params: {resistance: 3.0, goal: 0.0726}}
  - {name: k0.0_g0.0528, params: {resistance: 0.0, goal: 0.0528}}
  - {name: k3.0_g0.1017, params: {resistance: 3.0, goal: 0.1017}}
  - {name: k3.0_g0.1081, params: {resistance: 3.0, goal: 0.1081}}
  - {name: k0.0_g0.0580, params: {resistance: 0.0, goal: 0.0580}}
  - {name: k1.5_g0.0792, params: {resistance: 1.5, goal: 0.0792}}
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
    params: &learners {learners: 20, cycles: 100, eval_episodes: 5}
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
