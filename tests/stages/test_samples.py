"""Stored transitions' rewards (stages/samples.py): each row's true reward from its own task."""

import numpy as np
import pytest

from armrl.errors import InputDataError
from armrl.io.transitions import Transitions, write_transitions
from armrl.stages.samples import rewards_for, samples_env
from tests.reliability.helpers import assert_refused, invoke

GOALS = (0.0528, 0.1081)


def two_task_demos(with_columns: bool = True) -> Transitions:
    """Four rows of an unsplit demonstrations file (resistance 0, two goals): rows 0 and 2
    stop at their own task's goal, rows 1 and 3 at the other task's."""
    goal = np.array([GOALS[0], GOALS[0], GOALS[1], GOALS[1]])
    at = np.array([GOALS[0], GOALS[1], GOALS[1], GOALS[0]])
    s2 = np.column_stack([at, np.zeros(4)])
    extra = {"resistance": np.zeros(4), "goal": goal} if with_columns else {}
    s = s2 - np.column_stack([np.arange(1, 5) * 1e-3, np.zeros(4)])  # four distinct rows
    return Transitions(episode=np.arange(4), step=np.zeros(4, dtype=np.int32), s=s,
                       a=np.zeros((4, 1)), s2=s2, r=np.full(4, np.nan),
                       terminated=np.ones(4, dtype=bool), truncated=np.zeros(4, dtype=bool),
                       state_names=("x", "xdot"), action_names=("f",), domain="arm",
                       params={"resistance": 0.0, "tasks": [{"resistance": 0.0, "goal": g}
                                                            for g in GOALS]},
                       extra=extra)


def test_true_reward_of_an_unsplit_file_is_each_row_s_own_task_s():
    tr = two_task_demos()
    r = rewards_for(tr, samples_env(tr), "true", "demos.parquet")
    assert r.tolist() == [0.0, -1.0, 0.0, -1.0]


def test_an_unsplit_file_without_task_columns_is_refused_naming_it():
    tr = two_task_demos(with_columns=False)
    with pytest.raises(InputDataError, match=r"demos.parquet: .*2 tasks.*'goal'"):
        rewards_for(tr, samples_env(tr), "true", "demos.parquet")


def test_a_row_of_no_listed_task_is_refused_naming_it():
    tr = two_task_demos()
    tr.extra["goal"][3] = 0.0792
    with pytest.raises(InputDataError, match=r"demos.parquet: row 3: .*goal=0.0792"):
        rewards_for(tr, samples_env(tr), None, "demos.parquet")


def test_fqi_refuses_an_unsplit_file_without_task_columns_in_one_line(tmp_path):
    path = tmp_path / "bare.parquet"
    write_transitions(path, two_task_demos(with_columns=False))
    assert_refused(invoke("fqi", "--samples", path, "-o", tmp_path / "fqi"), str(path),
                   "2 tasks", "'goal'")
    assert not (tmp_path / "fqi").exists()


def test_irl_takes_the_task_parameters_an_unsplit_expert_file_shares():
    """Without the random file's domain, irl's environment is the expert file's: of two
    tasks, the resistance they share (the 'tasks' key was passed on, and refused)."""
    from armrl.stages.irl import _env_of

    expert = two_task_demos()
    random = Transitions(**{**expert.__dict__, "domain": "", "params": {}})
    env = _env_of(expert, random, "demos.parquet", "random.parquet")
    assert env.params == {"resistance": 0.0, "goal": 0.0792, "start": "random"}


def _arm_samples(path, **params):
    args = [f"--param={k}={v}" for k, v in params.items()]
    assert invoke("sample", "--env", "arm", *args, "--n", 40, "-o", path).exit_code == 0
    return path


@pytest.mark.parametrize("command", ["fqi", "models"])
def test_transitions_of_two_tasks_are_not_joined(tmp_path, command):
    """Before, `fqi --samples A --samples B` of two goals kept A's task for both files,
    so B's true rewards were recomputed at A's goal (exit 0)."""
    near = _arm_samples(tmp_path / "near.parquet", goal=0.0792)
    far = _arm_samples(tmp_path / "far.parquet", goal=0.05)
    out = tmp_path / "out"
    args = (["fqi", "--samples", near, "--samples", far, "--n-init", 1, "--n-fqi", 1, "-o", out]
            if command == "fqi" else
            ["models", "add", out, "--samples", near, "--samples", far])
    assert_refused(invoke(*args), "far.parquet: a task with goal = 0.05", "near.parquet",
                   "goal = 0.0792", "cannot be joined")
    assert not out.exists()


def test_transitions_that_differ_only_in_evaluation_starts_are_one_task(tmp_path):
    """`start` says where evaluation episodes begin, not what a transition means; a file
    that omits it (demonstrations) takes its default."""
    a = _arm_samples(tmp_path / "a.parquet", goal=0.0792, start="zero")
    b = _arm_samples(tmp_path / "b.parquet", goal=0.0792)
    result = invoke("fqi", "--samples", a, "--samples", b, "--n-init", 1, "--n-fqi", 1, "-o",
                    tmp_path / "out")
    assert result.exit_code == 0, result.output
