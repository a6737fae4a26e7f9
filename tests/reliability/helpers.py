"""Helpers of the reliability suite: run a command, check the one-line refusal."""

from __future__ import annotations

import hashlib
from pathlib import Path

from click.testing import CliRunner, Result

from armrl.cli import cli


def invoke(*args) -> Result:
    return CliRunner().invoke(cli, [str(a) for a in args], prog_name="armrl")


def assert_refused(result: Result, *culprits: str, code: int = 2) -> str:
    """The command failed with ``code``, printing exactly one line ``armrl: error: ...``
    that names every one of ``culprits``, and no traceback; returns the line."""
    assert result.exit_code == code, (result.exit_code, result.output, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    assert line.startswith("armrl: error: "), line
    for culprit in culprits:
        assert culprit in line, (culprit, line)
    assert "Traceback" not in result.output
    return line


def tree_digest(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` and its sha256 (to show an input is unchanged)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}
