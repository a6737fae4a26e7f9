
"""The learner's hooks and bookkeeping (armrl.rl.learn, armrl.rl.hooks)."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.rl.basis import TabularBasis
from armrl.rl.dpg import CopdacQ
from armrl.rl.hooks import Hook
from armrl.rl.learn import Snapshots, learn
from armrl.rl.params import LearnParams

SHAPE = {"learners": 3, "cycles": 3, "eval_episodes": 2, "final_episodes": 2}


class Recorder(Hook):
    """Writes down every call, in order."""

    def __init__(self, name, calls):
        self.name, self.calls, self.steps, self.cycle_of_step = name, calls, [], []

    def on_start(self, agent):
        self.calls.append((self.name, "start", agent))

    def on_cycle(self, cycle):
        self.calls.append((self.name, "cycle", cycle))
        self.cycle = cycle

    def on_step(self, step, agent):
        self.calls.append((self.name, "step", None))
        self.steps.append((step, agent.theta.copy()))
        self.cycle_of_step.append(self.cycle)


def test_hooks_are_called_once_at_start_then_per_cycle_and_per_step_in_order():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    calls = []
    first, second = Recorder("a", calls), Recorder("b", calls)
    res = learn(env, LearnParams(**SHAPE), np.random.default_rng(0), hooks=(first, second))
    assert calls[0][:2] == ("a", "start") and calls[1][:2] == ("b", "start")
    assert calls[0][2] is calls[1][2]  # the one agent, before any step
    assert [c[2] for c in calls if c[:2] == ("a", "cycle")] == [0, 1, 2]
    names = [c[0] for c in calls[2:]]
    assert names[::2] == ["a"] * (len(names) // 2) and names[1::2] == ["b"] * (len(names) // 2)
    # one call per lockstep step, and the active rows are exactly the learning steps
    active = np.array([step.active for step, _ in first.steps])
    assert active.sum(axis=0).tolist() == res.learn_steps.sum(axis=0).tolist()
    assert active[0].all()  # not aliased: a kept step's mask is not changed afterwards


def test_a_hook_sees_each_transition_after_the_update_it_made():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    rec = Recorder("a", [])

    def reward(s, a):
        return -10.0 * np.abs(a[:, 0])

    res = learn(env, LearnParams(**SHAPE), np.random.default_rng(1), reward=reward,
                hooks=(rec,))
    changed = 0
    cycles = rec.cycle_of_step
    for (before, theta0), (step, theta1), c0, c1 in zip(rec.steps, rec.steps[1:], cycles,
                                                        cycles[1:], strict=False):
        np.testing.assert_array_equal(step.r, reward(step.s, step.a))  # the learning reward
        assert np.abs(step.a).max() <= 1.0  # the applied action: clipped to the bounds
        keep = before.active & step.active & (c0 == c1)  # within an episode, still running:
        np.testing.assert_array_equal(step.s[keep], before.s2[keep])  # where it ended
        if c0 != c1:  # a new episode starts anew; the last one's states are left alone
            assert not np.array_equal(step.s, before.s2)
        # what the hook sees already holds this step's update: only the features of s moved
        learner, cell = np.nonzero((theta1 != theta0).any(axis=2))
        idx, _ = res.basis.active(step.s)
        assert (idx[learner] == cell[:, None]).any(axis=1).all()
        assert step.active[learner].all()
        changed += len(cell)
    assert changed > 0


@pytest.mark.slow
def test_a_hook_that_does_nothing_changes_nothing_and_one_that_acts_does():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    p = LearnParams(**SHAPE)
    plain = learn(env, p, np.random.default_rng(2))
    idle = learn(env, p, np.random.default_rng(2), hooks=(Hook(),))
    for key in ("mean_return", "learn_steps", "theta_final", "theta_best", "zero_return"):
        np.testing.assert_array_equal(getattr(plain, key), getattr(idle, key))
    assert plain.champion == idle.champion

    class Freeze(Hook):  # undoes every actor update
        def on_step(self, step, agent):
            agent.theta[:] = 0.0

    frozen = learn(env, p, np.random.default_rng(2), hooks=(Freeze(),))
    assert not frozen.theta_final.any() and plain.theta_final.any()


def agent_of(L=2):
    basis = TabularBasis((0.0,), (1.0,), (2,))
    return CopdacQ(basis, L, np.array([-1.0]), np.array([1.0]), gamma=0.9, alpha_theta=0.1,
                   alpha_w=0.1, alpha_v=0.1)


def test_snapshots_keep_the_strictly_best_and_the_first_success_only():
    agent = agent_of()
    kept = Snapshots.empty(agent)
    agent.theta[:] = 1.0
    kept.first_episode(agent)
    kept.evaluated(0, np.array([-5.0, np.nan]), agent)  # NaN is never better
    kept.zero_state(0, np.array([False, True]), agent)
    agent.theta[:], agent.w[:] = 2.0, 3.0
    kept.evaluated(1, np.array([-5.0, -9.0]), agent)  # a tie keeps the earlier cycle
    kept.zero_state(1, np.array([True, True]), agent)  # learner 1 succeeded before
    assert kept.best_cycle.tolist() == [0, 1] and kept.best_return.tolist() == [-5.0, -9.0]
    assert kept.theta_best[0].max() == 1.0 and kept.theta_best[1].min() == 2.0
    assert not kept.w_best[0].any() and kept.w_best[1].min() == 3.0
    assert kept.first_success_cycle.tolist() == [1, 0]
    assert kept.theta_first_success[1].max() == 1.0
    assert kept.theta_first.max() == 1.0  # a copy, not the agent's changing weights


def test_potential_shaping_adds_gamma_phi_next_minus_phi_to_the_reward():
    """Ng et al. 1999: the learner learns on r + gamma Phi(s') - Phi(s), Phi(s') 0 at a
    terminal state; Phi the reach task's minus the steps to the goal at 0.1 m/s."""
    from armrl.envs.core import steps_to_goal

    env = make_env("reach", goal=(0.06, 0.03), start="random")
    rec = Recorder("a", [])
    params = LearnParams(**SHAPE, basis="group_tiles", shaping="potential")
    res = learn(env, params, np.random.default_rng(2), hooks=(rec,))
    assert res.settings["shaping"] == "potential"
    gamma = res.settings["gamma"]
    for step, _ in rec.steps[:50]:
        true_r, terminated = env.outcome(step.s, step.a, step.s2)
        phi = steps_to_goal(np.linalg.norm(step.s[:, :2] - env.goal, axis=1), env.dt)
        phi2 = steps_to_goal(np.linalg.norm(step.s2[:, :2] - env.goal, axis=1), env.dt)
        np.testing.assert_allclose(step.r, true_r + gamma * np.where(terminated, 0, phi2) - phi,
                                   rtol=1e-12)
    plain = Recorder("b", [])
    learn(env, LearnParams(**SHAPE, basis="group_tiles", shaping="none"),
          np.random.default_rng(2), hooks=(plain,))
    assert all(set(step.r.tolist()) <= {-1.0, 0.0} for step, _ in plain.steps)


