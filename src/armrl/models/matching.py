"""Matching a batch of transitions against a library (thesis Alg. 6.3, §7.2), and the
demonstration evidence that decides which sources may match (docs/design.md §10.8)."""

from __future__ import annotations

from collections.abc import Collection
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
    scores: np.ndarray  # (batches, models) each model's baseline-adjusted score
    best: list[str | None]  # best model per batch, None when it rejects the batch
    rejected: list[bool]
    margins: np.ndarray | None = None  # (batches, models): below 0 the model rejects

    def as_dict(self) -> dict:
        """The JSON of ``armrl models match --json``."""
        margins = None if self.margins is None else self.margins.round(6).tolist()
        return {"kind": self.kind, "models": self.models, "batches": self.batches,
                "scores": self.scores.round(6).tolist(), "margins": margins,
                "best": self.best, "rejected": self.rejected}

    def render(self) -> str:
        """A table like the thesis's Tables 6.1-6.4 (best of each row marked *)."""
        width = max(10, *(len(m) for m in self.models))
        label = max(8, *(len(b) for b in self.batches))
        lines = [f"{self.kind} models: {SCORE_TEXT.get(self.kind, SCORE_TEXT['transition'])}",
                 " " * label + "  " + "  ".join(m.rjust(width) for m in self.models)]
        for i, batch in enumerate(self.batches):
            cells = []
            for j, m in enumerate(self.models):
                mark = "*" if self.best[i] == m else ("x" if self.rejected[i] and
                                                      j == int(np.argmax(self.scores[i]))
                                                      else " ")
                cells.append(f"{self.scores[i, j]:.4f}{mark}".rjust(width + 1))
            lines.append(batch.ljust(label) + " " + " ".join(cells))
        lines.append("* best match; x best but rejected (margin below 0)")
        if self.margins is not None:
            lines.append("margins (below 0: rejected)")
            lines += [batch.ljust(label) + " " + " ".join(
                f"{self.margins[i, j]:+.4f}".rjust(width + 1) for j in range(len(self.models)))
                for i, batch in enumerate(self.batches)]
        return "\n".join(lines)


SCORE_TEXT = {"transition": "baseline-adjusted log-likelihood per sample",
              "demonstration": "minus the median end-state distance (floored sds)"}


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
    return MatchingMatrix(kind, [e.name for e in entries], names, scores, best, rejected,
                          assessed[..., 1])


@dataclass
class Match:
    """Alg. 6.3 steps 1-2 for a batch: the matched models (both None: no match; in a
    fixed-reward library, §6.4, the transition model alone).  The margins are the best
    models' median log-likelihood minus their p_reject (below 0: rejected; NaN: not
    tested); ``candidate`` is the best transition model's name even when it was rejected
    ("" when no model was a candidate).  What the match gives to learn from, the model
    world's samples (steps 3-5) or the stored policy, is :mod:`armrl.transfer.world`'s."""

    transition: Entry | None
    reward: Entry | None
    transition_score: float = float("nan")
    reward_score: float = float("nan")
    transition_margin: float = float("nan")
    reward_margin: float = float("nan")
    candidate: str = ""

    @property
    def key(self) -> tuple[str | None, str | None]:
        """Which (transition, reward) pair matched; (None, None) for no match."""
        return (self.transition.name if self.transition else None,
                self.reward.name if self.reward else None)


def match(lib: Library, batch: Transitions, admissible: Collection[str] | None = None,
          vouched: Collection[str] = ()) -> Match:
    """Alg. 6.3 steps 1-2 with §7.2's rejection: no match if the best model rejects the
    batch.  With ``admissible``, only the sources of those names are candidates in either
    list (:func:`admissible_sources`); None: every model, as the thesis.  For a
    ``vouched`` source (one whose goal demonstration evidence accepted; docs/design.md
    §10.8) the reward list only chooses the reward model: its rejection (still
    reported) does not veto."""
    t_entries = _candidates(lib, "transition", admissible)
    if not t_entries:
        return Match(None, None)
    t_entry, t_score, t_margin = _best(lib, t_entries, batch)
    found = {"transition_score": t_score, "transition_margin": t_margin,
             "candidate": t_entry.name}
    if is_rejected(t_margin):
        return Match(None, None, **found)
    if lib.fixed_reward:
        return Match(t_entry, None, **found)
    r_entries = _candidates(lib, "reward", admissible)
    if not r_entries:
        return Match(None, None, **found)
    r_entry, r_score, r_margin = _best(lib, r_entries, batch)
    found.update(reward_score=r_score, reward_margin=r_margin)
    if is_rejected(r_margin) and r_entry.name not in vouched:
        return Match(None, None, **found)
    return Match(t_entry, r_entry, **found)


def demonstration_evidence(lib: Library, ends: np.ndarray) -> dict[str, tuple[float, float]]:
    """Each demonstration model's (score, margin) for a batch of end states (m, d_s): a
    new task's demonstrations' or a learner's terminations' (none: no evidence, {})."""
    if not len(ends):
        return {}
    return {e.name: lib.model(e).assess_ends(ends) for e in lib.entries["demonstration"]}


def admissible_sources(lib: Library, *evidence: dict[str, tuple[float, float]]) -> set[str]:
    """The sources no piece of evidence rejects: a source is refused by a batch of end
    states whose margin on its demonstration model is below 0; a source without a
    demonstration model, or evidence without it, does not refuse."""
    names = {e.name for kind in ("transition", "reward") for e in lib.entries[kind]}
    return {n for n in names if not any(is_rejected(ev[n][1]) for ev in evidence if n in ev)}


def _candidates(lib: Library, kind: str, admissible: Collection[str] | None) -> list[Entry]:
    entries = lib.entries[kind]
    return list(entries) if admissible is None else [e for e in entries if e.name in admissible]


def _best(lib: Library, entries: list[Entry], batch: Transitions) -> tuple[Entry, float, float]:
    """The best-scoring of some models of one list, its score and its rejection margin."""
    assessed = [lib.model(e).assess(batch) for e in entries]
    i = int(np.argmax([score for score, _ in assessed]))
    return entries[i], *assessed[i]
