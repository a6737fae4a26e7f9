# Fig. 7.1-7.3 (thesis §7.3): the model-augmented learner (Alg. 6.1) after one source task.
# Three source -> target pairs in one sequence (each target's library is the one made
# by the source just before it, through prev/):
#   7.1  g0.0792 -> g0.0726 (similar)   7.2  g0.0528 -> g0.0726   7.3  g0.1017 -> g0.0528 (far)
# Sources: DPG on the CT-CSIRL reward from synthetic demonstrations, 500 cycles; their
# transition and reward models (depth-3 trees, 1000 samples of the kept policy plus
# random samples) and kept policy go to a library.  Targets: learners with the library
# (biasing accepted or rejected by matching, §7.2) beside learners without it.
run: ch7_sequence
description: model-augmented learning after a similar, a medium and a far source (Fig. 7.1-7.3)
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - {name: src1_g0.0792, params: {resistance: 3.0, goal: 0.0792}}
  - {name: tgt1_g0.0726, params: {resistance: 3.0, goal: 0.0726}}
  - {name: src2_g0.0528, params: {resistance: 3.0, goal: 0.0528}}
  - {name: tgt2_g0.0726, params: {resistance: 3.0, goal: 0.0726}}
  - {name: src3_g0.1017, params: {resistance: 3.0, goal: 0.1017}}
  - {name: tgt3_g0.0528, params: {resistance: 3.0, goal: 0.0528}}
stages:
  - {name: raw, uses: synth_logs}
  - {name: demos, uses: preprocess, inputs: {raw: raw.raw}}
  - name: random
    uses: sample
    params: {n: 3000, episode_steps: 10}
  - name: irl
    params: {algorithm: ct-csirl, max_depth: 20}
    inputs: {expert: demos.transitions, random: random.transitions}
  - name: source
    uses: learn
    params: {basis: tabular, learners: 20, cycles: 500, eval_episodes: 5}
    inputs: {reward: irl.reward}
    tasks: [src1_g0.0792, src2_g0.0528, src3_g0.1017]
  - name: rollout
    uses: sample
    params: {n: 1000}
    inputs: {policy: source.policy_best}
    tasks: [src1_g0.0792, src2_g0.0528, src3_g0.1017]
  - name: models
    params: {max_depth: 3, score: f_cdf}
    inputs: {samples: random.transitions, more_samples: rollout.transitions,
             reward: irl.reward, policy: source.policy_best, expert: demos.transitions}
    tasks: [src1_g0.0792, src2_g0.0528, src3_g0.1017]
  - name: augmented
    uses: learn
    params: &target {basis: tabular, evidence: models, theta_m: fqi, bias_critic: false,
                      w_input: 0.01, learners: 20, cycles: 100, eval_episodes: 10}
    inputs: {reward: irl.reward, library: prev/models.library, expert: demos.transitions}
    tasks: [tgt1_g0.0726, tgt2_g0.0726, tgt3_g0.0528]
  - name: plain
    uses: learn
    seed_from: augmented   # the library learners' seed: a paired comparison
    params: *target
    inputs: {reward: irl.reward}
    tasks: [tgt1_g0.0726, tgt2_g0.0726, tgt3_g0.0528]
