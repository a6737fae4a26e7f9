"""``armrl report RUN_DIR``: learning curves, trajectories and an HTML page (docs/design.md).

Reads what the stages of a run wrote (``<task>/<stage>/stage.json`` tells
each stage's kind): every ``curve.parquet`` becomes a learning curve (mean
and interquartile band over learners), every learner's ``trajectories.parquet``
a position / velocity plot against time beside the task's demonstrations
(the first stage of kind ``preprocess`` or ``expert``).  Time is the steps
times the environment's declared ``dt``; steps where it declares ``dt = None``.
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrl.errors import ArmrlError, InputDataError
from armrl.io.atomic import atomic_path, atomic_write_text, check_replaceable
from armrl.io.tables import read_table
from armrl.io.transitions import Transitions, read_transitions
from armrl.models.model import REJECT_SLACK
from armrl.pipeline.store import RUN_INDEX

DEMO_KINDS = ("preprocess", "expert")


@dataclass
class TaskRuns:
    """What one task's stages left that the report can draw."""

    task: str
    curves: dict[str, Path] = field(default_factory=dict)  # stage -> curve.parquet
    trajectories: dict[str, Path] = field(default_factory=dict)  # stage -> trajectories
    bias: dict[str, Path] = field(default_factory=dict)  # stage -> bias.parquet
    matching: Path | None = None  # matching.json of a models stage
    demos: Path | None = None
    library: set[str] = field(default_factory=set)  # learn stages given a model library


def scan_run(run_dir: Path) -> list[TaskRuns]:
    """The drawable outputs of every task of a run folder, tasks and stages in the
    manifest's order (its ``run.json``; name order for a folder without one)."""
    if not run_dir.is_dir():
        raise InputDataError(f"{run_dir}: run folder not found")
    order = _run_order(run_dir)
    tasks = []
    for task_dir in _ordered(run_dir, order.get("tasks", []), exclude="report"):
        runs = TaskRuns(task_dir.name)
        for stage_dir in _ordered(task_dir, order.get("stages", [])):
            try:
                record = json.loads((stage_dir / "stage.json").read_text())
            except (OSError, ValueError):
                continue
            outputs = {k: stage_dir / v["path"] for k, v in record.get("outputs", {}).items()}
            if "curve" in outputs:
                runs.curves[stage_dir.name] = outputs["curve"]
                if (record.get("inputs", {}).get("library") or {}).get("path"):
                    runs.library.add(stage_dir.name)
            if "trajectories" in outputs and "curve" in outputs:
                runs.trajectories[stage_dir.name] = outputs["trajectories"]
            if "bias" in outputs and _has_rows(outputs["bias"]):
                runs.bias[stage_dir.name] = outputs["bias"]
            if "matching" in outputs:
                runs.matching = outputs["matching"]
            if record.get("uses") in DEMO_KINDS and runs.demos is None:
                runs.demos = outputs.get("transitions")
        if runs.curves or runs.trajectories:
            tasks.append(runs)
    if not tasks:
        raise InputDataError(f"{run_dir}: no learning stage outputs to report")
    return tasks


def _run_order(run_dir: Path) -> dict[str, list[str]]:
    """The run folder's ``run.json`` (what the manifest runner records of its order)."""
    try:
        order = json.loads((run_dir / RUN_INDEX).read_text())
    except (OSError, ValueError):
        return {}
    return order if isinstance(order, dict) else {}


def _ordered(folder: Path, names: list, exclude: str = "") -> list[Path]:
    """The sub-folders of ``folder``: those in ``names`` in that order, then the others in
    name order."""
    rank = {name: i for i, name in enumerate(names) if isinstance(name, str)}
    found = [p for p in folder.iterdir() if p.is_dir() and p.name != exclude]
    return sorted(found, key=lambda p: (rank.get(p.name, len(rank)), p.name))