def test_shaping_a_task_without_a_potential_is_refused_before_learning():
    from armrl.errors import ParameterError

    with pytest.raises(ParameterError, match="cartpole declares no potential") as err:
        learn(make_env("cartpole"), LearnParams(**SHAPE, shaping="potential"),
              np.random.default_rng(0))
    assert "\n" not in str(err.value)


class _StepSizes(Hook):
    """Records the actor's step size at each cycle's start."""

    def on_start(self, agent):
        self.agent, self.seen = agent, []

    def on_cycle(self, cycle):
        self.seen.append(self.agent.alpha_theta)


@pytest.mark.parametrize("decay", [None, 2.0])
def test_the_actor_decay_schedule_and_its_settings(decay):
    """``actor_decay`` tau: cycle c learns with alpha_theta / (1 + c / tau); unset, the step
    is constant and neither ``actor`` nor ``actor_decay`` is in the recorded settings."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    hook = _StepSizes()
    params = LearnParams(learners=2, cycles=4, eval_episodes=1, final_episodes=1,
                         alpha_theta=0.004, actor_decay=decay)
    result = learn(env, params, np.random.default_rng(0), hooks=[hook])
    if decay is None:
        assert hook.seen == [0.004] * 4
        assert "actor_decay" not in result.settings and "actor" not in result.settings
    else:
        np.testing.assert_allclose(hook.seen, [0.004 / (1 + c / 2.0) for c in range(4)])
        assert result.settings["actor_decay"] == 2.0


def test_the_natural_actor_reaches_the_learners_and_is_recorded():
    """``actor: natural`` on the arm's tiles (8 active features, compiled episodes): the
    learners differ from eq. 2.13's, and the setting is recorded; ``gradient`` set is the
    default's bytes."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    shape = dict(learners=2, cycles=2, eval_episodes=1, final_episodes=1)
    runs = {actor: learn(env, LearnParams(actor=actor, **shape), np.random.default_rng(0))
            for actor in (None, "natural", "gradient")}
    assert runs["natural"].settings["actor"] == "natural"
    np.testing.assert_array_equal(runs[None].theta_final, runs["gradient"].theta_final)
    assert not np.array_equal(runs[None].theta_final, runs["natural"].theta_final)
