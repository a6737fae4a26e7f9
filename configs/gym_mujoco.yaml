# armrl on a Gymnasium MuJoCo task (needs `pip install 'armrl[mujoco]'`): Alg. 3.1's
# chain on InvertedPendulum-v5's 4-D observation and 1-D force.
#
#   expert: a DPG expert on the true reward (the linear basis, the default beyond two
#     observation dimensions; docs/learner.md) and 3000 transitions of its best policy
#   random: random transitions from the sampling starts (the reset, perturbed through
#     the simulator's state; docs/datasets.md)
#   irl: CT-CSIRL on those (the basis's box where the bounds are infinite: from data)
#   learn: learners on the IRL reward; learn_true: the same on the true reward
#
# What one run printed (seed 0, `armrl run configs/gym_mujoco.yaml -j 2`, 44 s): the
# expert 391.9; learn_true's kept policy 576.5 on 100 episodes (max 1000); learn's, on
# the CT-CSIRL reward, 28.5 (the zero action scores 24.1): the IRL path does not carry
# over here, as on the pendulum (docs/datasets.md).  A library across two task variants:
# configs/gym_mujoco_library.yaml.
run: gym_mujoco
seed: 0
domain: gym:InvertedPendulum-v5
artifacts: ../artifacts
tasks:
  - name: inverted_pendulum
stages:
  - name: expert
    params: {learners: 10, cycles: 200, eval_episodes: 2, final_episodes: 10, n: 3000}
  - name: random
    uses: sample
    params: {n: 5000}
  - name: irl
    params: {algorithm: ct-csirl, max_depth: 10}
    inputs: {expert: expert.transitions, random: random.transitions}
  - name: learn
    params: &learners {learners: 10, cycles: 200, eval_episodes: 2, final_episodes: 10}
    inputs: {reward: irl.reward}
  - name: learn_true
    uses: learn
    params: *learners
