"""The built-in domains' samples, FQI and learners give pinned numbers.

Beyond the thesis's one dimension the defaults change only where the state has more
than two dimensions (docs/learner.md); the arm, mountain car, pendulum and cart-pole
keep their results to the bit.  Each case runs a small command and hashes what its
artifacts hold (arrays by dtype, shape and bytes; scalars by value; sorted keys), not
the files: a joblib or Parquet release may encode the same numbers in other bytes.
A changed digest means a result changed: if the change is intended, say why in the
commit and pin the new digest printed by the failure.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.artifacts import load_artifact
from armrl.io.tables import read_table

LEARN = ["--learners", "3", "--cycles", "3", "--eval-episodes", "1", "--final-episodes", "2"]

CASES = {
    "arm_fqi_tiles": (["sample", "--env", "arm", "--param", "resistance=3.0", "--param",
                       "goal=0.0792", "--n", "2000", "-o", "r.parquet"],
                      ["fqi", "--samples", "r.parquet", "--n-init", "3", "--n-fqi", "2",
                       "-o", "out"]),
    "arm_fqi_tabular": (["sample", "--env", "arm", "--param", "resistance=3.0", "--param",
                         "goal=0.0792", "--n", "2000", "-o", "r.parquet"],
                        ["fqi", "--samples", "r.parquet", "--n-init", "2", "--n-fqi", "1",
                         "--basis", "tabular", "-o", "out"]),
    "mountaincar_fqi_ensemble": (["sample", "--env", "mountaincar", "--n", "1000", "-o",
                                  "m.parquet"],
                                 ["fqi", "--samples", "m.parquet", "--n-init", "2",
                                  "--n-fqi", "1", "--ensemble", "3", "-o", "out"]),
    "mountaincar_learn": (["learn", "--env", "mountaincar", *LEARN, "-o", "out"],),
    "pendulum_learn_tabular": (["learn", "--env", "pendulum", *LEARN, "--basis", "tabular",
                                "-o", "out"],),
    "cartpole_learn": (["learn", "--env", "cartpole", *LEARN, "-o", "out"],),
}

PINNED = {
    "arm_fqi_tiles":
        "7e31aee8d63738a7fd33c7492a870b96432cdbc2a2eabb1f0b80041501e8d23f",
    "arm_fqi_tabular":
        "85aefcc281f676a80a43b0f290c69e9113974421caf6279d91c1814cc694a805",
    "mountaincar_fqi_ensemble":
        "8f43a7498ba097255ab39eed82c887299e0f4597a4787d33d5ffe5ce27a25bb1",
    "mountaincar_learn":
        "bbab520a759ed0b5693ebca5a37ef9547b8e85d262e9ce529a7cbbf5c4f020c0",
    "pendulum_learn_tabular":
        "4f0f383be073f1df8713f52bd76dab0012b0938439069f39bae0b74a48c2f5f2",
    "cartpole_learn":
        "07270f3402f3b9498ecf3b0c81b15043a4bea036ca2616d366562d4b9443e22f",
}


def content_digest(value, h) -> None:
    """Feed ``value``'s numbers and structure into hash ``h`` (sorted dict keys)."""
    if isinstance(value, dict):
        h.update(b"{")
        for key in sorted(value, key=str):
            h.update(repr(key).encode())
            content_digest(value[key], h)
        h.update(b"}")
    elif isinstance(value, (list, tuple)):
        h.update(b"[")
        for item in value:
            content_digest(item, h)
        h.update(b"]")
    elif isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        h.update(f"{array.dtype.str}{array.shape}".encode())
        h.update(array.tobytes() if array.dtype != object else repr(array.tolist()).encode())
    else:
        h.update(repr(value.item() if isinstance(value, np.generic) else value).encode())


def folder_digest(folder: Path) -> str:
    """One digest of every artifact and table under ``folder`` (sidecars, logs and JSON
    summaries, which hold times and versions, left out)."""
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        if path.suffix == ".joblib":
            data = load_artifact(path).data
        elif path.suffix == ".parquet":
            data = read_table(path)[0]
        else:
            continue
        h.update(str(path.relative_to(folder)).encode())
        content_digest(data, h)
    return h.hexdigest()


def test_content_digest_sees_values_and_dtypes():
    def digest(value):
        h = hashlib.sha256()
        content_digest(value, h)
        return h.hexdigest()

    base = {"a": np.arange(3.0), "b": [1, "x"]}
    assert digest(base) == digest({"b": [1, "x"], "a": np.arange(3.0)})
    assert digest(base) != digest({"a": np.arange(3, dtype=np.float32), "b": [1, "x"]})
    assert digest(base) != digest({"a": np.nextafter(np.arange(3.0), 9), "b": [1, "x"]})
    assert digest(base) != digest({"a": np.arange(3.0), "b": [1, "y"]})


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_built_in_domain_results_are_pinned(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    for args in CASES[case]:
        result = runner.invoke(cli, [*args, "-q"], prog_name="armrl")
        assert result.exit_code == 0, result.output
    digest = folder_digest(tmp_path / "out")
    assert digest == PINNED[case], f"{case}: results changed; digest now {digest}"
