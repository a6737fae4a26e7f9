"""The README's quickstart figures, from runs: configs/quickstart.yaml on seed 0 (the figures
the README quotes for one run) and on seeds 0-4 (the same comparison, mean +- sd over seeds).

Prints both Markdown blocks as the README holds them between ``<!-- bench/readme.py: ... -->``
markers, and the wall time of each run; ``--write`` puts the blocks into README.md and
copies seed 0's report pictures of task 2 into docs/images.  tests/docs/test_readme.py
re-runs seed 0 and fails when the README's block is not this script's.

    python bench/readme.py [--seeds 0 1 2 3 4] [--write] [--keep DIR]
"""

from __future__ import annotations

import argparse
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from armrl.pipeline import run
from armrl.report import OVERVIEW, WINDOW, make_report, overview, scan_run

REPO = Path(__file__).resolve().parents[1]
MANIFEST = REPO / "configs" / "quickstart.yaml"
README = REPO / "README.md"
IMAGES = REPO / "docs" / "images"
SHOWN, UNMATCHED = "k3.0_g0.0726", "k3.0_g0.1017"  # task 2 (a near source), task 3 (none)
PICTURES = ("curves", "learn_biasing", "learn_trajectories")


def run_quickstart(seed: int, folder: Path) -> tuple[Path, float]:
    """The quickstart manifest with ``seed``, its artifacts in ``folder``; (run dir, s)."""
    doc = yaml.safe_load(MANIFEST.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    doc["seed"], doc["artifacts"] = seed, str(folder / "artifacts")
    path = folder / MANIFEST.name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    start = time.perf_counter()
    report = run(path)
    if report.exit_code:
        raise SystemExit(f"seed {seed}: the quickstart failed")
    return folder / "artifacts" / doc["run"], time.perf_counter() - start


def figures(run_dir: Path) -> dict[tuple[str, str], dict[str, str]]:
    """(task, learners) -> the report's overview row (armrl.report.overview)."""
    return {(row[0], row[1]): dict(zip(OVERVIEW, row, strict=True))
            for row in overview(scan_run(run_dir))}


def _gain(ours: str, theirs: str) -> str:
    a, b = float(ours), float(theirs)
    return f"{(a - b) / abs(b):+.1%}"


def seed_block(run_dir: Path, cycles: int) -> str:
    """The README's paragraph of one run's figures."""
    rows = figures(run_dir)
    lib, plain = rows[(SHOWN, "learn")], rows[(SHOWN, "learn_plain")]
    windows = [(f"first {WINDOW} cycles", f"cycles 1-{WINDOW}"), ("all cycles",
                f"all {cycles} cycles"), (f"last {WINDOW} cycles", f"the last {WINDOW}")]
    parts = [f"{label} {lib[key]} against {plain[key]} ({_gain(lib[key], plain[key])})"
             for key, label in windows]
    far, far_plain = rows[(UNMATCHED, "learn")], rows[(UNMATCHED, "learn_plain")]
    success = f"success, last {WINDOW}"
    return (f"Task 2, mean return on the true reward over its learners, library against "
            f"plain: {'; '.join(parts)}; success over the last {WINDOW} cycles "
            f"{lib[success]} against {plain[success]}.  The library learners biased on "
            f"{lib['biased']}.  Task 3's library learners biased on {far['biased']}: "
            f"{far['all cycles']} against {far_plain['all cycles']} over all cycles.")


def seeds_block(run_dirs: dict[int, Path], cycles: int) -> str:
    """The README's table: task 2's comparison over seeds, mean +- sd over seeds."""
    seeds = sorted(run_dirs)
    lines = [f"| task 2, seeds {seeds[0]}-{seeds[-1]} | library | plain | library better |",
             "|---|---|---|---|"]
    rows = {seed: figures(run_dirs[seed]) for seed in seeds}
    for key, label in ((f"first {WINDOW} cycles", f"cycles 1-{WINDOW}"),
                       ("all cycles", f"all {cycles} cycles"),
                       (f"last {WINDOW} cycles", f"last {WINDOW} cycles")):
        lib = np.array([float(rows[s][(SHOWN, "learn")][key]) for s in seeds])
        plain = np.array([float(rows[s][(SHOWN, "learn_plain")][key]) for s in seeds])
        sd = (lambda x: np.std(x, ddof=1)) if len(seeds) > 1 else (lambda x: 0.0)
        lines.append(f"| {label} | {lib.mean():.1f} +- {sd(lib):.1f} | "
                     f"{plain.mean():.1f} +- {sd(plain):.1f} | on {int((lib > plain).sum())} "
                     f"of {len(seeds)} seeds |")
    return "\n".join(lines)


def manifest_cycles() -> int:
    """The quickstart learners' cycles (its ``learn`` stage)."""
    stages = yaml.safe_load(MANIFEST.read_text())["stages"]
    return next(s for s in stages if s["name"] == "learn")["params"]["cycles"]


def marked(name: str, block: str) -> str:
    return f"<!-- bench/readme.py: {name} -->\n{block}\n<!-- /bench/readme.py -->"


def _pattern(name: str) -> str:
    return (rf"<!-- bench/readme.py: {re.escape(name)} -->\n(.*?)\n?"
            r"<!-- /bench/readme.py -->")


def readme_block(name: str, text: str | None = None) -> str | None:
    """The README's block ``name`` (None if it has none)."""
    found = re.search(_pattern(name), text or README.read_text(), flags=re.S)
    return found.group(1) if found else None


def write_readme(blocks: dict[str, str]) -> None:
    text = README.read_text()
    for name, block in blocks.items():
        if readme_block(name, text) is None:
            raise SystemExit(f"README.md has no block '{name}'")
        text = re.sub(_pattern(name), lambda _, n=name, b=block: marked(n, b), text,
                      flags=re.S)
    README.write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--write", action="store_true", help="update README.md, docs/images")
    parser.add_argument("--keep", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    base = args.keep or Path(tempfile.mkdtemp(prefix="armrl-readme-"))
    cycles = manifest_cycles()
    run_dirs = {}
    for seed in args.seeds:
        run_dirs[seed], seconds = run_quickstart(seed, base / f"seed{seed}")
        print(f"seed {seed}: {seconds:.1f} s wall time (24 stages)", flush=True)
    blocks = {"seeds": seeds_block(run_dirs, cycles)}
    if 0 in run_dirs:
        blocks = {"seed 0": seed_block(run_dirs[0], cycles), **blocks}
    for name, block in blocks.items():
        print(f"\n{marked(name, block)}")
    if args.write:
        write_readme(blocks)
        if 0 in run_dirs:
            report = run_dirs[0] / "report"
            make_report(run_dirs[0], report)
            for picture in PICTURES:
                name = f"{SHOWN}_{picture}.png"
                shutil.copyfile(report / name, IMAGES / name)
        print("\nwrote README.md" + (" and docs/images" if 0 in run_dirs else ""))
    if args.keep is None:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
