# armrl on a Gymnasium MuJoCo task (needs `pip install 'armrl[mujoco]'`): Alg. 3.1's
# chain on InvertedPendulum-v5's 4-D observation and 1-D force.
#
#   expert: a DPG expert on the true reward (the linear basis, the default beyond two
#     observation dimensions; docs/learner.md) and 3000 transitions of its best policy
#   random: random transitions from the sampling starts (the reset, perturbed through
#     the simulator's state; docs/datasets.md)
#   irl: CT-CSIRL on those (the basis's box where the bounds are infinite: from data;
#     a MuJoCo task's defaults: the score's agreement under the density Q, mapped onto
#     [0, 1] so that the pole's fall is the worst step: docs/irl.md, "The episode's end")
#   learn: learners on the IRL reward; learn_true: the same on the true reward
#
# What one run printed (seed 0, `armrl run configs/gym_mujoco.yaml -j 2`, 50 s beside two
# benches; each kept policy by `armrl evaluate --episodes 100`): the expert 283.1;
# learn_true's kept policy 382.4 (max 1000); learn's, on the CT-CSIRL reward, 452.8.
# With the thesis's reward (`reward_model: tree, score_q: probability, absorbing: zero`)
# learn's was 24.0, the zero action's 24.1 (bench/gym_irl.py prints both over
# seeds).  A library across two task variants: configs/gym_mujoco_library.yaml.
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
