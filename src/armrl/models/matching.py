"""Matching a batch of transitions against a library (thesis Alg. 6.3, §7.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models.library import Entry, Library
from armrl.models.model import rejected as is_rejected


@dataclass
class MatchingMatrix:
    """Rows = sample batches, columns = models (Tables 6.1-6.4)."""

    kind: str
    models: list[str]
    batches: list[str]
    scores: np.ndarray  # (batches, models) baseline-adjusted mean log-likelihood per sample
    best: list[str | None]  # best model per batch, None when it rejects the batch
    rejected: list[bool]

    def as_dict(self) -> dict:
        """The JSON of ``armrl models match --json``."""
        return {"kind": self.kind, "models": self.models, "batches": self.batches,
                "scores": self.scores.round(6).tolist(), "best": self.best,
                "rejected": self.rejected}

    def render(self) -> str:
        """A table like the thesis's Tables 6.1-6.4 (best of each row marked *)."""
        width = max(10, *(len(m) for m in self.models))
        label = max(8, *(len(b) for b in self.batches))
        lines = [f"{self.kind} models: baseline-adjusted mean log-likelihood per sample",
                 " " * label + "  " + "  ".join(m.rjust(width) for m in self.models)]
        for i, batch in enumerate(self.batches):
            cells = []
            for j, m in enumerate(self.models):
                mark = "*" if self.best[i] == m else ("x" if self.rejected[i] and
                                                      j == int(np.argmax(self.scores[i]))
                                                      else " ")
                cells.append(f"{self.scores[i, j]:.4f}{mark}".rjust(width + 1))
            lines.append(batch.ljust(label) + " " + " ".join(cells))
        lines.append("* best match; x best but rejected (median below its p_reject)")
        return "\n".join(lines)


def matching_matrix(lib: Library, kind: str, batches: list[Transitions],
                    names: list[str]) -> MatchingMatrix:
    """Score every batch on every model of one list."""
    entries = lib.entries[kind]
    if not entries:
        raise ParameterError(f"{lib.folder}: the {kind} list is empty")
    models = [lib.model(e) for e in entries]
    assessed = np.array([[m.assess(b) for m in models] for b in batches])  # (B, M, 2)
    scores = assessed[..., 0]
    best, rejected = [], []
    for i in range(len(batches)):
        j = int(np.argmax(scores[i]))
        rej = is_rejected(assessed[i, j, 1])
        rejected.append(rej)
        best.append(None if rej else entries[j].name)
    return MatchingMatrix(kind, [e.name for e in entries], names, scores, best, rejected)


@dataclass
class Match:
    """Alg. 6.3 steps 1-2 for a batch: the matched models (both None: no match; in a
    fixed-reward library, §6.4, the transition model alone).  The margins are the best
    models' median log-likelihood minus their p_reject (below 0: rejected; NaN: not
    tested).  What the match gives to learn from, the model world's samples (steps 3-5)
    or the stored policy, is :mod:`armrl.transfer.world`'s."""

    transition: Entry | None
    reward: Entry | None
    transition_score: float = float("nan")
    reward_score: float = float("nan")
    transition_margin: float = float("nan")
    reward_margin: float = float("nan")

    @property
    def key(self) -> tuple[str | None, str | None]:
        """Which (transition, reward) pair matched; (None, None) for no match."""
        return (self.transition.name if self.transition else None,
                self.reward.name if self.reward else None)


def match(lib: Library, batch: Transitions) -> Match:
    """Alg. 6.3 steps 1-2 with §7.2's rejection: no match if the best model rejects the
    batch."""
    if not lib.entries["transition"]:
        return Match(None, None)
    t_entry, t_score, t_margin = _best(lib, "transition", batch)
    found = {"transition_score": t_score, "transition_margin": t_margin}
    if is_rejected(t_margin):
        return Match(None, None, **found)
    if lib.fixed_reward:
        return Match(t_entry, None, **found)
    if not lib.entries["reward"]:
        return Match(None, None, **found)
    r_entry, r_score, r_margin = _best(lib, "reward", batch)
    found.update(reward_score=r_score, reward_margin=r_margin)
    if is_rejected(r_margin):
        return Match(None, None, **found)
    return Match(t_entry, r_entry, **found)


def _best(lib: Library, kind: str, batch: Transitions) -> tuple[Entry, float, float]:
    """The best-scoring model of one list, its score and its rejection margin."""
    assessed = [lib.model(e).assess(batch) for e in lib.entries[kind]]
    i = int(np.argmax([score for score, _ in assessed]))
    return lib.entries[kind][i], *assessed[i]
