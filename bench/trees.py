"""Benchmark of the tree engine: fit times and ratios against named references.

Run by hand, not in CI:

    python bench/trees.py [--repeats 5] [--sizes 2000 5000 15000 50000]
                          [--linear-tree-python /tmp/lt-venv/bin/python]

Every comparison is a ratio against its reference measured in the same run, with
the absolute times; each time is the median of ``--repeats`` runs (fewer where
said).  Data: X uniform in [-1, 1]^3, y = sin(3 x0) + x1 x2 + 0.1 N(0, 1); test MSE
on 5000 fresh rows.

References: scikit-learn (DecisionTreeRegressor, ExtraTreesRegressor), installed
here; linear-tree 0.3.5 (LinearTreeRegressor) needs scikit-learn < 1.6, so it runs
in its own virtual environment through a subprocess.  Create it with

    python -m venv /tmp/lt-venv
    /tmp/lt-venv/bin/pip install linear-tree==0.3.5 scikit-learn==1.5.2

and give its python with ``--linear-tree-python`` or ``$LINEAR_TREE_PYTHON``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from armrl.pipeline.workers import stop_workers_on_signals
from armrl.trees import ForestParams, TreeParams, builder, fit_forest, fit_tree, q_max
from armrl.trees.criteria import SSE

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "trees"))
import tree_reference

LINEAR_TREE_SCRIPT = """
import json, sys, time
import numpy as np
from lineartree import LinearTreeRegressor
from sklearn.linear_model import LinearRegression
d = np.load(sys.argv[1]); repeats = int(sys.argv[2])
times = []
for _ in range(repeats):
    model = LinearTreeRegressor(LinearRegression(), max_depth=20, min_samples_leaf=30)
    t = time.perf_counter(); model.fit(d["X"], d["y"]); times.append(time.perf_counter() - t)
