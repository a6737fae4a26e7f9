"""Tree engine (placeholder docstring, filled below)."""

from armrl.trees.builder import fit_tree
from armrl.trees.criteria import CRITERIA
from armrl.trees.params import ForestParams, TreeParams
from armrl.trees.tree import LEAF, UNDEFINED, Tree

__all__ = ["CRITERIA", "LEAF", "UNDEFINED", "ForestParams", "Tree", "TreeParams", "fit_tree"]
