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

Targets: similar source, median episodes to first success at most
half the plain learners' (thesis 13 vs 113), at most 0.6x for a source that
does not itself solve the target; far source, final performance within 10% of
plain; the augmented learner at most 3x the plain one's wall time.

``--basis default`` drops the manifests' ``basis: tabular`` (the thesis's one-hot
grid) so that every learner uses the arm's default basis (docs/learner.md); run the
bench once per basis to print both.

    python bench/ch7.py [--jobs 2] [--keep DIR] [--basis tabular|default]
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
from armrl.rl.policies import load_policy
from armrl.rl.rollout import evaluate

REPO = Path(__file__).resolve().parents[1]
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


def curve_means(curve: Path) -> tuple[float, float, float]:
    """Mean return over all cycles, over the last 20, and the standard error of the
    latter over learners."""
    cols, _ = read_table(curve, required=("learner", "cycle", "mean_return"))
    last = cols["cycle"] >= cols["cycle"].max() - 19
    per = np.array([cols["mean_return"][last & (cols["learner"] == i)].mean()
                    for i in np.unique(cols["learner"])])
    return (float(cols["mean_return"].mean()), float(per.mean()),
            float(per.std(ddof=1) / np.sqrt(per.size)))


def run_manifest(name: str, artifacts: Path, jobs: int, basis: str) -> Path:
    doc = yaml.safe_load((REPO / "configs" / "thesis" / name).read_text())
    doc["artifacts"] = str(artifacts)
    if basis == "default":  # the thesis's grid is named per stage; the default is not
        for stage in doc["stages"]:
            (stage.get("params") or {}).pop("basis", None)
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
    wall = [json.loads((d / "stage.json").read_text())["summary"]["wall_time_s"]
            for d in (aug, plain)]
    return {"aug": curve_means(aug / "curve.parquet"),
            "plain": curve_means(plain / "curve.parquet"),
            "first_aug": np.median(first_successes(aug / "curve.parquet")),
            "first_plain": np.median(first_successes(plain / "curve.parquet")),
            "biased": float(np.mean(bias["biasing"])) if len(bias["biasing"]) else 0.0,
            "reward_score": float(np.nanmedian(bias["reward_score"]))
            if np.isfinite(bias["reward_score"]).any() else float("nan"),
            "reuse": reuse, "wall": wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--keep", default=None, help="artifacts folder to keep (default tmp)")
    parser.add_argument("--basis", choices=("tabular", "default"), default="tabular",
                        help="the learners' basis: the thesis's grid or the arm's default")
    args = parser.parse_args()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(args.keep or tmp)
        seq = run_manifest("ch7_sequence.yaml", base, args.jobs, args.basis)
        zero = run_manifest("fig7_4_zero_start.yaml", base, args.jobs, args.basis)
        rows = {label: compare(seq, s, t, {"resistance": 3.0,
                                           "goal": float(t.split("_g")[1])})
                for label, (s, t) in PAIRS.items()}
        rows["Fig. 7.4 zero state"] = compare(zero, "src_g0.1081", "tgt_g0.1017",
                                              {"resistance": 0.0, "goal": 0.1017,
                                               "start": "zero"})
    print(f"Chapter 7: 20 augmented (library) vs 20 plain learners per target, CT-CSIRL "
          f"rewards, through armrl run; {args.basis} basis")
    print(f"{'experiment':22s} {'source reuse':>14s} {'biased':>7s} {'r-score':>8s} "
          f"{'mean aug/plain':>16s} {'last 20 aug/plain (+-se)':>26s} "
          f"{'1st success aug/plain':>22s} {'wall aug/plain':>15s}")
    verdicts = []
    for label, r in rows.items():
        print(f"{label:22s} {r['reuse']['mean_return']:7.1f}/{r['reuse']['success_rate']:4.0%} "
              f"{r['biased']:6.0%} {r['reward_score']:8.2f} "
              f"{r['aug'][0]:7.1f}/{r['plain'][0]:7.1f} "
              f"{r['aug'][1]:6.1f}+-{r['aug'][2]:4.1f}/{r['plain'][1]:6.1f}+-{r['plain'][2]:4.1f} "
              f"{r['first_aug']:10.0f}/{r['first_plain']:<10.0f} "
              f"{r['wall'][0]:6.1f}/{r['wall'][1]:5.1f}s")
        solves = r["reuse"]["success_rate"] >= 0.9
        # never reaching the goal counts as infinitely many episodes: if only the plain
        # learners never do, the ratio is 0; if neither does, it is undefined (not met)
        with np.errstate(invalid="ignore"):
            ratio = (r["first_aug"] / r["first_plain"] if np.isfinite(r["first_plain"])
                     else (0.0 if np.isfinite(r["first_aug"]) else np.nan))
        if "far" in label:
            ok = r["aug"][1] >= r["plain"][1] - 0.10 * abs(r["plain"][1])
            verdicts.append(f"{label}: last 20 within 10% of plain: {'met' if ok else 'NOT met'}")
        else:
            bound = 0.5 if solves else 0.6
            ok = ratio <= bound
            verdicts.append(f"{label}: first success ratio {ratio:.2f} (target <= {bound}, "
                            f"source {'solves' if solves else 'does not solve'} the target): "
                            f"{'met' if ok else 'NOT met'}")
        fast = r["wall"][0] <= 3 * r["wall"][1]
        verdicts.append(f"{label}: wall time ratio {r['wall'][0] / r['wall'][1]:.2f} "
                        f"(target <= 3): {'met' if fast else 'NOT met'}")
    print("\n".join(verdicts))
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
