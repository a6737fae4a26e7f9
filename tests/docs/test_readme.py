"""The README's commands are the ones CI runs."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text()


def section_commands(heading: str) -> list[str]:
    """The command lines of the ```bash blocks under ``## heading`` (comments dropped)."""
    body = README.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", body, flags=re.S):
        lines += [line.split("  #")[0].strip() for line in block.splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def ci_commands() -> list[str]:
    """The lines .ci/run runs after moving to the repository root."""
    lines = (REPO / ".ci" / "run").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("cd ")) + 1
    return [line.strip() for line in lines[start:] if line.strip() and
            not line.lstrip().startswith("#")]


def test_ci_runs_the_readme_install_and_test_lines_verbatim():
    assert ci_commands() == section_commands("Install") + section_commands("Tests")


def test_ci_runs_plain_pytest():
    assert "pytest" in ci_commands()
    assert not any("python -m pytest" in line for line in ci_commands())
