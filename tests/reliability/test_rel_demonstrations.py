"""Demonstrations given as ``expert`` to ``learn``, ``models add`` and ``models match``:
empty files, another domain's states and a library without a demonstration list are
one-line refusals that write nothing."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from tests.reliability.helpers import assert_refused, invoke, tree_digest


@pytest.fixture
def files(tmp_path, random_parquet):
    """An arm batch, a zero-row copy of it, cart-pole transitions, and an arm library
    with (lib) and without (bare) a demonstration list."""
    zero = tmp_path / "zero.parquet"
    pq.write_table(pq.read_table(random_parquet).slice(0, 0), zero)
    cart = tmp_path / "cart.parquet"
    assert invoke("sample", "--env", "cartpole", "--n", 100, "-o", cart).exit_code == 0
    for name, extra in (("lib", ["--expert", random_parquet]), ("bare", [])):
        made = invoke("models", "add", tmp_path / name, "--samples", random_parquet,
                      "--max-depth", 1, *extra)
        assert made.exit_code == 0, made.output
    return {"arm": random_parquet, "zero": zero, "cart": cart, "lib": tmp_path / "lib",
            "bare": tmp_path / "bare", "out": tmp_path / "out"}


CASES = [
    ("add, no rows", ["models", "add", "{out}", "--samples", "{arm}", "--expert", "{zero}"],
     ["zero.parquet", "0 rows"]),
    ("add, other domain", ["models", "add", "{out}", "--samples", "{arm}", "--expert",
                           "{cart}"], ["cart.parquet", "'cartpole'", "(x, xdot)"]),
    ("match, other domain", ["models", "match", "{lib}", "--samples", "{arm}", "--expert",
                             "{cart}", "--kind", "demonstration"], ["cart.parquet", "(x, xdot)"]),
    ("match all, other domain", ["models", "match", "{lib}", "--samples", "{arm}", "--expert",
                                 "{cart}", "--kind", "all"], ["cart.parquet", "(x, xdot)"]),
    ("match, no demonstration list", ["models", "match", "{bare}", "--samples", "{arm}",
                                      "--expert", "{arm}", "--kind", "demonstration"],
     ["bare", "demonstration list is empty"]),
    ("learn, other domain", ["learn", "--env", "arm", "--models", "{lib}", "--expert",
                             "{cart}", "--learners", "2", "--cycles", "2", "-o", "{out}"],
     ["cart.parquet", "(x, xdot)"]),
    ("learn, no rows", ["learn", "--env", "arm", "--models", "{lib}", "--expert", "{zero}",
                        "--learners", "2", "--cycles", "2", "-o", "{out}"],
     ["zero.parquet", "0 rows"]),
]


@pytest.mark.parametrize(("label", "args", "culprits"), CASES, ids=[c[0] for c in CASES])
def test_bad_demonstrations_are_refused_in_one_line(tmp_path, files, label, args, culprits):
    before = tree_digest(tmp_path)
    assert_refused(invoke(*[a.format(**files) for a in args]), *culprits)
    assert tree_digest(tmp_path) == before and not files["out"].exists()


def test_a_goal_outside_the_arm_s_workspace_is_refused_naming_its_row(tmp_path):
    """Before, preprocess accepted a 5 m goal (the workspace ends at 0.15 m)."""
    import csv

    raw = tmp_path / "raw"
    result = invoke("synth-logs", "-o", raw, "--goals", "0.0792", "--resistances", "3.0",
                    "--trials", 2)
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((raw / "trials.csv").open()))
    rows[1]["goal"] = "5"
    with (raw / "trials.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    before = tree_digest(raw)
    out = tmp_path / "demos.parquet"
    assert_refused(invoke("preprocess", raw, "-o", out), "trials.csv", "'goal'",
                   "goal 5 m lies outside [-0.02, 0.15] m")
    assert not out.exists() and tree_digest(raw) == before
