import numpy as np

from armrl.trees.splitter import Candidates, midpoint, neighbours, segment_best, thin


def test_segment_best_takes_the_first_maximum_and_skips_empty_nodes():
    best, arg = segment_best(np.array([1.0, 3.0, 3.0, np.nan, 2.0]), np.array([0, 0, 0, 2, 2]), 4)
    np.testing.assert_array_equal(best, [3.0, -np.inf, 2.0, -np.inf])
    np.testing.assert_array_equal(arg, [1, -1, 4, -1])


def test_thin_keeps_evenly_spaced_ranks_per_node():
    seg = np.r_[np.zeros(100, int), np.ones(3, int)]
    cands = Candidates(seg, (np.arange(103),))
    kept, index = thin(cands, 2, 4)
    np.testing.assert_array_equal(kept.cuts[0], [12, 37, 62, 87, 100, 101, 102])
    np.testing.assert_array_equal(index, kept.cuts[0])


def test_neighbours_are_the_unkept_candidates_around_each_winner():
    seg = np.r_[np.zeros(100, int), np.ones(3, int)]
    cands = Candidates(seg, (np.arange(103),))
    _, kept = thin(cands, 2, 4)
    # winners: kept[1] = 37 in node 0 (between 12 and 62), kept[4] = 100 in node 1
    got = neighbours(cands, kept, np.array([1, 4]))
    np.testing.assert_array_equal(got, np.r_[13:37, 38:62])
    got = neighbours(cands, kept, np.array([0, -1]))  # first kept: from the node's start
    np.testing.assert_array_equal(got, np.r_[0:12, 13:37])


def test_midpoint_is_strictly_above_the_lower_value():
    a = np.array([0.0, 1.0, np.nextafter(1.0, 2.0) - 0, 1.0])
    b = np.array([1.0, 3.0, np.nextafter(np.nextafter(1.0, 2.0), 2.0), np.nextafter(1.0, 2.0)])
    t = midpoint(a, b)
    assert np.all((a < t) & (t <= b))
