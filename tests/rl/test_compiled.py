"""Every compiled loop of the learner against the numpy version it replaced (rl_reference)."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.rl.basis import TileBasis, linear_values
from armrl.rl.dpg import CopdacQ
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from tests.rl import rl_reference as ref

BASES = [TileBasis((0.0,), (1.0,), (2,), tilings=2),
         TileBasis((-0.02, -0.5), (0.15, 0.5), (12, 12), tilings=8),  # the arm's
         TileBasis((-1.0, -2.0, 0.0), (1.0, 2.0, 3.0), (3, 1, 5), tilings=5)]


def states(basis: TileBasis, n: int, rng: np.random.Generator) -> np.ndarray:
    """Inside the box, far outside it, on its edges, NaN and infinite."""
    low, high = np.asarray(basis.low), np.asarray(basis.high)
    width = high - low
    s = rng.uniform(low - width, high + width, (n, len(low)))
    s[: n // 4] = rng.uniform(low, high, (n // 4, len(low)))
    s[1], s[2], s[3] = low, high, np.nan
    s[4, 0], s[5, -1], s[6, 0] = np.inf, -np.inf, np.nan
    return s


@pytest.mark.parametrize("basis", BASES)
def test_tile_indices_are_the_numpy_ones(basis):
    """Out-of-box states fall in the edge tiles, NaN in the first tile, as in numpy."""
    s = states(basis, 400, np.random.default_rng(0))
    idx, weight = basis.active(s)
    ref_idx, ref_weight = ref.tile_active(basis, s)
    np.testing.assert_array_equal(idx, ref_idx)
    np.testing.assert_array_equal(weight, ref_weight)
    assert idx.dtype == np.int64 and weight.dtype == np.float64
    np.testing.assert_array_equal(basis.active(np.array([[np.nan] * len(basis.low)]))[0],
                                  basis._first[None])  # NaN: the first tile of each tiling


@pytest.mark.parametrize("basis", BASES)
def test_linear_values_on_tiles_are_the_numpy_ones(basis):
    """Bit for bit with numpy's take and sum in tiling order; within 1e-12 of the numpy
    path's einsum, whose order is its SIMD lanes' (for 8 terms on this numpy:
    (0 + t6 + t4 + t2 + t0) + (0 + t7 + t5 + t3 + t1))."""
    rng = np.random.default_rng(1)
    for shape in ((), (1,), (2,), (2, 3)):
        table = rng.normal(size=(3 * basis.n_features, *shape))
        s = states(basis, 60, rng)
        idx, weight = ref.tile_active(basis, s)
        for offset in (0, basis.n_features, rng.integers(0, 3, 60) * basis.n_features):
            got = linear_values(basis, table, s, offset)
            assert got.shape == (60, *shape)
            np.testing.assert_array_equal(got, ref.sparse_values(table, offset, idx, weight,
                                                                 in_order=True))
            np.testing.assert_allclose(got, ref.sparse_values(table, offset, idx, weight),
                                       rtol=1e-12, atol=1e-14)
    with pytest.raises(IndexError):
        linear_values(basis, table, s, 3 * basis.n_features)
    with pytest.raises(ValueError, match="offset"):
        linear_values(basis, table, s, np.zeros(7, dtype=np.int64))


class HalfTiles:
    """Another basis, of weights other than 1 (tiles at weight 1/2)."""

    kind = "half-tiles"

    def __init__(self, *args) -> None:
        self.tiles = TileBasis(*args)
        self.low, self.high = self.tiles.low, self.tiles.high
        self.n_features, self.n_active = self.tiles.n_features, self.tiles.n_active
        self.clamp_divisor = self.tiles.clamp_divisor

    def active(self, s):
        idx, weight = self.tiles.active(s)
        return idx, weight / 2


def test_any_other_basis_takes_the_generic_path():
    basis = HalfTiles((0.0, 0.0), (1.0, 2.0), (3, 4), 3)
    rng = np.random.default_rng(2)
    table, s = rng.normal(size=(2 * basis.n_features, 2)), states(basis, 30, rng)
    offset = rng.integers(0, 2, 30) * basis.n_features
    got = linear_values(basis, table, s, offset)
    np.testing.assert_array_equal(got, ref.sparse_values(table, offset, *basis.active(s)))
    np.testing.assert_allclose(got, linear_values(basis.tiles, table, s, offset) / 2,
                               rtol=1e-12, atol=1e-15)


def pair(basis, d_a, clamp, warmup):
    """The compiled learner and a copy run by the numpy update."""
    kw = {"gamma": 0.9, "alpha_theta": 0.5, "alpha_w": 0.1, "alpha_v": 0.2,
          "clamp_theta": clamp, "actor_warmup": warmup}
    return [CopdacQ(basis, 5, -np.ones(d_a), np.ones(d_a), **kw) for _ in range(2)]


@pytest.mark.parametrize("basis", [*BASES[:2], HalfTiles((0.0,), (1.0,), (3,), 3)])
@pytest.mark.parametrize("d_a", [1, 2])
@pytest.mark.parametrize("clamp", [True, False])
def test_the_compiled_update_is_the_numpy_update(basis, d_a, clamp):
    """Bit for bit with the numpy update summing in feature order, over many steps with
    NaN and out-of-box states, ended and inactive learners, and the actor warm-up."""
    rng = np.random.default_rng(d_a)
    for in_order in (True, False):
        fast, slow = pair(basis, d_a, clamp, warmup=3)
        check = np.testing.assert_array_equal if in_order else \
            lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
        for _ in range(60):
            s, s2 = (states(basis, 10, rng)[rng.permutation(10)[:5]] for _ in range(2))
            a, r = 2 * rng.normal(size=(5, d_a)), rng.normal(size=5)
            end, on = rng.random(5) < 0.2, rng.random(5) < 0.8
            cells, cells2 = fast.encode(s), fast.encode(s2)
            check(fast.update(cells, a, r, cells2, end, on),
                  ref.update_sparse(slow, cells, a, r, cells2, end, on, in_order))
        for name in ("theta", "w", "v", "updates"):
            check(getattr(fast, name), getattr(slow, name))
        assert np.isfinite(fast.w).all() and np.abs(fast.theta).max() > 0
        assert (fast.updates > 3).any()


def test_the_compiled_update_refuses_features_outside_the_basis():
    ag = pair(BASES[0], 1, True, 0)[0]
    good, bad = ag.encode(np.zeros((5, 1))), (np.full((5, 2), 6), np.ones((5, 2)))
    args = (np.zeros((5, 1)), np.zeros(5))
    for cells, cells2 in ((bad, good), (good, bad)):
        with pytest.raises(IndexError, match="outside the basis"):
            ag.update(cells, *args, cells2, np.zeros(5, bool), np.ones(5, bool))


def test_the_compiled_update_adds_twice_a_feature_activated_twice():
    """As np.add.at: a state whose active features repeat one moves it twice."""
    fast, slow = pair(TileBasis((0.0,), (1.0,), (4,), 2), 1, True, 0)
    cells = (np.tile([[0, 0, 3]], (5, 1)), np.full((5, 3), 0.5))
    for ag in (fast, slow):
        ag.w[:, [0, 3]] = 0.2
    args = (np.ones((5, 1)), np.ones(5), cells, np.zeros(5, bool), np.ones(5, bool))
    np.testing.assert_array_equal(fast.update(cells, *args),
                                  ref.update_sparse(slow, cells, *args, in_order=True))
    np.testing.assert_array_equal(fast.theta, slow.theta)
    np.testing.assert_array_equal(fast.w, slow.w)
    np.testing.assert_array_equal(fast.v, slow.v)


@pytest.mark.parametrize("resistance", [0.0, 3.0])
def test_the_compiled_arm_step_gives_the_numpy_bits(resistance):
    """Random, boundary, NaN and infinite states and forces, and states that reach the
    goal: the same bytes as the numpy dynamics and outcome."""
    env = make_env("arm", resistance=resistance, goal=0.1017)
    rng = np.random.default_rng(0)
    n = 4000
    s = rng.uniform([-0.03, -0.6], [0.16, 0.6], (n, 2))
    s[: n // 4] = rng.uniform([env.goal - 0.006, -0.012], [env.goal + 0.006, 0.012],
                              (n // 4, 2))  # near the goal: some terminate
    s[-4:] = [[np.nan, 0.0], [0.0, np.inf], [env.x_max, env.xdot_max],
              [env.x_min, -env.xdot_max]]
    a = rng.uniform(-1.2, 1.2, (n, 1))
    a[:8:2], a[-3:] = np.nan, [[1.0], [1.0], [-1.0]]
    s2 = env.dynamics(s, a)
    with np.errstate(invalid="ignore"):  # NaN forces
        assert s2.tobytes() == ref.arm_dynamics(env, s, a).tobytes()
    reward, terminated = env.outcome(s, a, s2)
    ref_reward, ref_terminated = ref.arm_outcome(env, s2)
    assert reward.tobytes() == ref_reward.tobytes() and terminated.dtype == bool
    np.testing.assert_array_equal(terminated, ref_terminated)
    assert 0 < terminated.sum() < n and np.isnan(s2).any()


def test_tile_coded_learning_is_deterministic():
    """Same seed, same bytes: the compiled loops add no nondeterminism."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    params = LearnParams(learners=3, cycles=2, eval_episodes=2, final_episodes=2,
                         basis="tiles", bins=(6, 6), tilings=4)
    a, b = (learn(env, params, np.random.default_rng(7)) for _ in range(2))
    for x, y in ((a.theta_final, b.theta_final), (a.critic_final["v"], b.critic_final["v"]),
                 (a.mean_return, b.mean_return), (a.learn_steps, b.learn_steps)):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()


def test_the_step_bookkeeping_is_the_numpy_one():
    from armrl.envs.core import advance

    rng = np.random.default_rng(0)
    for n in (1, 20, 200):
        elapsed = rng.integers(0, 12, n)
        done, terminated = rng.random(n) < 0.3, rng.random(n) < 0.3
        want_elapsed, want_done = elapsed.copy(), done.copy()
        want_truncated = ref.step_bookkeeping(want_elapsed, terminated, 10, want_done)
        truncated = np.empty(n, dtype=bool)
        advance(elapsed, terminated, 10, done, truncated)
        np.testing.assert_array_equal(elapsed, want_elapsed)
        np.testing.assert_array_equal(truncated, want_truncated)
        np.testing.assert_array_equal(done, want_done)

