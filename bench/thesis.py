"""The whole thesis reproduction in one command: every table and figure script at its protocol.

Runs, one after the other, the bench scripts of Fig. 4.1, Fig. 4.2, Tables 5.1 / 5.2,
Tables 6.1-6.4, Fig. 6.1 and Fig. 7.1-7.4 (the last in the thesis's setting and on
armrl's defaults), each with the arguments of :data:`RUNS` (the script's own defaults
are its protocol; the exceptions are said there), in subprocesses.  Writes into
``--out``: each script's output (``<name>.txt``, its stderr in ``<name>.err``), the
report pictures of the Chapter 7 runs (``armrl report`` of each kept run), and
``thesis.md``: one table with, per result, what the thesis reports, armrl's targets and
figures (every line the script printed with "met" / "NOT met", verbatim), the wall time
and the exit status; ``runs.json`` keeps the statuses and times, from which
``--summary-only`` writes ``thesis.md`` again.  Target: the whole under 60 minutes on 2
cores.  ``--out`` must be new or empty: a kept Chapter 7 run would otherwise be reused
by ``armrl run``, and its time would mean nothing.

    python bench/thesis.py --out DIR [--only fig4_1 ch7_default] [--dry-run] [--summary-only]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

BENCH = Path(__file__).resolve().parent
TARGET_MINUTES = 60
_VERDICT = re.compile(r"\b(not met|met)\b", re.IGNORECASE)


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
    Run("fig4_1", "Fig. 4.1 (thesis setting)", "fig4_1.py", ("--absorbing", "zero"),
        "T-CSIRL learners quickly approach the maximum 200; D-CSIRL improves slightly, "
        "significantly worse (plots only)"),
    Run("fig4_1_default", "Fig. 4.1 (armrl's defaults)", "fig4_1.py", ("--bases", "default"),
        "as above (armrl maps the learned rewards onto [0, 1], the fall the worst step: "
        "D-CSIRL far better, T-CSIRL 170.8 at mass 2.0 in docs/irl.md's run)"),
    Run("fig4_2", "Fig. 4.2 / 4.3", "fig4_2.py", (),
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
"""The reproduction.  Beyond the scripts' defaults: Table 5.1 / 5.2 without Ernst's FQI
and the ensemble (the thesis has neither; ``bench/table5.py`` runs them on its own,
10-20 min per arm set)."""


def command(run: Run, out: Path) -> list[str]:
    keep = ("--keep", str(out / run.name)) if run.keep else ()
    return [sys.executable, str(BENCH / run.script), *run.args, *keep]


def execute(run: Run, out: Path) -> tuple[int, float]:
    """Run one script, its output into ``out``; (exit status, seconds).  Interrupted or
    terminated, the script's whole process group is ended (its worker pools with it)."""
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
    """SIGTERM to the script's process group, then (after 30 s at most, or at once if
    its leader is gone) SIGKILL to whatever is left of it; signals to this process wait
    until it is done."""
    held = {signum: signal.signal(signum, signal.SIG_IGN)
            for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=30.0)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the workers a leader left behind
        proc.wait()
    finally:
        for signum, handler in held.items():
            signal.signal(signum, handler)


def _exit_on(signum, frame) -> None:
    raise SystemExit(128 + signum)  # through execute's handler: the script's group ends


def draw_reports(run: Run, out: Path) -> list[str]:
    """``armrl report`` of every run kept under ``out/<name>`` (each manifest the script
    wrote there names its run folder beside it); a line per folder, drawn or not."""
    said = []
    for manifest in sorted((out / run.name).rglob("*.yaml")):
        try:
            doc = yaml.safe_load(manifest.read_text())
        except (OSError, yaml.YAMLError) as exc:
            said.append(f"`{manifest.relative_to(out)}`: not read ({exc})")
            continue
        if not isinstance(doc, dict) or "run" not in doc:
            continue  # not a manifest
        folder = manifest.parent / str(doc["run"])
        done = subprocess.run([sys.executable, "-m", "armrl", "report", "-q", str(folder)],
                              capture_output=True, text=True)
        where = folder.relative_to(out)
        said.append(f"`{where}/report/index.html`" if done.returncode == 0 else
                    f"`{where}`: not drawn ({done.stderr.strip() or done.returncode})")
    return said


