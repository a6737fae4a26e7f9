"""The README's commands are the ones CI runs."""

import re
from pathlib import Path

import pytest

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


def _readme_bench():
    """bench/readme.py as a module (the script that prints the README's figures)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("readme_bench", REPO / "bench" / "readme.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_readme_has_both_figure_blocks():
    bench = _readme_bench()
    assert bench.readme_block("seed 0", README)
    assert bench.readme_block("seeds", README)


@pytest.mark.slow
def test_the_readme_quotes_the_quickstart_run_s_figures(tmp_path):
    """Re-run the quickstart (seed 0): the README's seed-0 paragraph is the run's, to the
    character, so that a figure edited by hand, or a change of what the code computes,
    fails here."""
    bench = _readme_bench()
    run_dir, _ = bench.run_quickstart(0, tmp_path)
    fresh = bench.seed_block(run_dir, bench.manifest_cycles())
    assert bench.readme_block("seed 0", README) == fresh
    edited = README.replace(fresh, fresh.replace(".", ",", 1))  # one figure changed by hand
    assert edited != README and bench.readme_block("seed 0", edited) != fresh
