"""Fixtures of the reliability suite."""

from pathlib import Path

import pytest

from tests.reliability.helpers import invoke


@pytest.fixture
def random_parquet(tmp_path: Path) -> Path:
    """A small arm transitions file (written by the command line)."""
    out = tmp_path / "random.parquet"
    result = invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--param",
                    "goal=0.0792", "--n", 200, "--episode-steps", 10, "-o", out)
    assert result.exit_code == 0, result.output
    return out