def verdicts(text: str) -> list[str]:
    """The lines of a script's output that state a target's outcome."""
    return [line.strip() for line in text.splitlines() if _VERDICT.search(line)]


def tally(lines: list[str]) -> tuple[int, int]:
    """(met, not met) over every verdict of every line (a line may state several)."""
    found = [v.lower() for line in lines for v in _VERDICT.findall(line)]
    return found.count("met"), found.count("not met")


def summary(rows: list[dict], out: Path) -> str:
    """``thesis.md``: the table, then each run's verdict lines and reports."""
    total = sum(r["seconds"] for r in rows)
    whole = {r["name"] for r in rows} == {r.name for r in RUNS}
    verdict = f"target < {TARGET_MINUTES} min: " + (
        ("met" if total < TARGET_MINUTES * 60 else "NOT met") if whole else
        "not judged, not every run is here")
    lines = ["# The thesis, reproduced by `bench/thesis.py`", "",
             f"Total wall time {total / 60:.1f} min ({verdict}).", "",
             "| result | the thesis | armrl: targets met / not met | wall | exit |",
             "|---|---|---|---|---|"]
    by_name = {r.name: r for r in RUNS}
    texts = {r["name"]: verdicts((out / f"{r['name']}.txt").read_text()) for r in rows}
    for row in rows:
        run = by_name[row["name"]]
        met, missed = tally(texts[run.name])
        lines.append(f"| {run.result} (`bench/{run.script}`) | {run.thesis} | {met} / {missed}"
                     f" ([below](#{run.name})) | {row['seconds'] / 60:.1f} min | "
                     f"{row['status']} |")
    for row in rows:
        run = by_name[row["name"]]
        lines += ["", f"<a id=\"{run.name}\"></a>", f"## {run.result}: "
                  f"`{' '.join(['bench/' + run.script, *run.args])}`", ""]
        lines += [f"    {s}" for s in texts[run.name]] or ["(no target printed: see the "
                                                             "output file)"]
        lines += ["", f"Output: `{run.name}.txt`" + (f"; exit status {row['status']}, stderr "
                                                       f"in `{run.name}.err`"
                                                       if row["status"] else "")]
        if row.get("reports"):
            lines.append("Reports: " + ", ".join(row["reports"]))
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the outputs")
    parser.add_argument("--only", nargs="+", choices=[r.name for r in RUNS], default=None)
    parser.add_argument("--dry-run", action="store_true", help="print the commands only")
    parser.add_argument("--summary-only", action="store_true",
                        help="write thesis.md again from --out's runs.json and outputs")
    args = parser.parse_args()
    runs = [r for r in RUNS if args.only is None or r.name in args.only]
    record = args.out / "runs.json"
    if args.dry_run:
        for run in runs:
            print(" ".join(command(run, args.out)))
        return
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"--out {args.out}: not a folder")
    if args.summary_only:
        if not record.is_file():
            parser.error(f"--summary-only: {record} not found (it reads a run's record)")
        rows = json.loads(record.read_text())
    else:
        if args.out.exists() and any(args.out.iterdir()):
            parser.error(f"--out {args.out}: not empty (a kept run would be reused, and "
                         "timed as nothing); give a new folder")
        args.out.mkdir(parents=True, exist_ok=True)
        for signum in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(signum, _exit_on)
        rows = []
        for run in runs:
            print(f"{run.result}: {' '.join(command(run, args.out))}", flush=True)
            status, seconds = execute(run, args.out)
            reports = draw_reports(run, args.out) if run.keep and status == 0 else []
            rows.append({"name": run.name, "status": status, "seconds": seconds,
                         "reports": reports})
            print(f"  {seconds / 60:.1f} min, exit {status}", flush=True)
            temporary = record.with_suffix(".tmp")  # after each run, whole: nothing lost
            temporary.write_text(json.dumps(rows, indent=1))
            os.replace(temporary, record)
    text = summary(rows, args.out)
    (args.out / "thesis.md").write_text(text)
    print(f"\nwrote {args.out / 'thesis.md'}\n")
    print(text.split("\n\n<a id=")[0])


if __name__ == "__main__":
    main()
