"""The whole thesis reproduction in one command: every table and figure script at its protocol.

Runs, one after the other, the bench scripts of Fig. 4.1, Fig. 4.2, Tables 5.1 / 5.2,
Tables 6.1-6.4, Fig. 6.1 and Fig. 7.1-7.4 (the last in the thesis's setting and on
armrl's defaults), each with the arguments of :data:`RUNS` (the script's own defaults
are its protocol; the exceptions are said there), in subprocesses.  Writes into
``--out``: each script's output (``<name>.txt``, its stderr in ``<name>.err``), the
report pictures of the Chapter 7 runs (``armrl report`` of each kept run), and
``thesis.md``: one table with, per result, what the thesis reports, armrl's targets and
figures (every line the script printed with "met" / "NOT met", verbatim), the wall time
and the exit status.  Target (issue 26): the whole under 60 minutes on 2 cores.

    python bench/thesis.py --out DIR [--only fig4_1 ch7_default] [--dry-run]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

BENCH = Path(__file__).resolve().parent
TARGET_MINUTES = 60
_VERDICT = re.compile(r"\b(NOT met|met)\b")


@dataclass(frozen=True)
class Run:
    """One bench script run of the reproduction."""

    name: str
    result: str
    """The thesis's table or figure."""
    script: str
    args: tuple[str, ...]
    thesis: str
    """What the thesis reports (its numbers where it prints them)."""
    keep: bool = False
    """Keep the run's artifacts (``--keep OUT/<name>``) and draw their reports."""


RUNS = (
    Run("fig4_1", "Fig. 4.1", "fig4_1.py", (),
        "T-CSIRL learners quickly approach the maximum 200; D-CSIRL improves slightly, "
        "significantly worse (plots only)"),
    Run("fig4_2", "Fig. 4.2 / 4.3", "fig4_2.py", ("--jobs", "2"),
        "arm learners on the CT-CSIRL reward learn to reach the goal and stop (plots only); "
        "from the zero state the first success after 139 episodes (Fig. 4.3)"),
    Run("table5", "Tables 5.1 / 5.2", "table5.py", ("--no-ernst", "--no-ensemble"),
        "arm rows 0-2: pi_tree -137.1 / -430.9 / -306.3, pi_tabular -495.0 / -418.2 / "
        "-267.8, random -394.9 / -486.0 / -493.4; cart-pole: pi_tree 180.0 / 61.4 / 137.3, "
        "pi_tabular 200.0 / 183.8 / 187.7, random 26.2-26.6"),
    Run("table6", "Tables 6.1-6.4", "table6.py", (),
        "diagonal best in every row for reward trees (0.1257 / 0.1482 / 0.2123), transition "
        "trees and 3-input linear-Gaussians; 2 inputs \"almost meaningless\""),
    Run("fig6_1", "Fig. 6.1", "fig6_1.py", (),
        "a near source learns much faster than no biasing; a medium one starts worse and "
        "catches up; a far one lags long, then reaches parity (plots only)"),
    Run("ch7_thesis", "Fig. 7.1-7.4 (thesis setting)", "ch7.py", ("--setting", "thesis"),
        "similar source: better than no prior knowledge after the first episode; less "
        "similar: behind, then equal; far: mostly rejected, recovers; zero state: first "
        "success after 13 episodes against 113 (Fig. 7.4)", keep=True),
    Run("ch7_default", "Fig. 7.1-7.4 (armrl's defaults)", "ch7.py", ("--setting", "default"),
        "as above", keep=True),
)
"""The reproduction.  Beyond the scripts' defaults: Fig. 4.2 on 2 jobs; Table 5.1 / 5.2
without Ernst's FQI and the ensemble (the thesis has neither; ``bench/table5.py`` runs
them on its own, 10-20 min per arm set)."""


def command(run: Run, out: Path) -> list[str]:
    keep = ("--keep", str(out / run.name)) if run.keep else ()
    return [sys.executable, str(BENCH / run.script), *run.args, *keep]


