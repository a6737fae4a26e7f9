"""The batched MuJoCo stepping (armrl.envs.mujoco_batch): the same starts, steps and flags
as Gymnasium's loop, to the solver's tolerance where a constraint is active and bit for
bit where none is; deterministic for any batch size and thread count.  Skipped without
``mujoco``."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armrl.envs import make_env, mujoco_batch
from armrl.envs.gym_adapter import LoopVectorEnv
from armrl.envs.mujoco_batch import MUJOCO_TASKS, MujocoVectorEnv
from armrl.errors import ParameterError

pytest.importorskip("mujoco", reason="needs mujoco: pip install 'armrl[mujoco]'")

TASKS = list(MUJOCO_TASKS)


@pytest.fixture(autouse=True)
def _mujoco_log_elsewhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo's MUJOCO_LOG.TXT stays out of the repository


def _pair(task: str, n: int, start: str, seed: int = 3):
    env = make_env(f"gym:{task}")
    batch, loop = env.vector(n, np.random.default_rng(seed)), \
        LoopVectorEnv(env, n, np.random.default_rng(seed))
    return env, batch, loop, batch.reset(start=start), loop.reset(start=start)


def _steps(env, batches, steps: int, scale: float, seed: int = 0):
    """The outputs of each batch under the same uniform actions of +-``scale`` x the bounds."""
    rng = np.random.default_rng(seed)
    high = env.action_space.high
    outs = [[] for _ in batches]
    for _ in range(steps):
        a = rng.uniform(-scale, scale, (batches[0].n, len(high))) * high
        for out, batch in zip(outs, batches, strict=True):
            out.append(batch.step(a))
    return outs


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("start", ["eval", "sampling"])
def test_the_batch_starts_where_the_loop_starts(task, start):
    env, batch, loop, s_batch, s_loop = _pair(task, 6, start)
    assert isinstance(batch, MujocoVectorEnv)
    np.testing.assert_array_equal(s_batch, s_loop)
    mask = np.arange(6) % 3 == 0
    again = batch.reset(mask=mask, start=start)
    np.testing.assert_array_equal(again, loop.reset(mask=mask, start=start))
    np.testing.assert_array_equal(again[~mask], s_batch[~mask])  # the others untouched


@pytest.mark.parametrize(("task", "steps"), [("InvertedPendulum-v5", 20), ("Reacher-v5", 50)])
def test_without_an_active_constraint_the_batch_is_the_loop_bit_for_bit(task, steps):
    """Small forces from the task's reset (before the pendulum falls onto its hinge's
    limit; a whole Reacher episode): no joint limit is reached, so the solver's warmstart
    plays no part and every output equals Gymnasium's (Reacher's fingertip read where
    Gymnasium reads it, after the last simulator step)."""
    env, batch, loop, _, _ = _pair(task, 6, "eval")
    got, want = _steps(env, [batch, loop], steps, 0.05)
    for g, w in zip(got, want, strict=True):
        for x, y in zip(g, w, strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("task", TASKS)
def test_the_batch_steps_as_the_loop_to_the_solvers_tolerance(task):
    """Full-range actions from the wide starts: joint limits and (HalfCheetah) contacts are
    active; observations and rewards agree to 1e-6 over 20 steps, the flags exactly."""
    env, batch, loop, _, _ = _pair(task, 6, "sampling")
    got, want = _steps(env, [batch, loop], 20, 1.0)
    for (obs, r, term, trunc, applied), (obs_l, r_l, term_l, trunc_l, applied_l) in zip(
            got, want, strict=True):
        np.testing.assert_allclose(obs, obs_l, rtol=0, atol=1e-6)
        np.testing.assert_allclose(r, r_l, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(term, term_l)
        np.testing.assert_array_equal(trunc, trunc_l)
        np.testing.assert_array_equal(applied, applied_l)


@pytest.mark.parametrize(("task", "params"), [
    ("InvertedPendulum-v5", {"max_episode_steps": 3}),  # falls on the limit's step
    ("InvertedPendulum-v5", {"frame_skip": 3}),
    ("Reacher-v5", {"reward_dist_weight": 0.25, "reward_control_weight": 2.0,
                    "frame_skip": 1}),
    ("HalfCheetah-v5", {"exclude_current_positions_from_observation": False,
                        "forward_reward_weight": 0.5, "ctrl_cost_weight": 1.0}),
])
def test_the_tasks_keywords_are_honoured_as_in_the_loop(task, params):
    """gymnasium.make's keywords (frame skip, reward weights, observation layout, time
    limit) give the loop's outputs; a copy that terminates on the time limit's step is
    both terminated and truncated in both forms (Gymnasium's TimeLimit flag)."""
    env = make_env(f"gym:{task}", **params)
    batch, loop = env.vector(4, np.random.default_rng(0)), \
        LoopVectorEnv(env, 4, np.random.default_rng(0))
    np.testing.assert_array_equal(batch.reset(), loop.reset())
    push = np.full((4, len(env.action_names)), env.action_space.high)
    both = False
    for _ in range(6):
        out = batch.step(push)
        for x, y in zip(out, loop.step(push), strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9)
        both |= bool((out[2] & out[3]).any())
    assert both == (params.get("max_episode_steps") == 3)


def test_reacher_positions_are_gymnasiums_and_near_the_forward_kinematics():
    """fingertip - target from the state alone: the two links' lengths (0.1 and 0.11 m in
    reacher.xml) and the target's slide joints; Gymnasium's reading (the RK4 integrator's
    last stage) is millimetres from it at full torques."""
    env, batch, _, _, _ = _pair("Reacher-v5", 4, "sampling")
    obs = _steps(env, [batch], 5, 1.0)[0][-1][0]
    q = batch._sim.qpos(batch.physics)
    tip = np.c_[0.1 * np.cos(q[:, 0]) + 0.11 * np.cos(q[:, 0] + q[:, 1]),
                0.1 * np.sin(q[:, 0]) + 0.11 * np.sin(q[:, 0] + q[:, 1])]
    gap = np.abs(obs[:, 8:] - (tip - q[:, 2:4]))
    assert gap.max() < 0.01 and gap.max() > 1e-9


@pytest.mark.parametrize("task", TASKS)
def test_the_same_bytes_for_any_thread_count_and_in_a_subset(task, monkeypatch):
    """20 copies on the thread pool (2 chunks where there are 2 cores) and on the calling
    thread alone (1 chunk) step to the same bytes; so do a subset's rows."""
    env = make_env(f"gym:{task}")
    actions = env.sample_actions(np.random.default_rng(0), 20 * 10).reshape(10, 20, -1)
    chunks, rollout = [], mujoco_batch.Simulator.rollout

    def counted(self, states, control, frames, n_chunks):
        chunks.append(n_chunks)
        return rollout(self, states, control, frames, n_chunks)

    monkeypatch.setattr(mujoco_batch.Simulator, "rollout", counted)

    def run(rows_per_thread: int):
        monkeypatch.setattr(mujoco_batch, "ROWS_PER_THREAD", rows_per_thread)
        batch = env.vector(20, np.random.default_rng(3))
        batch.reset(start="sampling")
        return batch, [batch.step(a) for a in actions]

    threaded, got = run(8)
    alone, want = run(10**6)
    assert set(chunks) == ({2, 1} if mujoco_batch.available_cores() >= 2 else {1})
    for g, w in zip(got, want, strict=True):
        for x, y in zip(g, w, strict=True):
            np.testing.assert_array_equal(x, y)
    keep = np.arange(20) % 4 == 1
    sub = threaded.subset(keep)
    a = env.sample_actions(np.random.default_rng(5), 20)
    np.testing.assert_array_equal(sub.step(a[keep])[0], threaded.step(a)[0][keep])


def test_reacher_truncates_at_its_time_limit_and_never_terminates():
    env, batch, _, _, _ = _pair("Reacher-v5", 3, "eval")
    outs = _steps(env, [batch], env.max_episode_steps, 1.0)[0]
    assert not any(o[3].any() for o in outs[:-1])
    assert outs[-1][3].all() and not any(o[2].any() for o in outs)
    assert batch.done.all()


def test_the_pendulum_terminates_where_the_loop_does_and_earns_nothing_then():
    env, batch, loop, _, _ = _pair("InvertedPendulum-v5", 8, "eval")
    got, want = _steps(env, [batch, loop], 30, 1.0)
    ended = np.zeros(8, dtype=bool)
    for (_, r, term, _, _), (_, r_l, term_l, _, _) in zip(got, want, strict=True):
        np.testing.assert_array_equal(term, term_l)
        np.testing.assert_array_equal(r, r_l)
        np.testing.assert_array_equal(r, (~term).astype(float))
        ended |= term
    assert ended.any()


def test_other_tasks_run_gymnasiums_loop_and_given_states_are_refused():
    assert isinstance(make_env("gym:Pendulum-v1").vector(2), LoopVectorEnv)
    assert isinstance(make_env("gym:Hopper-v5").vector(2), LoopVectorEnv)  # not in the table
    batch = make_env("gym:InvertedPendulum-v5").vector(2)
    with pytest.raises(ParameterError, match="cannot start from a given state"):
        batch.reset(state=np.zeros(4))


def test_a_model_with_a_history_buffer_steps_as_the_loop(tmp_path):
    """An actuator with a delay keeps a history in the simulator's state, between the
    activations and the warmstart: the last frame's state layout puts it there."""
    import gymnasium.envs.mujoco as assets

    xml = (Path(assets.__file__).parent / "assets" / "reacher.xml").read_text()
    motor = 'joint="joint0"/>'
    assert motor in xml
    delayed = tmp_path / "reacher_delay.xml"
    delayed.write_text(xml.replace(motor, 'joint="joint0" delay="0.02" nsample="4"/>'))
    env = make_env("gym:Reacher-v5", xml_file=str(delayed))
    assert env.gym_env.unwrapped.model.nhistory > 0
    batch, loop = env.vector(4, np.random.default_rng(0)), \
        LoopVectorEnv(env, 4, np.random.default_rng(0))
    np.testing.assert_array_equal(batch.reset(), loop.reset())
    got, want = _steps(env, [batch, loop], 30, 0.05)
    for g, w in zip(got, want, strict=True):
        for x, y in zip(g, w, strict=True):
            np.testing.assert_array_equal(x, y)


FORKED = """
import os, sys
import numpy as np
from armrl.envs import make_env
batch = make_env("gym:InvertedPendulum-v5").vector(20, np.random.default_rng(0))
batch.reset()
batch.step(np.zeros((20, 1)))  # the parent's thread pool exists
for child_steps in (True, False):
    pid = os.fork()
    if pid == 0:
        if child_steps:
            batch.step(np.zeros((20, 1)))
        sys.exit(0)
    print(os.waitpid(pid, 0)[1])
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_forked_child_steps_and_exits_cleanly(tmp_path):
    """The parent's rollout threads do not exist in a forked child: the child makes its
    own pool, and exiting does not destroy the parent's (which aborted or hung)."""
    done = subprocess.run([sys.executable, "-c", FORKED], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0", "0"]
