"""Chapter 7 (thesis §7.3): the whole pipeline through ``armrl run``.

Runs configs/thesis/ch7_sequence.yaml (Fig. 7.1-7.3: after a similar, a medium
and a far source task) and configs/thesis/fig7_4_zero_start.yaml (Fig. 7.4:
from the zero state) into a scratch artifacts folder, then prints per target:
the model-augmented learners (Alg. 6.1) beside plain ones (20 each): mean
return over all cycles and the last 20 (with its standard error over
learners; one manifest seed), the median number of learning
episodes until the first success from the zero state, how often the learners
biased and the median reward score of their matchings (bias.parquet), whether
the source's kept policy solves the target used directly, and the wall time
of both learners.

Targets: similar source (Fig. 7.1) and zero state (Fig. 7.4), median episodes to the
first success at most 0.6x / 0.5x the plain learners' (thesis 13 vs 113); never worse
than no library: the far source (Fig. 7.3) within 5% of plain over cycles 1-100 and
over the last 20, the medium source (Fig. 7.2) no later to its first success and
within 5% over the last 20; the augmented learner at most 3x the plain one's wall time.

``--setting thesis`` runs the manifests as written (the thesis's one-hot grid, f_CDF
matching on the transition and reward lists, FQI's theta_M, no critic biasing);
``--setting default`` drops those pins (``basis``, ``score``, ``evidence``,
``theta_m``, ``bias_critic``, ``w_input``), so every stage runs on armrl's defaults:
tile basis, Gaussian score, demonstration evidence, the stored policy and its critic,
w_input 0.003 (docs/design.md §10.7, §10.8, §11.2, §11.4).  ``--seeds``
runs each manifest once per seed and prints each seed's row and the mean (+- sd over
seeds) of the per-seed figures; first successes are pooled over all learners.

    python bench/ch7.py [--seeds 0 1 2] [--setting thesis|default] [--jobs 2] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from armrl.envs import make_env
from armrl.io.tables import read_table
from armrl.pipeline import run
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.policies import load_policy
from armrl.rl.rollout import evaluate

REPO = Path(__file__).resolve().parents[1]
PINS = ("basis", "score", "evidence", "theta_m", "bias_critic", "w_input")  # thesis settings
PAIRS = {"Fig. 7.1 similar": ("src1_g0.0792", "tgt1_g0.0726"),
         "Fig. 7.2 medium": ("src2_g0.0528", "tgt2_g0.0726"),
         "Fig. 7.3 far": ("src3_g0.1017", "tgt3_g0.0528")}


def first_successes(curve: Path) -> np.ndarray:
    """Learning episodes until each learner's first success from the zero state (inf: never)."""
    cols, _ = read_table(curve, required=("learner", "cycle", "zero_success"))
    out = []
    for learner in np.unique(cols["learner"]):
        rows = cols["learner"] == learner
        hits = cols["cycle"][rows][cols["zero_success"][rows].astype(bool)]
        out.append(hits.min() + 1 if hits.size else np.inf)
    return np.array(out, dtype=float)


def curve_means(curve: Path) -> tuple[float, float]:
    """Mean return over cycles 1-100 and over the last 20 cycles (all learners)."""
    cols, _ = read_table(curve, required=("learner", "cycle", "mean_return"))
    last = cols["cycle"] >= cols["cycle"].max() - 19
    return (float(cols["mean_return"][cols["cycle"] < 100].mean()),
            float(cols["mean_return"][last].mean()))


def run_manifest(name: str, artifacts: Path, jobs: int, setting: str, seed: int) -> Path:
    doc = yaml.safe_load((REPO / "configs" / "thesis" / name).read_text())
    doc["artifacts"], doc["seed"] = str(artifacts), seed
    if setting == "default":  # the thesis's settings are named per stage; defaults are not
        for stage in doc["stages"]:
            for pin in PINS:
                (stage.get("params") or {}).pop(pin, None)
    path = artifacts / name
    artifacts.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc))
    report = run(path, jobs=jobs)
    if report.exit_code:
        raise SystemExit(f"{name}: failed {report.failed}")
    return artifacts / doc["run"]


def compare(run_dir: Path, source: str, target: str, params: dict) -> dict:
    aug, plain = run_dir / target / "augmented", run_dir / target / "plain"
    env = make_env("arm", **params)
    policy = load_policy(run_dir / source / "source" / "policy_best.joblib")
    reuse = evaluate(env, policy.act, 200, np.random.default_rng(0)).summary()
    bias, _ = read_table(aug / "bias.parquet")
    wall = [sum(json.loads((d / "timings.json").read_text())[k] for k in ("learn_s", "eval_s"))
            for d in (aug, plain)]
    return {"aug": curve_means(aug / "curve.parquet"),
            "plain": curve_means(plain / "curve.parquet"),
            "first_aug": first_successes(aug / "curve.parquet"),
            "first_plain": first_successes(plain / "curve.parquet"),
            "biased": float(np.mean(bias["biasing"])) if len(bias["biasing"]) else 0.0,
            "reuse": reuse["success_rate"], "wall": wall}


