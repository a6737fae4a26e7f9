"""Human-readable summaries of armrl files (``armrl show``)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError
from armrl.io.artifacts import check_artifact, load_artifact
from armrl.io.transitions import read_transitions


def describe_file(path: str | os.PathLike, load: bool = False) -> str:
    """A few lines about a transitions Parquet file or a joblib artifact (validated).

    An artifact is described from its sidecar, its hash checked: it is unpickled (which
    runs whatever code its author put in it, docs/security.md) only with ``load``, which
    adds the payload's fields."""
    path = Path(path)
    if path.suffix == ".parquet":
        return describe_transitions(path)
    if path.suffix == ".joblib":
        art = load_artifact(path) if load else check_artifact(path)
        lines = [f"{path}: {art.kind} artifact (armrl {art.armrl_version}, "
                 f"sha256 {art.sha256[:12]})"]
        if art.params:
            lines.append(f"  params: {json.dumps(art.params, sort_keys=True)}")
        if isinstance(art.data, dict):
            lines.append(f"  fields: {', '.join(map(str, art.data))}")
        elif not load:
            lines.append("  payload not loaded (--load unpickles it: only for a file you "
                         "trust)")
        return "\n".join(lines)
    raise InputDataError(f"{path}: expected a .parquet transitions file or a .joblib artifact")


def describe_transitions(path: str | os.PathLike) -> str:
    """Domain, parameters, sizes and ranges of a transitions file."""
    tr = read_transitions(path)
    if not len(tr):
        return (f"{path}: 0 transitions\n  domain: {tr.domain or '?'} "
                f"{_short(json.dumps(tr.params, sort_keys=True))}")
    lengths = np.bincount(np.unique(tr.episode, return_inverse=True)[1])
    known = np.isfinite(tr.r)
    lines = [
        f"{path}: {len(tr)} transitions, {tr.n_episodes} episodes "
        f"(steps per episode {lengths.min()}-{lengths.max()}, mean {lengths.mean():.1f})",
        f"  domain: {tr.domain or '?'} {_short(json.dumps(tr.params, sort_keys=True))}",
        f"  terminated: {int(tr.terminated.sum())}, truncated: {int(tr.truncated.sum())}, "
        f"reward known: {int(known.sum())}"
        + (f" (mean {tr.r[known].mean():.4g})" if known.any() else ""),
    ]
    for prefix, values, names in (("s", tr.s, tr.state_names), ("a", tr.a, tr.action_names)):
        for j, name in enumerate(names):
            col = values[:, j]
            lines.append(f"  {prefix}_{name}: [{col.min():.4g}, {col.max():.4g}] "
                         f"mean {col.mean():.4g}")
    if tr.extra:
        lines.append(f"  extra columns: {', '.join(tr.extra)}")
    return "\n".join(lines)


def _short(text: str, limit: int = 160) -> str:
    return text if len(text) <= limit else text[: limit - 5] + " ...}"
