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
# What one run printed (seed 0, `armrl run configs/gym_mujoco_library.yaml -j 2`, 38 s):
# the second task's library learners made 127 matching decisions and matched nothing, so
# their curve is the plain learners' byte for byte (last 20 cycles 78.9 both).  Why: the
# default demonstration evidence finds the new task's demonstrations 1.49 below the
# source's own on its demonstration model and the learners' own episode ends 2.51 below
# (median), so the source is never a candidate (InvertedPendulum's demonstrations end
# where the time limit or a fall ends them, not at a goal, as the arm's do).  With
# `evidence: models` (the thesis's lists alone) the transition model matches (median
# score 0.001, margin +0.19) and the reward list vetoes it (median score -4.30, margin
# -24.0: the CT-CSIRL reward models disagree; the IRL path does not carry over here,
# docs/irl.md).  Transfer on MuJoCo tasks is not shown by this manifest yet.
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
