"""Item 9 and item 2's memory estimate: degenerate inputs are refused or warned in one
line by the rules of docs/design.md §3.1 ("Degenerate inputs"); settings whose arrays
cannot fit in memory are refused before the computation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import armrl.params
from armrl.haptics.demonstrations import take_rows
from armrl.io.transitions import concat_transitions, read_transitions, write_transitions
from tests.reliability.helpers import assert_refused, invoke

ARM = ("--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792")


def variant(random_parquet: Path, name: str, change) -> Path:
    out = random_parquet.with_name(name)
    write_transitions(out, change(read_transitions(random_parquet)))
    return out


def warnings_of(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("armrl: warning:")]


def shuffled(tr):
    return take_rows(tr, np.random.default_rng(0).permutation(len(tr)))


@pytest.mark.parametrize(("case", "change", "message"), [
    ("the random file itself", None, "the same transitions as"),
    ("the random rows shuffled", shuffled, "the same transitions as"),
    ("one transition", lambda tr: take_rows(tr, np.array([0])), "1 expert transition; IRL "
                                                                 "needs at least 2"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_irl_refuses_an_expert_file_it_cannot_learn_from(tmp_path, random_parquet, case,
                                                         change, message):
    expert = random_parquet if change is None else variant(random_parquet, "e.parquet",
                                                           change)
    out = tmp_path / "r.joblib"
    assert_refused(invoke("irl", "--expert", expert, "--random", random_parquet, "-o", out),
                   str(expert), message)
    assert not out.exists()


def test_every_row_duplicated_is_warned_naming_the_file(tmp_path, random_parquet):
    doubled = variant(random_parquet, "doubled.parquet",
                      lambda tr: concat_transitions([tr, tr], ["a", "b"]))
    result = invoke("fqi", "--samples", doubled, "--n-init", 1, "--n-fqi", 1,
                    "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    assert warnings_of(result) == [f"armrl: warning: {doubled}: every row appears at least "
                                   "twice (200 distinct of 400): a file joined with itself?"]


def test_repeated_episodes_from_one_start_are_not_warned(tmp_path, random_parquet):
    """A deterministic policy's episodes from one start (Fig. 7.4's zero-start rollouts)
    repeat every row legitimately: no warning (a file joined with itself still is, above)."""
    def one_episode_three_times(tr):
        first = take_rows(tr, np.flatnonzero(tr.episode == tr.episode[0]))
        return concat_transitions([first] * 3, ["a", "b", "c"])

    repeated = variant(random_parquet, "repeated.parquet", one_episode_three_times)
    result = invoke("fqi", "--samples", repeated, "--n-init", 1, "--n-fqi", 1,
                    "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    assert warnings_of(result) == []


def test_states_far_outside_the_domain_are_warned_naming_the_file(tmp_path, random_parquet):
    def in_millimetres(tr):
        tr.s, tr.s2 = tr.s * 1000, tr.s2 * 1000
        return tr

    far = variant(random_parquet, "mm.parquet", in_millimetres)
    result = invoke("irl", "--expert", far, "--random", random_parquet, "--max-depth", 2,
                    "-o", tmp_path / "r.joblib")
    assert result.exit_code == 0, result.output
    (line,) = warnings_of(result)
    assert line.startswith(f"armrl: warning: {far}: ") and "far outside the arm domain" in line


def test_plain_inputs_raise_no_warning(tmp_path, random_parquet):
    result = invoke("fqi", "--samples", random_parquet, "--n-init", 1, "--n-fqi", 1,
                    "-o", tmp_path / "fqi")
    assert result.exit_code == 0 and warnings_of(result) == []


def test_a_model_fitted_on_a_handful_of_rows_is_warned(tmp_path, random_parquet):
    few = variant(random_parquet, "few.parquet", lambda tr: take_rows(tr, np.arange(5)))
    result = invoke("models", "add", tmp_path / "lib", "--samples", few, "--name", "few")
    assert result.exit_code == 0, result.output
    (line,) = warnings_of(result)
    assert f"{few}: models fitted on 5 rows, fewer than 2 x min_leaf (40)" in line


@pytest.fixture
def one_gib(monkeypatch):
    monkeypatch.setattr(armrl.params, "available_memory", lambda: 2**30)


@pytest.mark.parametrize(("args", "culprit"), [
    (["sample", *ARM, "--n", 10**8], "--n 100000000"),
    (["learn", *ARM, "--learners", 10**5, "--cycles", 10**4], "--learners 100000 x --cycles"),
    (["learn", *ARM, "--learners", 10, "--bins", "3000,3000"],  # 8 tilings of 3001 x 3001
     "72,048,008 basis features"),
], ids=["sample --n", "learners x cycles", "basis"])
def test_settings_that_cannot_fit_in_memory_are_refused_first(tmp_path, one_gib, args,
                                                              culprit):
    out = tmp_path / "out"
    line = assert_refused(invoke(*args, "-o", out), culprit, "GiB of memory (estimated)",
                          "more than the 1.0 GiB available")
    assert "ask for less" in line
    assert not out.exists()
