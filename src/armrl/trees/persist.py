"""Saving and loading trees and forests as io artifacts (kinds ``"tree"`` and ``"forest"``)."""

from __future__ import annotations

import os

from armrl.io.artifacts import load_artifact, save_artifact
from armrl.trees.forest import Forest
from armrl.trees.tree import Tree


def save_tree(path: str | os.PathLike, model: Tree | Forest) -> str:
    """Write a tree or forest as plain arrays (atomic, with sidecar); return its sha256."""
    kind = "forest" if isinstance(model, Forest) else "tree"
    return save_artifact(path, model.to_dict(), kind=kind, params=model.params)


def load_tree(path: str | os.PathLike) -> Tree | Forest:
    """Read a tree or forest written by :func:`save_tree` (ArtifactError if it is not one)."""
    art = load_artifact(path, kind=("tree", "forest"))
    return Forest.from_dict(art.data) if art.kind == "forest" else Tree.from_dict(art.data)
