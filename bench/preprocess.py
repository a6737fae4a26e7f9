"""Preprocessing speed on the default synthetic collection, with its figures.

Run by hand, not in CI:

    python bench/preprocess.py [--out artifacts/bench] [--repeats 5] [--raw RAW/] [--seed 0]

Without ``--raw`` it first writes the default collection (5 goals x 5
resistances x 10 trials, ``armrl.stages.synth_logs``) into a temporary folder.
Timed, each the median of ``--repeats`` runs:

- **reference**: reading every trial file of the index with ``pyarrow.csv``
  (or ``pyarrow.parquet``) and nothing else: the floor any preprocessing pays;
- the validating reader alone (``armrl.io.rawlogs.read_raw_logs``);
- ``armrl.haptics.demonstrations.preprocess`` (read, validate, kinematics, smoothing,
  integration, downsampling, actions, Transitions).  Target: under 5 s.

It then prints the acceptance figures on the whole collection (round trip
against the ground truth per resistance, replay in the arm simulator, steps
per trial, peak velocities) and draws position and velocity of one trial per
goal (resistance 0 and 3) into ``<out>/preprocess_trials.png``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from armrl.envs import make_env
from armrl.haptics.demonstrations import preprocess
from armrl.io.rawlogs import read_index, read_raw_logs
from armrl.stages.synth_logs import SynthLogsParams, read_truth, synth_logs, truth_path


def median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def read_only(raw: Path) -> int:
    entries, _ = read_index(raw)
    rows = 0
    for e in entries:
        path = raw / e.file
        table = pacsv.read_csv(path) if path.suffix == ".csv" else pq.read_table(path)
        rows += table.num_rows
    return rows


def acceptance(raw: Path, tr, report) -> None:
    print("\nacceptance figures on the whole collection")
    pooled: dict[float, dict[str, list]] = {}
    replay = []
    for ep, summary in enumerate(report.trials):
        m = tr.episode == ep
        truth = read_truth(truth_path(raw / summary.file))
        rows = np.rint(tr.extra["t"][m] * 1000).astype(int)
        p = pooled.setdefault(summary.resistance, {"x": [], "v": [], "f": [], "ft": []})
        p["x"].append(tr.s[m, 0] - truth["x"][rows])
        p["v"].append(tr.s[m, 1] - truth["xdot"][rows])
        p["f"].append(tr.a[m, 0] - truth["f"][rows])
        p["ft"].append(truth["f"][rows])
        env = make_env("arm", resistance=summary.resistance, goal=summary.goal, start="zero")
        obs, _ = env.reset(options={"state": tr.s[m][0]})
        for a in tr.a[m][:50]:
            obs, *_ = env.step(a)
        replay.append(abs(obs[0] - tr.s2[m][49, 0]))
    print(f"{'resistance':>10} {'x RMS mm':>9} {'xdot RMS mm/s':>13} {'f RMS / range':>13}"
          "   (targets 1 mm, 5 mm/s, 10 %)")
    for k in sorted(pooled):
        p = {name: np.concatenate(v) for name, v in pooled[k].items()}
        rms = {name: float(np.sqrt(np.mean(p[name] ** 2))) for name in ("x", "v", "f")}
        print(f"{k:10g} {rms['x'] * 1e3:9.3f} {rms['v'] * 1e3:13.3f} "
              f"{100 * rms['f'] / (p['ft'].max() - p['ft'].min()):12.2f}%")
    replay = np.array(replay)
    print(f"replay in the arm simulator, |x error| after 50 steps: median "
          f"{np.median(replay) * 1e3:.2f} mm, max {replay.max() * 1e3:.2f} mm (target < 2 mm)")
    print(f"max |f| {np.abs(tr.a).max():.3f} N (bound 1), max |xdot| "
          f"{np.abs(tr.s[:, 1]).max():.3f} m/s (bound 0.5)")
    steps = np.array([s.steps for s in report.trials])
    pct = np.percentile(steps, [0, 10, 50, 90, 100])
    print(f"steps per trial: min {pct[0]:.0f}, 10% {pct[1]:.0f}, median {pct[2]:.0f}, "
          f"90% {pct[3]:.0f}, max {pct[4]:.0f}; "
          f"{100 * np.mean((steps >= 150) & (steps <= 300)):.0f}% in 150-300")


def draw(tr, report, out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for col, k in enumerate((0.0, 3.0)):
        seen = set()
        for ep, s in enumerate(report.trials):
            if s.resistance != k or s.goal in seen:
                continue
            seen.add(s.goal)
            m = tr.episode == ep
            t = np.arange(m.sum()) * 0.005
            line, = axes[0, col].plot(t, tr.s[m, 0] * 100, label=f"goal {s.goal:g} m")
            axes[0, col].axhline(s.goal * 100, color=line.get_color(), lw=0.5, ls=":")
            axes[1, col].plot(t, tr.s[m, 1], color=line.get_color())
        axes[0, col].set_title(f"resistance {k:g} N s/m (synthetic subject)")
        axes[0, col].set_ylabel("x (cm)")
        axes[1, col].set_ylabel("xdot (m/s)")
        axes[1, col].set_xlabel("time after the dropped 30 steps (s)")
        axes[0, col].legend(fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "preprocess_trials.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("artifacts/bench"))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--raw", type=Path, default=None, help="existing raw log folder")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        raw = args.raw
        if raw is None:
            raw = Path(tmp) / "RAW"
            t0 = time.perf_counter()
            summary = synth_logs(raw, SynthLogsParams(), args.seed)
            print(f"synth_logs (default collection, seed {args.seed}): "
                  f"{time.perf_counter() - t0:.2f} s; {summary.render()}")
        t_read, rows = median_time(lambda: read_only(raw), args.repeats)
        t_valid, logs = median_time(lambda: read_raw_logs(raw), args.repeats)
        t_pre, (tr, report) = median_time(lambda: preprocess(raw), args.repeats)
        print(f"\n{len(logs.trials)} trials, {rows} raw rows -> {len(tr)} transitions; "
              f"median of {args.repeats} runs")
        print(f"{'what':<44} {'seconds':>8} {'x reference':>12}")
        for name, t in (("reference: pyarrow read of every trial file", t_read),
                        ("read_raw_logs (read + validate)", t_valid),
                        ("preprocess (whole stage, target < 5 s)", t_pre)):
            print(f"{name:<44} {t:8.3f} {t / t_read:12.2f}")
        print(f"target < 5 s: {'met' if t_pre < 5 else 'NOT met'} ({t_pre:.3f} s)")
        print("\n" + report.render().split("\n", 1)[1].split("\nskipped", 1)[0])
        acceptance(raw, tr, report)
        print(f"\nfigure: {draw(tr, report, args.out)}")


if __name__ == "__main__":
    main()
