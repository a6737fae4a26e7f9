"""Fixtures of the pipeline tests."""

import json
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from armrl.io.transitions import read_transitions
from armrl.params import Interval
from armrl.stages import STAGES, InputSpec, StageSpec


@dataclass(frozen=True)
class CountParams:
    """Params of the test-only 'count' stage."""

    scale: float = 1.0
    constraints: ClassVar = {"scale": Interval(0.0)}


def _count(ctx):
    tr = read_transitions(ctx.inputs["transitions"])
    extra = ctx.inputs.get("previous")
    total = len(tr) * ctx.params.scale + (json.loads(extra.read_text())["total"] if extra else 0)
    summary = {"total": total, "mean_x": float(np.mean(tr.s[:, 0]))}
    ctx.outputs["count"].write_text(json.dumps(summary))
    return {"total": total}


@pytest.fixture
def count_stage(monkeypatch):
    """Register a test-only downstream stage: counts the rows of its input transitions,
    plus the previous task's count when bound (to test prev/ chains)."""
    spec = StageSpec(name="count", help="test stage", params=CountParams, run=_count,
                     outputs={"count": "count.json"},
                     inputs={"transitions": InputSpec("rows to count"),
                             "previous": InputSpec("previous count", optional=True)})
    monkeypatch.setitem(STAGES, "count", spec)
    return spec
