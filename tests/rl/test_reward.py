"""A learned reward's episode end (``rl.reward.AbsorbingReward``): the map by hand, its
invariants, and its artifact's round trip and validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ArtifactError
from armrl.io.artifacts import save_artifact
from armrl.rl.reward import ABSORBING, AbsorbingReward, LinearReward, load_reward, save_reward


class FirstAction:
    """r(s, a) = a[:, 0] (a stand-in for a learned reward)."""

    def reward(self, s, a):
        return np.asarray(a, dtype=float)[:, 0]

    __call__ = reward


def _rows(values):
    a = np.asarray(values, dtype=float)[:, None]
    return np.zeros((len(a), 1)), a


def test_worst_and_best_map_the_fitted_range_by_hand():
    """Range [-2, 2]: "worst" (r + 2) / 4 in [0, 1], "best" (r - 2) / 4 in [-1, 0]; outside the
    range clipped, so the end (0) stays the least / most a step gives."""
    s, a = _rows([-3.0, -2.0, 0.0, 1.0, 2.0, 5.0])
    worst = AbsorbingReward(FirstAction(), "worst", -2.0, 2.0)
    best = AbsorbingReward(FirstAction(), "best", -2.0, 2.0)
    assert worst(s, a).tolist() == [0.0, 0.0, 0.5, 0.75, 1.0, 1.0]
    assert best(s, a).tolist() == [-1.0, -1.0, -0.5, -0.25, 0.0, 0.0]


def test_a_constant_reward_maps_to_the_far_end():
    """low == high: every step worth 1 ("worst") or -1 ("best"), so the end (0) stays the
    extreme; no division by zero."""
    s, a = _rows([0.5, 0.5])
    assert AbsorbingReward(FirstAction(), "worst", 0.5, 0.5)(s, a).tolist() == [1.0, 1.0]
    assert AbsorbingReward(FirstAction(), "best", 0.5, 0.5)(s, a).tolist() == [-1.0, -1.0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=30),
       st.sampled_from(("worst", "best")))
def test_the_map_keeps_the_order_and_its_bounds(values, absorbing):
    """A positive affine map, clipped: the order of the rewards over their fitted range is
    kept (so are the optimal policies of a task without ends), and the end, 0, is an
    extreme of every step's reward."""
    r = np.array(values)
    s, a = _rows(r)
    mapped = AbsorbingReward(FirstAction(), absorbing, r.min(), r.max())(s, a)
    order = np.argsort(r, kind="stable")
    assert np.all(np.diff(mapped[order]) >= 0)
    if absorbing == "worst":
        assert mapped.min() >= 0.0 and mapped.max() <= 1.0
    else:
        assert mapped.min() >= -1.0 and mapped.max() <= 0.0


def test_the_words_agree_with_the_parameters():
    from armrl.irl.params import ABSORBING as WORDS

    assert WORDS == ABSORBING


def _linear() -> LinearReward:
    rng = np.random.default_rng(0)
    s, a = rng.uniform(-1, 1, (40, 2)), rng.uniform(-1, 1, (40, 1))
    return LinearReward.fit(s, a, s[:, 0] - a[:, 0], "raw")


def test_an_absorbing_reward_round_trips(tmp_path):
    reward = AbsorbingReward(_linear(), "worst", -1.5, 2.0)
    save_reward(tmp_path / "r.joblib", reward)
    back = load_reward(tmp_path / "r.joblib")
    s, a = np.random.default_rng(1).uniform(-2, 2, (30, 2)), np.zeros((30, 1))
    assert isinstance(back, AbsorbingReward) and back.absorbing == "worst"
    np.testing.assert_array_equal(back(s, a), reward(s, a))


@pytest.mark.parametrize("change", [
    {"absorbing": "zero"}, {"absorbing": "wrost"}, {"low": 3.0}, {"low": float("nan")},
    {"high": float("inf")}, {"low": -1e308, "high": 1e308}, {"low": "1"}, {"high": True},
    {"reward": {"type": "absorbing"}},
    {"reward": {"type": "os.system"}}, {"reward": "tree"}, {"low": None}])
def test_a_malformed_absorbing_reward_is_refused_at_load(tmp_path, change):
    """Each field checked when the artifact is read (data is data: the inner reward's type
    is looked up among the learned rewards', one level deep)."""
    data = {**AbsorbingReward(_linear(), "worst", -1.0, 2.0).to_data(), **change}
    save_artifact(tmp_path / "bad.joblib", data, kind="reward")
    with pytest.raises(ArtifactError, match="absorbing reward"):
        load_reward(tmp_path / "bad.joblib")