mse = float(np.mean((model.predict(d["Xt"]) - d["yt"]) ** 2))
print(json.dumps({"times": times, "mse": mse}))
"""

CONSTANT = TreeParams(criterion="sse", max_depth=30, min_samples_leaf=5)
LINEAR = TreeParams(criterion="r2", max_depth=20, min_samples_leaf=30)
LINEAR_SSE = TreeParams(criterion="linear_sse", max_depth=20, min_samples_leaf=30)
LINEAR_BINS = TreeParams(criterion="linear_sse", max_depth=20, min_samples_leaf=30,
                         thresholds="bins", max_candidates=23)  # linear-tree's 25 bins
LINGAUSS = TreeParams(criterion="log_cdf", max_depth=20, min_samples_leaf=5)
CLASS = TreeParams(criterion="gini", max_depth=20, min_samples_leaf=5)


def make_data(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    y = np.sin(3 * X[:, 0]) + X[:, 1] * X[:, 2] + 0.1 * rng.normal(size=n)
    return X, y


def median_time(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def mse(model, Xt, yt) -> float:
    return float(np.mean((model.predict(Xt) - yt) ** 2))


def row(label: str, ours: float, ref: float | None, ref_name: str, target: str, note: str = ""):
    ratio = "" if ref is None else f"{ours / ref:7.2f}"
    ref_s = "     n/a" if ref is None else f"{ref * 1e3:8.1f}"
    print(f"{label:40s} {ours * 1e3:9.1f} {ref_s} {ratio:>7s}  {ref_name:26s} {target:14s} {note}")


def header(title: str):
    print(f"\n## {title}")
    print(
        f"{'case':40s} {'ours ms':>9s} {'ref ms':>8s} {'ratio':>7s}  {'reference':26s} "
        f"{'target':14s} note"
    )


def fit_times(sizes, repeats, Xt, yt):
    header("fit time of each tree kind (ours only; MSE on the test rows)")
    for n in sizes:
        X, y = make_data(n)
        labels = np.digitize(y, [-0.5, 0.5])
        for name, params, target, r in (
            ("constant d30 leaf5", CONSTANT, y, repeats),
            ("linear r2 d20 leaf30", LINEAR, y, repeats),
            ("lin-Gauss log_cdf d20 leaf5", LINGAUSS, y, 1 if n > 15000 else max(1, repeats // 2)),
            ("class gini d20 leaf5", CLASS, labels, repeats),
        ):
            t, tree = median_time(lambda p=params, tg=target, X=X: fit_tree(X, tg, p), r)
            extra = "" if params.criterion == "gini" else f", test MSE {mse(tree, Xt, yt):.4f}"
            row(f"n={n} {name}", t, None, "-", "-", f"{tree.n_leaves} leaves{extra}")


def vs_sklearn_tree(sizes, repeats, Xt, yt):
    from sklearn.tree import DecisionTreeRegressor

    header("constant-leaf tree vs scikit-learn DecisionTreeRegressor (depth 30, min leaf 5)")
    for n in sizes:
        X, y = make_data(n)
        ref, sk = median_time(
            lambda X=X, y=y: DecisionTreeRegressor(max_depth=30, min_samples_leaf=5).fit(X, y),
            repeats,
        )
        sk_mse = seed_mse(lambda: DecisionTreeRegressor(max_depth=30, min_samples_leaf=5),
                          n, Xt, yt)
        for label, params in (
            ("binary", TreeParams(max_depth=30, min_samples_leaf=5, split="binary")),
            ("ternary", TreeParams(max_depth=30, min_samples_leaf=5)),
            ("binary hist", TreeParams(max_depth=30, min_samples_leaf=5, split="binary",
                                       split_search="hist")),
        ):
            ours, tree = median_time(lambda p=params, X=X, y=y: fit_tree(X, y, p), repeats)
            same = np.mean(np.abs(tree.predict(X) - sk.predict(X)) <= 1e-12)
            hist = params.split_search == "hist"
            target = ("<= 0.5" if hist else "<= 2.0 @15000") if n in (15000, 50000) else ""
            test = seed_mse(lambda p=params: Fitted(p), n, Xt, yt)
            row(
                f"n={n} {label}",
                ours,
                ref,
                "DecisionTreeRegressor",
                target,
                f"same prediction on {100 * same:.2f}% of rows; test MSE over data seeds "
                f"{SEEDS[0]}-{SEEDS[-1]} {test.mean():.5f} +- {test.std():.5f} (sklearn "
                f"{sk_mse.mean():.5f} +- {sk_mse.std():.5f}; {_better(test, sk_mse)})",
            )


SEEDS = range(5)
"""Data sets a tree's test MSE is averaged over (one set's figure varies by +-10%)."""


class Fitted:
    """``fit(X, y)`` -> the fitted armrl tree, as a scikit-learn estimator is called."""

    def __init__(self, params: TreeParams) -> None:
        self.params = params

    def fit(self, X, y):
        return fit_tree(X, y, self.params)


def seed_mse(make, n: int, Xt, yt) -> np.ndarray:
    """Test MSE of ``make().fit`` on :data:`SEEDS`' training sets of ``n`` rows."""
    return np.array([mse(make().fit(*make_data(n, seed)), Xt, yt) for seed in SEEDS])


def _better(ours: np.ndarray, ref: np.ndarray) -> str:
    return f"lower on {int(np.sum(ours < ref))} of {len(ref)} sets"


