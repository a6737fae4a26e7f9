"""Matching a batch of transitions against a library (thesis Alg. 6.3, §7.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models.library import Entry, Library
from armrl.rl.policies import Policy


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
    scores = np.array([[m.score(b) for m in models] for b in batches])
    best, rejected = [], []
    for i, batch in enumerate(batches):
        j = int(np.argmax(scores[i]))
        rej = models[j].rejects(batch)
        rejected.append(rej)
        best.append(None if rej else entries[j].name)
    return MatchingMatrix(kind, [e.name for e in entries], names, scores, best, rejected)


@dataclass
class Match:
    """What Alg. 6.3 returns for a batch: the matched models and the model world's
    samples (the transition model's stored samples, rewards from the reward model),
    or, with the fixed-reward shortcut (§6.4), the stored policy."""

    transition: Entry | None
    reward: Entry | None
    samples: Transitions | None = None
    policy: Policy | None = None
    transition_score: float = float("nan")
    reward_score: float = float("nan")

    @property
    def key(self) -> tuple[str | None, str | None]:
        """Which (transition, reward) pair matched; (None, None) for no match."""
        return (self.transition.name if self.transition else None,
                self.reward.name if self.reward else None)


def match(lib: Library, batch: Transitions, with_samples: bool = True) -> Match:
    """Alg. 6.3 with §7.2's rejection: no match if the best model rejects the batch."""
    if not lib.entries["transition"]:
        return Match(None, None)
    t_scores = [lib.model(e).score(batch) for e in lib.entries["transition"]]
    t_entry = lib.entries["transition"][int(np.argmax(t_scores))]
    if lib.model(t_entry).rejects(batch):
        return Match(None, None, transition_score=max(t_scores))
    if lib.fixed_reward:
        return Match(t_entry, None, policy=lib.policy(t_entry),
                     transition_score=max(t_scores))
    if not lib.entries["reward"]:
        return Match(None, None, transition_score=max(t_scores))
    r_scores = [lib.model(e).score(batch) for e in lib.entries["reward"]]
    r_entry = lib.entries["reward"][int(np.argmax(r_scores))]
    if lib.model(r_entry).rejects(batch):
        return Match(None, None, transition_score=max(t_scores), reward_score=max(r_scores))
    samples = None
    if with_samples:
        samples = lib.samples(t_entry)
        reward_model = lib.model(r_entry)
        samples.r = reward_model.tree.predict(
            np.column_stack([samples.s, samples.a])[:, list(reward_model.inputs)]).ravel()
    return Match(t_entry, r_entry, samples=samples, transition_score=max(t_scores),
                 reward_score=max(r_scores))
