# Fig. 7.4 (thesis §7.3): from the zero state (the real-data start), resistance 0.
# Source: goal 0.1081, DPG on its CT-CSIRL reward from the zero state; its models and
# kept policy make the library.  Target: goal 0.1017, learners with and without the
# library, 300 learning episodes from the zero state.  curve.parquet's zero_success
# tells each learner's first success; `armrl report` draws the trajectories against the
# demonstrations.
run: fig7_4_zero_start
description: augmented vs plain learners from the zero state (Fig. 7.4)
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - {name: src_g0.1081, params: {resistance: 0.0, goal: 0.1081, start: zero}}
  - {name: tgt_g0.1017, params: {resistance: 0.0, goal: 0.1017, start: zero}}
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
    params: {basis: tabular, learners: 20, cycles: 300, eval_episodes: 3, start: zero}
    inputs: {reward: irl.reward}
    tasks: [src_g0.1081]
  - name: rollout
    uses: sample
    params: {n: 1000}
    inputs: {policy: source.policy_best}
    tasks: [src_g0.1081]
  - name: models
    params: {max_depth: 3, score: f_cdf}
    inputs: {samples: random.transitions, more_samples: rollout.transitions,
             reward: irl.reward, policy: source.policy_best, expert: demos.transitions}
    tasks: [src_g0.1081]
  - name: augmented
    uses: learn
    params: &target {basis: tabular, evidence: models, theta_m: fqi, bias_critic: false,
                      w_input: 0.01, learners: 20, cycles: 300, eval_episodes: 3, start: zero}
    inputs: {reward: irl.reward, library: prev/models.library, expert: demos.transitions}
    tasks: [tgt_g0.1017]
  - name: plain
    uses: learn
    seed_from: augmented   # the library learners' seed: a paired comparison
    params: *target
    inputs: {reward: irl.reward}
    tasks: [tgt_g0.1017]