def vs_linear_tree(sizes, repeats, python: str | None, data_sets: int = 5):
    header(
        "linear-leaf tree (depth 20, min leaf 30) vs linear-tree LinearTreeRegressor "
        "(depth 20, min leaf 30, its default 25 bins)"
    )
    if not python or not Path(python).exists():
        print(
            "linear-tree reference skipped: no python for its venv (--linear-tree-python or "
            "$LINEAR_TREE_PYTHON); see this file's docstring to create it."
        )
        return
    print(f"(linear-tree 0.3.5 runs in its own venv with scikit-learn 1.5: {python}); times on "
          f"the first data set, test MSE as mean +- sd over {data_sets} data sets "
          "(train and test rows drawn afresh)")
    for n in sizes:
        r = max(1, repeats // 2) if n > 5000 else repeats
        sets = [(make_data(n, seed=10 + i), make_data(5000, seed=100 + i))
                for i in range(data_sets)]
        refs = [_linear_tree(python, X, y, Xt, yt, r if i == 0 else 1)
                for i, ((X, y), (Xt, yt)) in enumerate(sets)]
        if None in refs:
            continue
        ref = float(np.median(refs[0]["times"]))
        ref_mse = np.array([res["mse"] for res in refs])
        for params in (LINEAR, LINEAR_SSE, LINEAR_BINS):
            (X, y), _ = sets[0]
            ours, _ = median_time(lambda p=params, X=X, y=y: fit_tree(X, y, p), r)
            errs = np.array([mse(fit_tree(X, y, params), Xt, yt) for (X, y), (Xt, yt) in sets])
            worse = int(np.sum(errs > ref_mse))
            row(
                f"n={n} {_label(params)} (x{ref / ours:.0f} faster)",
                ours,
                ref,
                "LinearTreeRegressor",
                ">= 20x @5000" if n == 5000 else "",
                f"test MSE {errs.mean():.4f} +- {errs.std():.4f} vs {ref_mse.mean():.4f} +- "
                f"{ref_mse.std():.4f}, worse on {worse}/{data_sets} sets (target: no worse)",
            )


def _label(params: TreeParams) -> str:
    bins = f", {params.max_candidates} bins" if params.thresholds == "bins" else ""
    return f"{params.criterion}{bins}"


def _linear_tree(python: str, X, y, Xt, yt, repeats: int) -> dict | None:
    """linear-tree's fit times and test MSE, from its own venv."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "d.npz")
        np.savez(path, X=X, y=y, Xt=Xt, yt=yt)
        done = subprocess.run([python, "-c", LINEAR_TREE_SCRIPT, path, str(repeats)],
                              capture_output=True, text=True, check=False)
    if done.returncode != 0:
        print(f"n={len(X)}: linear-tree failed: {done.stderr.strip().splitlines()[-1:]}")
        return None
    return json.loads(done.stdout)


def vs_naive(repeats):
    header("root split search at n=5000: naive O(n^2) lstsq reference vs ours")
    X, y = make_data(5000)
    for criterion in ("r2", "sse"):
        t0 = time.perf_counter()
        naive = tree_reference.best_split(X, y[:, None], criterion, min_leaf=1, ternary=False)
        ref = time.perf_counter() - t0  # one run: it takes long
        params = TreeParams(criterion=criterion, max_depth=1, split="binary", thresholds="exact")
        ours, tree = median_time(lambda p=params: fit_tree(X, y, p), repeats)
        same = (int(tree.feature[0]), float(tree.threshold[0])) == (naive[0], naive[2])
        row(
            f"{criterion} root split",
            ours,
            ref,
            "naive reference (1 run)",
            ">= 100x",
            f"x{ref / ours:.0f}; same split: {same}",
        )


def vs_extra_trees(repeats):
    from sklearn.ensemble import ExtraTreesRegressor

    header("forest of 50 random-splitter constant trees vs ExtraTreesRegressor(50), n=15000")
    X, y = make_data(15000)
    params = ForestParams(n_estimators=50)  # full depth, min leaf 1, all features, as sklearn
    r = max(1, repeats // 2)
    for jobs in (1, 2):
        ref, _ = median_time(
            lambda j=jobs: ExtraTreesRegressor(n_estimators=50, n_jobs=j, random_state=0).fit(X, y),
            r,
        )
        fit_forest(X, y, ForestParams(n_estimators=2), n_jobs=jobs)  # start the workers
        ours, _ = median_time(lambda j=jobs: fit_forest(X, y, params, seed=0, n_jobs=j), r)
        row(f"n_jobs={jobs}", ours, ref, "ExtraTreesRegressor", "<= 2.0")
    compiled, _ = median_time(lambda: fit_tree(X, y, params.tree, rng=0), repeats)
    numpy_path, _ = median_time(lambda: builder._grow(
        X, SSE(X, y[:, None], params.tree), params.tree, np.random.default_rng(0)), repeats)
    row("one tree, compiled kernels", compiled, numpy_path, "the numpy builder, same tree",
        ">= 3x (numba)", f"{numpy_path / compiled:.1f}x faster")


def forest_q_max(repeats):
    from sklearn.ensemble import ExtraTreesRegressor

    header("Q-MAX over a forest of 50 extra-trees (depth 30, min leaf 5), 15000 states")
    X, y = make_data(15000)
    roles = ("state", "state", "action")
    tree = TreeParams(splitter="random", split="binary", max_depth=30, min_samples_leaf=5)
    forest = fit_forest(X, y, ForestParams(50, tree), roles=roles, seed=0)
    S, bounds = X[:, :2], [(-1.0, 1.0)]
    grid = np.linspace(-1, 1, 11)
    X11 = np.column_stack([np.repeat(S, 11, axis=0), np.tile(grid, len(S))])
    et = ExtraTreesRegressor(50, min_samples_leaf=5, random_state=0).fit(X, y)
    q_max(forest, S[:10], bounds)  # compile
    for jobs in (1, 2):
        et.set_params(n_jobs=jobs)
        ernst, _ = median_time(lambda: et.predict(X11).reshape(-1, 11).max(axis=1), repeats)
        ours, q = median_time(lambda: q_max(forest, S, bounds, n_jobs=jobs),  # noqa: B023
                              max(1, repeats // 2))
        ours11, q11 = median_time(lambda: forest.predict(X11, jobs).reshape(-1, 11)  # noqa: B023
                                  .max(axis=1), repeats)
        ref = f"Ernst: sklearn max of 11, {jobs} job{'s' if jobs > 1 else ''}"
        row(f"exact q_max (merged boxes), {jobs} job(s)", ours, ernst, ref, "<= 1.0",
            f"exact minus 11-action max of the same forest: {np.mean(q - q11):.4f} on average")
        row(f"our forest, max over 11 actions, {jobs} job(s)", ours11, ernst, ref, "<= 0.5")


def lingauss_exact(repeats):
    header("linear-Gaussian tree (log_cdf, depth 20, min leaf 5) on 5000 rows")
    X, y = make_data(5000)
    for leaf in (5, 1):
        def fit(leaf=leaf, **kw):
            return fit_tree(X, y, TreeParams(criterion="log_cdf", max_depth=20,
                                             min_samples_leaf=leaf, **kw))
        ours_t, ours = median_time(fit, max(1, repeats // 2))
        full_t, full = median_time(lambda: fit(screen=0), 1)
        exact = fit(thresholds="exact", screen=0)
        ll = [t.log_prob(X, y).sum() for t in (ours, full, exact)]
        gap = f"{100 * abs(ll[0] - ll[2]) / abs(ll[2]):.2f}%" if abs(ll[2]) > 1 else "n/a (~0)"
        row(
            f"min leaf {leaf}: 255 candidates, screen 64",
            ours_t,
            full_t,
            "screen 0 (1 run)",
            "<= 2 s" if leaf == 5 else "",
            f"train loglik {ll[0]:.1f}, screen 0 {ll[1]:.1f}, every threshold {ll[2]:.1f} "
            f"(gap {gap}, target <= 1%)",
        )


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=[2000, 5000, 15000, 50000])
    parser.add_argument("--linear-tree-python", default=os.environ.get("LINEAR_TREE_PYTHON"))
    parser.add_argument("--only", nargs="+", choices=sorted(SECTIONS), default=sorted(SECTIONS),
                        help="sections to run (default all)")
    args = parser.parse_args()
    Xt, yt = make_data(5000, seed=1)
    print(f"armrl tree benchmark: d = 3, medians of {args.repeats} runs unless said")
    small = [n for n in args.sizes if n <= 5000]
    calls = {
        "fit": lambda: fit_times(args.sizes, args.repeats, Xt, yt),
        "sklearn": lambda: vs_sklearn_tree(args.sizes, args.repeats, Xt, yt),
        "linear-tree": lambda: vs_linear_tree(small, args.repeats, args.linear_tree_python),
        "naive": lambda: vs_naive(args.repeats),
        "extra-trees": lambda: vs_extra_trees(args.repeats),
        "q-max": lambda: forest_q_max(args.repeats),
        "lingauss": lambda: lingauss_exact(args.repeats),
    }
    for name in SECTIONS:
        if name in args.only:
            calls[name]()


SECTIONS = ("fit", "sklearn", "linear-tree", "naive", "extra-trees", "q-max", "lingauss")


if __name__ == "__main__":
    main()
