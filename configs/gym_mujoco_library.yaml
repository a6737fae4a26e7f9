# A library across two variants of a Gymnasium MuJoCo task (needs `pip install
# 'armrl[mujoco]'`): Alg. 3.1's sequence on InvertedPendulum-v5 with its reset noise at
# 0.01 (Gymnasium's default) and then 0.05 (`gymnasium.make` keywords as task params;
# the dynamics are the same, the starts wider).
#
#   expert, random, irl: as configs/gym_mujoco.yaml
#   learn: the model-augmented learners (Alg. 6.1) on the true reward, with the library of
#     the tasks before; plain: the same learners without it (paired seeds)
#   rollout, models: the task's transition, reward and demonstration models added to the
#     library (the kept policy with them)
#
# What one run printed (seed 0, `armrl run configs/gym_mujoco_library.yaml -j 2`, 56 s
# beside two benches): the second task's library learners made 127 matching decisions
# and matched nothing, so their curve is the plain learners' byte for byte.  Why: the
# default demonstration evidence finds the new task's demonstrations below the source's
# own on its demonstration model (InvertedPendulum's demonstrations end where the time
# limit or a fall ends them, not at a goal, as the arm's do), so the source is never a
# candidate.  With `evidence: models` in the learn stage's params (the thesis's lists
# alone) the transition and reward lists now admit it at 11, 21 and 21 of 125-129
# decisions (seeds 0, 1, 2; median reward margin -0.21 to -0.33, where the thesis's
# CT-CSIRL reward models gave -24.0 before a MuJoCo task's IRL defaults: docs/irl.md,
# "The episode's end"); the library learners' mean return over cycles 1-50 against the
# paired plain learners' 43.2 / 30.3, 33.7 / 37.1, 31.1 / 26.7: no transfer shown within
# the spread over seeds.
run: gym_mujoco_library
seed: 0
domain: gym:InvertedPendulum-v5
artifacts: ../artifacts
tasks:
  - {name: noise_0.01, params: {reset_noise_scale: 0.01}}
  - {name: noise_0.05, params: {reset_noise_scale: 0.05}}
stages:
  - name: expert
    params: {learners: 10, cycles: 100, eval_episodes: 2, final_episodes: 10, n: 3000}
  - name: random
    uses: sample
    params: {n: 3000}
  - name: irl
    params: {algorithm: ct-csirl, max_depth: 10}
    inputs: {expert: expert.transitions, random: random.transitions}
  - name: learn
    params: &learners {learners: 10, cycles: 200, eval_episodes: 2, final_episodes: 10}
    inputs: {library: prev/models.library, expert: expert.transitions}
  - name: plain
    uses: learn
    seed_from: learn   # the library learners' seed: a paired comparison
    params: *learners
  - name: rollout
    uses: sample
    params: {n: 1000}
    inputs: {policy: learn.policy_best}
  - name: models
    params: {max_depth: 3, max_size: 10}
    inputs: {library: prev/models.library, samples: random.transitions,
             more_samples: rollout.transitions, reward: irl.reward,
             policy: learn.policy_best, expert: expert.transitions}