def one_seed(base: Path, jobs: int, setting: str, seed: int) -> dict[str, dict]:
    seq = run_manifest("ch7_sequence.yaml", base / f"seed{seed}", jobs, setting, seed)
    zero = run_manifest("fig7_4_zero_start.yaml", base / f"seed{seed}", jobs, setting, seed)
    rows = {label: compare(seq, s, t, {"resistance": 3.0, "goal": float(t.split("_g")[1])})
            for label, (s, t) in PAIRS.items()}
    rows["Fig. 7.4 zero state"] = compare(zero, "src_g0.1081", "tgt_g0.1017",
                                          {"resistance": 0.0, "goal": 0.1017, "start": "zero"})
    return rows


def first_ratio(aug: np.ndarray, plain: np.ndarray) -> float:
    """Median episodes to the first success, library over plain.  Never reaching the goal
    counts as infinitely many episodes: if only the plain learners never do, the ratio is
    0; if neither does, it is undefined (NaN, not met)."""
    a, p = np.median(aug), np.median(plain)
    if np.isfinite(p):
        return float(a / p)
    return 0.0 if np.isfinite(a) else float("nan")


def within(aug: float, plain: float, share: float) -> bool:
    """``aug`` no worse than ``plain`` by more than ``share`` of it (returns are < 0)."""
    return aug >= plain - share * abs(plain)


def verdicts(label: str, r: dict) -> list[str]:
    """The targets of one experiment, pooled over seeds."""
    aug, plain = np.mean(r["aug"], axis=0), np.mean(r["plain"], axis=0)
    ratio = first_ratio(np.concatenate(r["first_aug"]), np.concatenate(r["first_plain"]))
    out = []
    if "far" in label:
        ok = within(aug[0], plain[0], 0.05) and within(aug[1], plain[1], 0.05)
        out.append(f"cycles 1-100 and last 20 within 5% of plain: {_met(ok)}")
    elif "medium" in label:
        ok = ratio <= 1.0 and within(aug[1], plain[1], 0.05)
        out.append(f"first success no later (ratio {ratio:.2f}) and last 20 within 5%: "
                   f"{_met(ok)}")
    else:
        bound = 0.5 if "7.4" in label else 0.6
        out.append(f"first success ratio {ratio:.2f} (target <= {bound}): "
                   f"{_met(ratio <= bound)}")
    wall = np.mean(r["wall"], axis=0)
    out.append(f"wall time ratio {wall[0] / wall[1]:.2f} (target <= 3): "
               f"{_met(wall[0] <= 3 * wall[1])}")
    return [f"{label}: {v}" for v in out]


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--keep", default=None, help="artifacts folder to keep (default tmp)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--setting", choices=("thesis", "default"), default="default",
                        help="the manifests as written (the thesis's settings) or armrl's "
                             "defaults")
    args = parser.parse_args()
    t0 = time.perf_counter()
    per_seed = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            per_seed[seed] = one_seed(Path(args.keep or tmp), args.jobs, args.setting, seed)
    print(f"Chapter 7 ({args.setting} setting): 20 augmented (library) vs 20 plain learners "
          f"per target and seed, CT-CSIRL rewards, through armrl run; seeds {args.seeds}")
    print(f"{'experiment':22s} {'seed':>4s} {'reuse':>6s} {'biased':>7s} "
          f"{'cycles 1-100 aug/plain':>23s} {'last 20 aug/plain':>18s} "
          f"{'1st success aug/plain':>22s} {'wall aug/plain':>15s}")
    pooled: dict[str, dict] = {}
    for seed, rows in per_seed.items():
        for label, r in rows.items():
            print(f"{label:22s} {seed:4d} {r['reuse']:6.0%} {r['biased']:6.0%} "
                  f"{r['aug'][0]:10.1f}/{r['plain'][0]:<10.1f} "
                  f"{r['aug'][1]:8.1f}/{r['plain'][1]:<8.1f} "
                  f"{np.median(r['first_aug']):10.0f}/{np.median(r['first_plain']):<10.0f} "
                  f"{r['wall'][0]:6.1f}/{r['wall'][1]:5.1f}s")
            for key in ("aug", "plain", "first_aug", "first_plain", "wall"):
                pooled.setdefault(label, {}).setdefault(key, []).append(r[key])
    print("\nmean over seeds (+- sd over seeds); first success: median over all learners")
    lines = []
    for label, r in pooled.items():
        aug, plain = np.array(r["aug"]), np.array(r["plain"])
        sd = (lambda x: x.std(axis=0, ddof=1)) if len(aug) > 1 else (lambda x: np.zeros(x.shape[1]))
        print(f"{label:22s} cycles 1-100 {aug[:, 0].mean():7.1f} +- {sd(aug)[0]:4.1f} / "
              f"{plain[:, 0].mean():7.1f} +- {sd(plain)[0]:4.1f}   last 20 "
              f"{aug[:, 1].mean():7.1f} +- {sd(aug)[1]:4.1f} / {plain[:, 1].mean():7.1f} +- "
              f"{sd(plain)[1]:4.1f}   1st success "
              f"{np.median(np.concatenate(r['first_aug'])):.0f} / "
              f"{np.median(np.concatenate(r['first_plain'])):.0f}")
        lines += verdicts(label, r)
    print("\n".join(lines))
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
