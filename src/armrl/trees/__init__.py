"""One regression-tree engine for every tree of the thesis (thesis §2.6, §4.2.2, §4.4,
§5.2.1; docs/design.md §6).

Seams (as in scikit-learn's tree package)
-----------------------------------------
* **criterion** (:mod:`~armrl.trees.criteria`): per-sample additive statistics
  and a proxy score of a split from its children's statistics; also turns a
  node's statistics into leaf parameters.  Registry ``CRITERIA``:
  ``"sse"`` (constant leaves), ``"r2"`` (linear leaves, r^2_split of eq. 4.4),
  ``"linear_sse"`` (linear leaves ranked by residual SSE, not in the thesis),
  ``"log_cdf"`` (linear-Gaussian leaves, eq. 4.6 and 4.9, multi-output),
  ``"gini"`` / ``"entropy"`` (class-probability leaves).
* **leaf** (:mod:`~armrl.trees.leaves`): prediction from stored parameters;
  registry ``LEAVES`` keyed by leaf kind.  A new leaf model is one criterion
  plus one leaf class.
* **splitter** (:mod:`~armrl.trees.splitter`): owns the sample orders and the
  loop over features, proposes candidate thresholds and gets them scored:
  ``"best"`` (every threshold, or at most ``max_candidates`` rank-quantile
  ones) or ``"random"`` (extra-trees).
* **builder** (:mod:`~armrl.trees.builder`): stopping rules and growth order;
  :mod:`~armrl.trees.extra` is its compiled path for extra-trees with
  constant leaves.
* **tree** (:mod:`~armrl.trees.tree`): flat node arrays with ``LEAF = -1``.

Speed
-----
The tree grows breadth first, one depth at a time, all nodes of a level at
once: each feature is sorted once, and the per-node sorted order is kept by a
stable regrouping (radix sort on the child index) at every level (the random
splitter with additive criteria needs no sorting: segment minima, maxima and
masked prefix sums, all features at once).  Prefix
sums of the statistics give every child of every candidate threshold by one
subtraction; linear fits are batched Cholesky solves on Gram matrices (p = d
+ 1), with dependent columns dropped (the rank-deficient least-squares
answer).  A level costs O(n d) numpy work plus O(candidates d^3), never
O(n^2) per node.  ``log_cdf`` has no sufficient statistics: each candidate's
children are fitted from Gram statistics and log f_CDF is summed over the
node's samples, for at most ``max_candidates`` (default 255) rank-quantile
thresholds per feature and node, then for every threshold between the best
candidate's two neighbours (local refinement); ``thresholds="exact"`` scores
all of them.  Random-splitter constant-leaf trees (the FQI ensemble's) grow
through one compiled level loop (:mod:`~armrl.trees.extra`), the same trees
about 8x faster than the numpy path (a numba split search alone gave only
1.8x, compiled passes under a Python level loop 3-4.5x: the overhead on the
many small nodes of deep levels is in every step, so all of it is compiled;
the loop releases the GIL, so a forest's trees grow in parallel threads).

Ternary splits
--------------
A ternary node at value ``v`` sends ``x < v`` to "<", ``x == v`` to "=",
``x > v`` to ">"; every child holds at least ``min_samples_leaf`` samples.
In ternary mode binary splits compete too; a binary node at ``t`` (midpoint
between training values) sends ``x >= t`` to its ">" child, which is also its
"=" pointer.  A ternary split at a node's extreme value leaves "<" or ">"
empty; the extreme samples then go to the "=" child (§2.6.2), which is the
same partition as the adjacent binary split, stored as such.  Unseen values
are routed by the same comparisons.  The random splitter always splits in two.

Linear-Gaussian leaves
----------------------
Mean by least squares on the leaf's inputs; standard deviation per output
``sqrt(SSE / n)``, floored at ``sigma_floor * delta`` (default 1e-3 delta) for
leaves that fit exactly.  ``f_CDF = max(1e-20, CDF(y + delta) - CDF(y - delta))``
per output; several outputs multiply their marginal box probabilities (the
diagonal of the residual covariance), each floored.  ``delta`` is per output;
by default ``delta_scale`` (0.1) times the output's standard deviation in the
training data (1 if that is 0).

Q-MAX
-----
:func:`q_max` (Alg. 5.2) and :func:`argmax_action` walk all state rows down
the tree at once, keeping the reachable action box per path; for a
:class:`Forest` the trees' breakpoints are merged, exact for one action
feature.  See :mod:`~armrl.trees.qmax`.
"""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "fit_tree": "builder",
    "CRITERIA": "criteria",
    "Forest": "forest",
    "fit_forest": "forest",
    "LEAVES": "leaves",
    "ForestParams": "params",
    "TreeParams": "params",
    "load_tree": "persist",
    "save_tree": "persist",
    "argmax_action": "qmax",
    "max_and_argmax": "qmax",
    "q_max": "qmax",
    "reachable_leaves": "qmax",
    "LEAF": "tree",
    "Tree": "tree",
    "UNDEFINED": "tree",
})
__all__ = sorted(__dir__())