def make_report(run_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None
                ) -> list[Path]:
    """Draw every task's curves and trajectories as PNG and write ``index.html``;
    returns the files written (in ``RUN_DIR/report/`` by default)."""
    import matplotlib

    matplotlib.use("Agg")
    run_dir = Path(run_dir)
    out = Path(out_dir) if out_dir else run_dir / "report"
    tasks = list(scan_run(run_dir))  # a folder that is no run is refused before any write
    # a report folder is one holding index.html (every armrl report writes it): a user's
    # folder of other files is refused, not written into (docs/security.md)
    check_replaceable(out, "index.html", "an armrl report folder")
    out.mkdir(parents=True, exist_ok=True)
    written, sections = [], []
    for runs in tasks:
        pictures = []
        if runs.curves:
            pictures.append(_save(plot_curves(runs), out / f"{runs.task}_curves.png"))
        for stage, path in runs.trajectories.items():
            fig = plot_trajectories(path, runs.demos, f"{runs.task} / {stage}")
            pictures.append(_save(fig, out / f"{runs.task}_{stage}_trajectories.png"))
            fig = plot_paths(path, runs.demos, f"{runs.task} / {stage}")
            if fig is not None:  # a task in the plane or in space: the path itself
                pictures.append(_save(fig, out / f"{runs.task}_{stage}_paths.png"))
        for stage, path in runs.bias.items():
            pictures.append(_save(plot_biasing(path, f"{runs.task} / {stage}"),
                                  out / f"{runs.task}_{stage}_biasing.png"))
        written += pictures
        evidence = [line for stage, path in runs.bias.items()
                    for line in evidence_lines(stage, path)]
        sections.append((runs.task, [p.name for p in pictures],
                         _summaries(runs) + _comparisons(runs) + evidence
                         + _matching_lines(runs.matching)))
    page = out / "index.html"
    atomic_write_text(page, _html(run_dir.name, overview(tasks), sections))
    return [*written, page]


def curve_stats(path: Path, column: str = "mean_return") -> tuple[np.ndarray, ...]:
    """(cycles, median, 25th, 75th percentile, mean) of ``column`` over learners."""
    cols, _ = read_table(path, required=("learner", "cycle", column))
    cycles = np.unique(cols["cycle"])
    values = np.full((len(cycles), int(cols["learner"].max()) + 1), np.nan)
    values[np.searchsorted(cycles, cols["cycle"]), cols["learner"]] = cols[column]
    q25, q50, q75 = np.nanpercentile(values, [25, 50, 75], axis=1)
    return cycles, q50, q25, q75, np.nanmean(values, axis=1)


def plot_curves(runs: TaskRuns):
    """Mean return (line) and interquartile band over learners, per learning stage."""
    import matplotlib.pyplot as plt

    fig, (ax_r, ax_s) = plt.subplots(1, 2, figsize=(11, 4))
    for stage, path in runs.curves.items():
        cycles, _, q25, q75, mean = curve_stats(path)
        (line,) = ax_r.plot(cycles + 1, mean, label=stage)
        ax_r.fill_between(cycles + 1, q25, q75, color=line.get_color(), alpha=0.2)
        success = curve_stats(path, "success_rate")[-1]
        ax_s.plot(cycles + 1, success, color=line.get_color(), label=stage)
    ax_r.set(xlabel="cycle (learning episodes)", ylabel="return (true reward)",
             title=f"{runs.task}: mean and interquartile band over learners")
    ax_s.set(xlabel="cycle (learning episodes)", ylabel="success rate", ylim=(-0.02, 1.02),
             title="mean success rate")
    ax_r.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_trajectories(path: Path, demos: Path | None, title: str):
    """State variables against time of the learner's episodes (Fig. 4.3) and demonstrations."""
    import matplotlib.pyplot as plt

    tr = read_transitions(path)
    d = len(tr.state_names)
    fig, axes = plt.subplots(1, d, figsize=(5.5 * d, 4), squeeze=False)
    dt = _step_seconds(tr.domain, tr.params)
    seconds = 1.0 if dt is None else dt
    for episode, rows, style in episode_lines(tr, demos):
        for j, ax in enumerate(axes[0]):
            ax.plot(episode.step[rows] * seconds, episode.s[rows, j], **style)
    for j, ax in enumerate(axes[0]):
        ax.set(xlabel="step" if dt is None else "time (s)", ylabel=tr.state_names[j],
               title=title)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_paths(path: Path, demos: Path | None, title: str):
    """The pen's path of a reach task, beside the demonstrations' and around the goal
    (its 0.0054 m region): in the plane, y against x; in space, the three projections.
    None for any other domain."""
    import matplotlib.pyplot as plt

    tr = read_transitions(path)
    if tr.domain != "reach":
        return None
    d = len(tr.state_names) // 2
    pairs = [(0, 1)] if d == 2 else [(0, 1), (0, 2), (1, 2)]
    fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.6), squeeze=False)
    goal = np.atleast_1d(tr.params.get("goal", np.full(d, np.nan)))
    for episode, rows, style in episode_lines(tr, demos):
        for (i, j), ax in zip(pairs, axes[0], strict=True):
            ax.plot(episode.s[rows, i], episode.s[rows, j], **style)
    for (i, j), ax in zip(pairs, axes[0], strict=True):
        if len(goal) == d:
            ax.add_patch(plt.Circle((goal[i], goal[j]), 0.0054, fill=False, color="k",
                                    lw=1.0, label="goal region"))
        ax.plot(0.0, 0.0, "k+", label="home")
        ax.set(xlabel=f"{tr.state_names[i]} (m)", ylabel=f"{tr.state_names[j]} (m)",
               title=title, aspect="equal")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def episode_lines(tr: Transitions, demos: Path | None):
    """What a trajectory picture draws, in order: up to 10 demonstrations (grey, one
    legend entry), then each of ``tr``'s episodes with its label and cycle; as
    ``(transitions, rows, line style)``."""
    if demos is not None and Path(demos).is_file():
        demo = read_transitions(demos)
        for i, ep in enumerate(np.unique(demo.episode)[:10]):
            yield demo, demo.episode == ep, {"color": "0.6", "lw": 0.8,
                                             "label": "demonstrations" if i == 0 else None}
    labels = tr.extra.get("label", np.full(len(tr), "policy"))
    for ep in np.unique(tr.episode):
        rows = tr.episode == ep
        label = str(labels[rows][0]).replace("_", " ")
        if "cycle" in tr.extra:
            label += f" (cycle {int(tr.extra['cycle'][rows][0]) + 1})"
        yield tr, rows, {"lw": 1.6, "label": label}