def execute(run: Run, out: Path) -> tuple[int, float]:
    """Run one script, its output into ``out``; (exit status, seconds).  Interrupted, the
    script's whole process group is ended (its worker pools with it)."""
    t0 = time.perf_counter()
    with open(out / f"{run.name}.txt", "w") as stdout, open(out / f"{run.name}.err", "w") as err:
        proc = subprocess.Popen(command(run, out), stdout=stdout, stderr=err,
                                start_new_session=True)
        try:
            status = proc.wait()
        except BaseException:
            _end_group(proc)
            raise
    return status, time.perf_counter() - t0


def _end_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def draw_reports(run: Run, out: Path) -> list[str]:
    """``armrl report`` of every run kept under ``out/<name>`` (the folders it accepts as
    runs); the folders drawn."""
    drawn = []
    for folder in sorted(p for p in (out / run.name).iterdir() if p.is_dir()):
        done = subprocess.run([sys.executable, "-m", "armrl", "report", "-q", str(folder)],
                              capture_output=True, text=True)
        if done.returncode == 0:
            drawn.append(str(folder.relative_to(out)))
    return drawn


def verdicts(text: str) -> list[str]:
    """The lines of a script's output that state a target's outcome."""
    return [line.strip() for line in text.splitlines() if _VERDICT.search(line)]


def summary(rows: list[tuple[Run, int, float, list[str], list[str]]]) -> str:
    """``thesis.md``: the table, then each run's verdict lines."""
    total = sum(r[2] for r in rows)
    lines = ["# The thesis, reproduced by `bench/thesis.py`", "",
             f"Total wall time {total / 60:.1f} min (target < {TARGET_MINUTES} min: "
             f"{'met' if total < TARGET_MINUTES * 60 else 'NOT met'}).", "",
             "| result | the thesis | armrl: targets met / not met | wall | exit |",
             "|---|---|---|---|---|"]
    for run, status, seconds, said, _ in rows:
        met = sum(1 for s in said if _VERDICT.search(s).group(1) == "met")
        lines.append(f"| {run.result} (`bench/{run.script}`) | {run.thesis} | {met} / "
                     f"{len(said) - met} ([below](#{run.name})) | {seconds / 60:.1f} min | "
                     f"{status} |")
    for run, status, _, said, drawn in rows:
        lines += ["", f"<a id=\"{run.name}\"></a>", f"## {run.result}: "
                  f"`{' '.join(['bench/' + run.script, *run.args])}`", ""]
        lines += [f"    {s}" for s in said] or ["(no target printed: see the output file)"]
        lines += ["", f"Output: `{run.name}.txt`" + (f"; exit status {status}, stderr in "
                                                       f"`{run.name}.err`" if status else "")]
        if drawn:
            lines.append("Reports: " + ", ".join(f"`{d}/report/index.html`" for d in drawn))
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the outputs")
    parser.add_argument("--only", nargs="+", choices=[r.name for r in RUNS], default=None)
    parser.add_argument("--dry-run", action="store_true", help="print the commands only")
    args = parser.parse_args()
    runs = [r for r in RUNS if args.only is None or r.name in args.only]
    if args.dry_run:
        for run in runs:
            print(" ".join(command(run, args.out)))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for run in runs:
        print(f"{run.result}: {' '.join(command(run, args.out))}", flush=True)
        status, seconds = execute(run, args.out)
        said = verdicts((args.out / f"{run.name}.txt").read_text())
        drawn = draw_reports(run, args.out) if run.keep and status == 0 else []
        rows.append((run, status, seconds, said, drawn))
        print(f"  {seconds / 60:.1f} min, exit {status}, {len(said)} targets stated", flush=True)
        (args.out / "thesis.md").write_text(summary(rows))  # after each run: nothing lost
    print(f"\nwrote {args.out / 'thesis.md'}")
    print(summary(rows).split("\n\n")[1])


if __name__ == "__main__":
    main()
