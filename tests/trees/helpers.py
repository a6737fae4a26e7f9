"""Helpers shared by the tests of the compiled tree paths (extra-trees, histograms)."""

import numpy as np
from hypothesis import strategies as st

from armrl.trees import builder
from armrl.trees.criteria import SSE
from armrl.trees.route import walk


def generic_tree(X, Y, params, seed):
    """The numpy builder's nodes for the same data, parameters and seed."""
    return builder._grow(X, SSE(X, Y, params), params, np.random.default_rng(seed))


def assert_same_nodes(tree, nodes, X):
    """Same node numbering, sizes and leaf of every training row, same leaf values.

    Where two features induce the same partition of a node's samples (small nodes, tied
    labels), their scores are equal and rounding picks one: the feature and threshold may
    differ there, the partition (what the rest of the tree and every draw depend on) not.
    """
    for key in ("children_lt", "children_eq", "children_gt", "n_node_samples", "node_depth"):
        np.testing.assert_array_equal(getattr(tree, key), nodes[key], err_msg=key)
    np.testing.assert_array_equal(tree.feature < 0, nodes["feature"] < 0)
    arrays = [nodes[k] for k in ("feature", "threshold", "children_lt", "children_eq",
                                 "children_gt")]
    np.testing.assert_array_equal(tree.apply(X), walk(*arrays, X))
    np.testing.assert_allclose(tree.node_values["value"], nodes["node_values"]["value"],
                               rtol=1e-12, atol=1e-12)
    same = tree.feature == nodes["feature"]
    np.testing.assert_array_equal(tree.threshold[same], nodes["threshold"][same])
    assert same.mean() > 0.9


CASES = {
    "seed": st.integers(0, 10_000),
    "n": st.integers(2, 400),
    "k": st.integers(1, 2),
    "min_leaf": st.integers(1, 8),
    "max_depth": st.one_of(st.none(), st.integers(0, 6)),
    "max_features": st.one_of(st.none(), st.integers(1, 3)),
    "ties": st.booleans(),
}
"""Hypothesis strategies of the data and tree shapes the compiled paths are checked on."""