def plot_biasing(path: Path, title: str):
    """When biasing was on (Alg. 6.1): per cycle, the share of matching decisions that
    biased, and which transition model matched."""
    import matplotlib.pyplot as plt

    cols, _ = read_table(path, required=("cycle", "biasing", "transition_model"))
    cycles = np.unique(cols["cycle"])
    share = [cols["biasing"][cols["cycle"] == c].mean() for c in cycles]
    fig, (ax, ax_m) = plt.subplots(1, 2, figsize=(11, 3.5))
    ax.step(cycles + 1, share, where="mid")
    ax.set(xlabel="cycle", ylabel="share of matchings that biased", ylim=(-0.02, 1.02),
           title=f"{title}: biasing on")
    models = sorted(set(cols["transition_model"]) - {""})
    for i, name in enumerate(models):
        rows = cols["transition_model"] == name
        ax_m.scatter(cols["step"][rows], np.full(rows.sum(), i), s=8, label=name)
    rejected = cols["transition_model"] == ""
    ax_m.scatter(cols["step"][rejected], np.full(rejected.sum(), -1), s=8, color="0.5")
    ax_m.set(xscale="log", xlabel="learning step k", title="matched transition model",
             yticks=range(-1, len(models)), yticklabels=["none (rejected)", *models])
    fig.tight_layout()
    return fig


def _has_rows(path: Path) -> bool:
    try:
        cols, _ = read_table(path)
    except InputDataError:
        return False
    return bool(cols) and len(next(iter(cols.values()))) > 0


def _matching_lines(path: Path | None) -> list[str]:
    if path is None or not path.is_file():
        return []
    lines = []
    for kind, m in json.loads(path.read_text()).items():
        scores = ", ".join(f"{name} {score:.3f}" for name, score in
                           zip(m["models"], m["scores"][0], strict=True))
        lines.append(f"{kind} matching against the library before this task: {scores}; "
                     f"best {m['best'][0] or 'none (rejected)'}")
    return lines


