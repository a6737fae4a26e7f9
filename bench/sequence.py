"""A mixed task sequence (configs/sequence_mixed.yaml): does the library never hurt?

Runs the manifest once per seed through ``armrl run`` and prints, per task, the
library learners (Alg. 6.1 with the demonstration evidence, docs/design.md §10.8)
beside the plain ones (20 each): mean return over cycles 1-100 and over the last 20
cycles, per seed and as the mean over seeds (+- sd over seeds), and which evidence
accepted or rejected which source (from bias.parquet, as ``armrl report`` shows it).

Targets: on every task the library learners are never worse than the plain ones by
more than 5% over cycles 1-100 or the last 20 cycles, and at least 25% better over
cycles 1-100 on the tasks with a near predecessor (mean over seeds).

    python bench/sequence.py [--seeds 0 1 2] [--jobs 2] [--keep DIR]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from armrl.pipeline import run
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.report import curve_windows, evidence_lines

REPO = Path(__file__).resolve().parents[1]
MANIFEST = REPO / "configs" / "sequence_mixed.yaml"
NEAR = {"k3.0_g0.0726", "k3.0_g0.1081", "k0.0_g0.0580"}  # the manifest's table
FIRST = "k3.0_g0.0792"  # its library is empty


def run_seed(base: Path, seed: int, jobs: int) -> Path:
    doc = yaml.safe_load(MANIFEST.read_text())
    folder = base / f"seed{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    doc["artifacts"], doc["seed"] = str(folder), seed
    path = folder / MANIFEST.name
    path.write_text(yaml.safe_dump(doc))
    report = run(path, jobs=jobs)
    if report.exit_code:
        raise SystemExit(f"seed {seed}: failed {report.failed}")
    return folder / doc["run"]


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--keep", default=None, help="artifacts folder to keep (default tmp)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    tasks = [t["name"] for t in yaml.safe_load(MANIFEST.read_text())["tasks"]]
    table: dict[str, list] = {t: [] for t in tasks}
    evidence: dict[str, list[str]] = {t: [] for t in tasks}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            run_dir = run_seed(Path(args.keep or tmp), seed, args.jobs)
            for task in tasks:
                aug = curve_windows(run_dir / task / "learn" / "curve.parquet")
                plain = curve_windows(run_dir / task / "learn_plain" / "curve.parquet")
                table[task].append((*aug, *plain))
                evidence[task] += [f"seed {seed}: {line}" for line in
                                   evidence_lines("learn", run_dir / task / "learn" /
                                                  "bias.parquet")]
    print(f"Mixed sequence: 20 library vs 20 plain learners per task, seeds {args.seeds}; "
          "mean return (mean over seeds +- sd over seeds)")
    print(f"{'task':14s} {'predecessor':>11s} {'cycles 1-100 library / plain':>36s} "
          f"{'gain':>7s} {'last 20 library / plain':>34s} {'gain':>7s}")
    verdicts = []
    for task, rows in table.items():
        r = np.array(rows)
        mean = r.mean(axis=0)
        sd = r.std(axis=0, ddof=1) if len(r) > 1 else np.zeros(4)
        gains = [(mean[0] - mean[2]) / abs(mean[2]), (mean[1] - mean[3]) / abs(mean[3])]
        kind = "first" if task == FIRST else ("near" if task in NEAR else "none")
        print(f"{task:14s} {kind:>11s} {mean[0]:8.1f} +- {sd[0]:5.1f} / {mean[2]:8.1f} +- "
              f"{sd[2]:5.1f} {gains[0]:+7.1%} {mean[1]:8.1f} +- {sd[1]:5.1f} / {mean[3]:8.1f} "
              f"+- {sd[3]:5.1f} {gains[1]:+7.1%}")
        ok = min(gains) >= -0.05
        verdicts.append(f"{task}: never worse by more than 5%: {'met' if ok else 'NOT met'}")
        if kind == "near":
            verdicts.append(f"{task}: >= 25% better over cycles 1-100: "
                            f"{'met' if gains[0] >= 0.25 else 'NOT met'} ({gains[0]:+.1%})")
    print("\nevidence (bias.parquet), per task and seed:")
    for task, lines in evidence.items():
        print(f"  {task}:")
        print("\n".join(f"    {line}" for line in lines) or "    (no library)")
    print("\n" + "\n".join(verdicts))
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
