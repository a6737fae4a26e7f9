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
goal (resistance 0 and 3) into ``<out>/preprocess_trials.png``.  With ``--reach``
the same figures follow for the reach task's collections in space and in the plane
(``REACH_GOALS`` x resistances 0 and 3 x 10 trials), worst axis first.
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
from armrl.stages.synth_logs import (
    REACH_GOALS,
    SynthLogsParams,
    read_truth,
    synth_logs,
    truth_path,
)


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
    """Round trip against the ground truth per resistance, on each of the task's axes
    (x: the arm; x, y[, z]: the reach task), and the replay in its simulator."""
    d = len(tr.state_names) // 2
    axes = "xyz"[:d]
    forces = ["f"] + [f"f{a}" for a in axes[1:]]  # the ground truth's force columns
    print(f"\nacceptance figures on the whole collection ({tr.domain}, axes {axes})")
    pooled: dict[float, dict[str, list]] = {}
    replay = []
    for ep, summary in enumerate(report.trials):
        m = tr.episode == ep
        truth = read_truth(truth_path(raw / summary.file))
        rows = np.rint(tr.extra["t"][m] * 1000).astype(int)
        p = pooled.setdefault(summary.resistance, {"x": [], "v": [], "f": [], "ft": []})
        p["x"].append(tr.s[m, :d] - np.column_stack([truth[a][rows] for a in axes]))
        p["v"].append(tr.s[m, d:] - np.column_stack([truth[a + "dot"][rows] for a in axes]))
        p["f"].append(tr.a[m] - np.column_stack([truth[f][rows] for f in forces]))
        p["ft"].append(np.column_stack([truth[f][rows] for f in forces]))
        env = make_env(tr.domain, resistance=summary.resistance, goal=summary.goal,
                       start="zero")
        obs, _ = env.reset(options={"state": tr.s[m][0]})
        for a in tr.a[m][:50]:
            obs, *_ = env.step(a)
        replay.append(np.abs(obs[:d] - tr.s2[m][49, :d]).max())
    print(f"{'resistance':>10} {'pos RMS mm':>10} {'vel RMS mm/s':>12} {'f RMS / range':>13}"
          "   (worst axis; targets 1 mm (0.5 mm in 2-D / 3-D), 5 mm/s, 10 %)")
    for k in sorted(pooled):
        p = {name: np.concatenate(v) for name, v in pooled[k].items()}
        rms = {name: np.sqrt(np.mean(p[name] ** 2, axis=0)) for name in ("x", "v", "f")}
        span = p["ft"].max(axis=0) - p["ft"].min(axis=0)
        print(f"{k:10g} {rms['x'].max() * 1e3:10.3f} {rms['v'].max() * 1e3:12.3f} "
              f"{100 * (rms['f'] / span).max():12.2f}%")
    replay = np.array(replay)
    print(f"replay in the {tr.domain} simulator, largest |position error| after 50 steps: "
          f"median {np.median(replay) * 1e3:.2f} mm, max {replay.max() * 1e3:.2f} mm "
          "(target < 2 mm)")
    print(f"max |f| {np.abs(tr.a).max():.3f} N per axis (bound 1), max |velocity| "
          f"{np.abs(tr.s[:, d:]).max():.3f} m/s per axis (bound 0.5)")
    steps = np.array([s.steps for s in report.trials])
    pct = np.percentile(steps, [0, 10, 50, 90, 100])
    print(f"steps per trial: min {pct[0]:.0f}, 10% {pct[1]:.0f}, median {pct[2]:.0f}, "
          f"90% {pct[3]:.0f}, max {pct[4]:.0f}; "
          f"{100 * np.mean((steps >= 150) & (steps <= 300)):.0f}% in 150-300")


def reach_collections(seed: int, trials: int) -> None:
    """The reach protocol's collections (REACH_GOALS in space and their first two
    coordinates in the plane, resistances 0 and 3): preprocess time and figures."""
    for d in (3, 2):
        goals = [g[:d] for g in REACH_GOALS]
        params = SynthLogsParams(goals=tuple(g[0] for g in goals),
                                 goal_y=tuple(g[1] for g in goals),
                                 goal_z=tuple(g[2] for g in goals) if d == 3 else (),
                                 resistances=(0.0, 3.0), trials=trials)
        with tempfile.TemporaryDirectory() as tmp:
            raw = Path(tmp) / f"RAW{d}D"
            t0 = time.perf_counter()
            synth_logs(raw, params, seed)
            t_synth = time.perf_counter() - t0
            t_read, _ = median_time(lambda raw=raw: read_only(raw), 3)
            t_pre, (tr, report) = median_time(lambda raw=raw: preprocess(raw), 3)
            print(f"\n== reach in {d}-D: {len(report.trials)} trials (5 goal points x "
                  f"resistances 0, 3 x {trials}), synth_logs {t_synth:.2f} s, preprocess "
                  f"{t_pre:.3f} s (median of 3; x{t_pre / t_read:.2f} the reference, a "
                  f"pyarrow read of every trial file: {t_read:.3f} s) -> {len(tr)} "
                  "transitions")
            print(report.render().split("\n", 1)[1].split("\nskipped", 1)[0])
            acceptance(raw, tr, report)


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
    parser.add_argument("--reach", action="store_true",
                        help="also the reach task's 3-D and 2-D collections, after the 1-D")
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
    if args.reach:
        reach_collections(args.seed, trials=10)


if __name__ == "__main__":
    main()