def _step_seconds(domain: str, params: dict) -> float | None:
    """The declared ``dt`` of ``domain`` (seconds per step), or None: it has no physical
    time, or it is not an environment this installation can make."""
    from armrl.envs import ENVS, make_env

    if domain in ENVS:
        return ENVS[domain].load().dt
    try:
        return make_env(domain, **params).dt
    except ArmrlError:
        return None


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def _summaries(runs: TaskRuns) -> list[str]:
    lines = []
    for stage, path in runs.curves.items():
        cycles, _, _, _, mean = curve_stats(path)
        success = curve_stats(path, "success_rate")[-1]
        window = max(1, len(cycles) // 10)
        lines.append(f"{stage}: mean return over the last {window} cycles "
                     f"{np.mean(mean[-window:]):.1f}, success {np.mean(success[-window:]):.0%}")
    return lines


def _comparisons(runs: TaskRuns) -> list[str]:
    """Each library learner against each plain one of the task (a learn stage without a
    bias log): mean return over cycles 1-100 and over the last 20 cycles."""
    plain = [stage for stage in runs.curves if stage not in runs.bias]
    lines = []
    for stage in runs.bias:
        if stage not in runs.curves:
            continue
        ours = curve_windows(runs.curves[stage])
        cycles = len(curve_stats(runs.curves[stage])[0])
        labels = (f"cycles 1-{min(cycles, 100)}", f"last {min(cycles, 20)} cycles")
        for other in plain:
            theirs = curve_windows(runs.curves[other])
            parts = [f"{label} {a:.1f} vs {b:.1f} ({(a - b) / abs(b):+.1%})"
                     for label, a, b in zip(labels, ours, theirs, strict=True)]
            lines.append(f"{stage} (library) vs {other}: " + ", ".join(parts))
    return lines


def curve_windows(path: Path) -> tuple[float, float]:
    """Mean return over all learners in cycles 1-100 and in the last 20 cycles."""
    cols, _ = read_table(path, required=("cycle", "mean_return"))
    last = cols["cycle"] >= cols["cycle"].max() - 19
    return (float(np.mean(cols["mean_return"][cols["cycle"] < 100])),
            float(np.mean(cols["mean_return"][last])))


def evidence_lines(stage: str, path: Path) -> list[str]:
    """Per source in a bias log: which evidence accepted or rejected it (docs/design.md
    §10.8), and how often the learners biased toward it."""
    cols, _ = read_table(path)
    if "source" not in cols:  # a log written before the demonstration evidence
        return []
    lines = []
    for source in sorted(set(cols["source"].tolist())):
        rows = cols["source"] == source
        parts = [_verdict(name, cols[f"{name}_margin"][rows])
                 for name in ("demonstration", "ends", "transition", "reward")]
        biased = cols["biasing"][rows].mean()
        lines.append(f"{stage}: source {source or '(none)'}: " + "; ".join(
            p for p in parts if p) + f"; biased on {biased:.0%} of {rows.sum()} decisions")
    return lines


def _verdict(name: str, margins: np.ndarray) -> str:
    """'<list> accepts/rejects in x% (median margin m)' over the decisions it judged."""
    judged = margins[np.isfinite(margins)]
    if not judged.size:
        return ""
    words = {"demonstration": "demonstrations", "ends": "learners' own ends",
             "transition": "transition list", "reward": "reward list"}
    rejected = float(np.mean(judged < -REJECT_SLACK))
    return (f"{words[name]} reject {rejected:.0%} of {judged.size} "
            f"(median margin {np.median(judged):+.2f})")


WINDOW = 20
"""The overview's first and last cycles."""
OVERVIEW = ("task", "learners", "library", f"first {WINDOW} cycles", "all cycles",
            f"last {WINDOW} cycles", f"success, last {WINDOW}", "biased")


def overview(tasks: list[TaskRuns]) -> list[tuple[str, ...]]:
    """One row per task's learning stage, in the run's order (:data:`OVERVIEW`): mean return
    over the first, all and the last cycles (all learners), success over the last, and how
    often and toward which sources the library learners biased."""
    rows = []
    for runs in tasks:
        for stage, path in runs.curves.items():
            cols, _ = read_table(path, required=("cycle", "mean_return", "success_rate"))
            cycle, ret = cols["cycle"], cols["mean_return"]
            first, last = cycle < WINDOW, cycle > cycle.max() - WINDOW
            rows.append((runs.task, stage, "yes" if stage in runs.library else "no",
                         f"{np.mean(ret[first]):.1f}", f"{np.mean(ret):.1f}",
                         f"{np.mean(ret[last]):.1f}",
                         f"{np.nanmean(cols['success_rate'][last]):.0%}",
                         _biased(runs.bias.get(stage), stage in runs.library)))
    return rows


def _biased(path: Path | None, library: bool) -> str:
    """'78% of 60 decisions, toward A, B' from a bias log; 'never' or '' without one."""
    if path is None:
        return "never" if library else ""
    cols, _ = read_table(path, required=("biasing", "source"))
    toward = sorted(set(cols["source"][cols["biasing"]].tolist()) - {""})
    return (f"{cols['biasing'].mean():.0%} of {len(cols['biasing'])} decisions"
            + (f", toward {', '.join(toward)}" if toward else ""))


def _html(run: str, table: list[tuple[str, ...]],
          sections: list[tuple[str, list[str], list[str]]]) -> str:
    cells = ["<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in OVERVIEW) + "</tr>"]
    cells += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
              for row in table]
    body = [f"<h1>armrl run {html.escape(run)}</h1>",
            "<h2>Overview</h2><p>Mean return on the true reward over every learner.</p>"
            "<table id='overview' border='1' cellpadding='4'>", *cells, "</table>"]
    for task, pictures, lines in sections:
        body.append(f"<h2>{html.escape(task)}</h2><ul>")
        body += [f"<li>{html.escape(line)}</li>" for line in lines]
        body.append("</ul>")
        body += [f'<img src="{html.escape(p)}" style="max-width:100%">' for p in pictures]
    return ("<!doctype html><html><head><meta charset='utf-8'><title>armrl report</title>"
            "</head><body>" + "\n".join(body) + "</body></html>\n")
