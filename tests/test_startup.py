"""Start-up: the command line builds its options from declarations, not from the code that
computes (docs/design.md §14, "Start-up"), and the declarations agree with that code."""

import subprocess
import sys

import pytest

HEAVY = ("numba", "scipy", "joblib", "armrl.trees.builder", "armrl.rl.basis", "armrl.envs.core")


def imported_after(code: str) -> set[str]:
    """The heavy modules a fresh interpreter holds after running ``code``."""
    probe = (f"import sys\n{code}\n"
             f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()
    return set(filter(None, out[-1].split(","))) if out else set()


@pytest.mark.parametrize("args", [["--help"], ["fqi", "--help"], ["learn", "--help"],
                                  ["models", "match", "--help"], ["envs"]])
def test_help_and_envs_import_neither_numba_nor_scipy(args):
    code = ("from click.testing import CliRunner\nfrom armrl.cli import cli\n"
            f"result = CliRunner().invoke(cli, {args!r})\nassert result.exit_code == 0, "
            "result.output\nprint()")
    assert imported_after(code) == set()


def test_the_probe_sees_a_heavy_import():
    """The check above can fail: importing the learner pulls numba in."""
    assert "numba" in imported_after("import armrl.rl.learn")


def test_declared_basis_kinds_are_the_bases():
    from armrl.rl.basis import BASES
    from armrl.rl.params import BASIS_KINDS

    assert tuple(BASES) == BASIS_KINDS


def test_declared_irl_algorithms_are_the_variants():
    from armrl.irl.algorithms import IRL
    from armrl.irl.params import IRL_ALGORITHMS

    assert tuple(IRL) == IRL_ALGORITHMS


def test_declared_arm_workspace_is_the_arm_s():
    from armrl.envs.arm import ArmEnv
    from armrl.envs.registry import ARM_WORKSPACE, ENVS

    assert ARM_WORKSPACE == (ArmEnv.x_min, ArmEnv.x_max)
    for name, entry in ENVS.items():
        assert entry.load().name == name


def test_show_and_status_import_neither_numba_nor_scipy(tmp_path, random_parquet_cli):
    manifest = tmp_path / "m.yaml"
    manifest.write_text("run: r\nseed: 0\ndomain: arm\ntasks:\n  - name: t\n"
                        "    params: {goal: 0.0792}\nstages:\n  - name: random\n    uses: sample\n"
                        "    params: {n: 50}\n")
    for args in (["show", str(random_parquet_cli)], ["status", str(manifest)]):
        code = ("from click.testing import CliRunner\nfrom armrl.cli import cli\n"
                f"result = CliRunner().invoke(cli, {args!r})\nassert result.exit_code == 0, "
                "result.output\nprint()")
        assert imported_after(code) == set(), args


@pytest.fixture
def random_parquet_cli(tmp_path):
    from tests.reliability.helpers import invoke

    out = tmp_path / "random.parquet"
    assert invoke("sample", "--env", "arm", "--n", 50, "-o", out).exit_code == 0
    return out
