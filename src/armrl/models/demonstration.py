"""Where a task's demonstrations end: the library's demonstration list (docs/design.md §10.8).

Beyond the thesis.  Transition and reward models say little about *which goal* a task
has: same-resistance tasks share their dynamics, and a CT-CSIRL reward is about -1 per
step almost everywhere.  Where the experts stopped says it directly.  A demonstration
model keeps the mean and standard deviation (per state dimension) of the states the
task's demonstrations ended in; each standard deviation is floored at ``end_floor``
times the range of that state dimension over the demonstrations, so ten people
stopping at almost the same place do not make a needle-thin target.

A batch of end states (a new task's demonstrations, before any learning step, or
the states where a learner's own episodes terminated, as they arrive) is scored by
its *distance*: each end state's standardised Euclidean distance from the model's
mean (in floored standard deviations), and the batch's median of those.

- score: minus the median distance (0 is the model's own mean; higher is closer).
- margin: ``end_radius`` minus the median distance; below 0 the batch is rejected.

The defaults (floor 0.1, radius 2) are a choice made on the arm's demonstrations
(docs/design.md §10.8): goals 6.4-6.6 mm apart (Fig. 7.1 and 7.4's pairs, where
biasing helps) lie within the radius (margins +1.1 to +1.6) and goals 19.8 mm or more
apart (Fig. 7.2 and 7.3's, where it hurt) do not (-0.1 to -8.7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.errors import InputDataError
from armrl.io.transitions import Transitions


def end_states(tr: Transitions, episode_ends: bool = True) -> np.ndarray:
    """The states episodes ended in (m, d_s): s' of the terminated rows; with
    ``episode_ends``, also the last s' of every episode that never terminated (a
    demonstration that stops without the task's termination still shows where it went)."""
    ends = [tr.s2[tr.terminated]]
    if episode_ends and len(tr):
        episodes, last = np.unique(tr.episode[::-1], return_index=True)
        last = len(tr) - 1 - last
        done = np.isin(episodes, tr.episode[tr.terminated])
        ends.append(tr.s2[last[~done]])
    return np.concatenate(ends)


@dataclass
class DemonstrationModel:
    """Where a task's demonstrations ended (see the module)."""

    mean: tuple[float, ...]
    sd: tuple[float, ...]  # floored
    radius: float
    n_train: int  # end states it was made from
    params: dict
    kind: str = "demonstration"

    def distances(self, ends: np.ndarray) -> np.ndarray:
        """Each end state's standardised Euclidean distance from the mean (m,)."""
        z = (np.asarray(ends, dtype=float) - np.array(self.mean)) / np.array(self.sd)
        return np.sqrt(np.sum(z * z, axis=1))

    def assess_ends(self, ends: np.ndarray) -> tuple[float, float]:
        """Score and margin of a batch of end states (see the module)."""
        d = float(np.median(self.distances(ends)))
        return -d, self.radius - d

    def assess(self, tr: Transitions) -> tuple[float, float]:
        """Score and margin of a batch of demonstrations (their episodes' end states)."""
        ends = end_states(tr)
        if not len(ends):
            raise InputDataError("a demonstration batch needs at least one episode")
        return self.assess_ends(ends)

    def score(self, tr: Transitions) -> float:
        return self.assess(tr)[0]

    def to_data(self) -> dict[str, Any]:
        return {"kind": self.kind, "mean": list(self.mean), "sd": list(self.sd),
                "radius": self.radius, "n_train": self.n_train, "params": self.params}

    @classmethod
    def from_data(cls, data: dict) -> DemonstrationModel:
        return cls(tuple(float(v) for v in data["mean"]), tuple(float(v) for v in data["sd"]),
                   float(data["radius"]), int(data["n_train"]), dict(data["params"]))


def fit_demonstration_model(demos: Transitions, end_floor: float, end_radius: float
                            ) -> DemonstrationModel:
    """The demonstration model of a task's demonstrations."""
    ends = end_states(demos)
    if not len(ends):
        raise InputDataError("a demonstration model needs at least one demonstration")
    span = np.ptp(np.vstack([demos.s, demos.s2]), axis=0)
    floor = end_floor * np.where(span > 0, span, 1.0)
    sd = np.maximum(ends.std(axis=0), floor)
    return DemonstrationModel(tuple(float(v) for v in ends.mean(axis=0)),
                              tuple(float(v) for v in sd), float(end_radius), len(ends),
                              {"model": "ends", "end_floor": end_floor,
                               "end_radius": end_radius,
                               "states": [f"s_{n}" for n in demos.state_names]})
