"""Eligibility traces on the COPDAC-Q critic (``trace_decay``, TD(lambda))."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.params import build_params
from armrl.rl.basis import TabularBasis, TileBasis
from armrl.rl.dpg import TRACE_FLOOR, CopdacQ
from armrl.rl.params import DPGParams

GAMMA, LAM, A_W, A_V = 0.9, 0.5, 0.1, 0.2


def agent(basis, n=1, **kw):
    settings = {"gamma": GAMMA, "alpha_theta": 0.0, "alpha_w": A_W, "alpha_v": A_V,
                "trace_decay": LAM, **kw}
    return CopdacQ(basis, n, np.array([-1.0]), np.array([1.0]), **settings)


def step(ag, s, a, r, s2, end=False, active=True):
    n = len(ag.theta)
    return ag.update(ag.encode(np.full((n, 1), s)), np.full((n, 1), a), np.full(n, r),
                     ag.encode(np.full((n, 1), s2)), np.full(n, end), np.full(n, active))


def test_two_steps_by_hand_credit_the_first_cell_with_gamma_lambda():
    """Cells 0 then 1 (of 4): the second step's delta also moves cell 0's v and w,
    through its trace gamma * lambda * phi(s_0)."""
    ag = agent(TabularBasis((0.0,), (1.0,), (4,)))
    ag.v[0, 2] = 1.0
    d1 = step(ag, 0.1, 0.5, -1.0, 0.3)[0]  # cell 0 -> cell 1
    assert d1 == pytest.approx(-1.0)  # v(s') = 0, Q(s, a) = 0
    assert ag.v[0, 0] == pytest.approx(A_V * d1)
    assert ag.w[0, 0, 0] == pytest.approx(A_W * d1 * 0.5)
    d2 = step(ag, 0.3, -0.5, -1.0, 0.6)[0]  # cell 1 -> cell 2 (v = 1)
    assert d2 == pytest.approx(-1.0 + GAMMA * 1.0)
    gl = GAMMA * LAM
    assert ag.v[0, 0] == pytest.approx(A_V * d1 + A_V * d2 * gl)
    assert ag.v[0, 1] == pytest.approx(A_V * d2)
    assert ag.w[0, 0, 0] == pytest.approx(A_W * d1 * 0.5 + A_W * d2 * gl * 0.5)
    assert ag.w[0, 1, 0] == pytest.approx(A_W * d2 * -0.5)
    assert ag.v[0, 3] == 0.0 and ag.v[0, 2] == 1.0  # never visited: untouched


def test_a_new_episode_starts_with_empty_traces():
    ag = agent(TabularBasis((0.0,), (1.0,), (4,)))
    step(ag, 0.1, 0.0, -1.0, 0.3)
    v0 = ag.v[0, 0]
    ag.start_episode()
    ag.v[0, 2] = 1.0
    step(ag, 0.3, 0.0, -1.0, 0.6)
    assert ag.v[0, 0] == v0  # the first episode's cell gets no credit


def test_inactive_learners_and_their_traces_are_untouched():
    ag = agent(TabularBasis((0.0,), (1.0,), (4,)), n=2)
    s = np.array([[0.1], [0.1]])
    ag.update(ag.encode(s), np.zeros((2, 1)), np.array([-1.0, -1.0]), ag.encode(s),
              np.array([False, False]), np.array([True, False]))
    assert ag.v[0, 0] != 0.0 and not ag.v[1].any() and not ag.w[1].any()


def dense_reference(basis, steps, gamma, lam, a_w, a_v):
    """TD(lambda) for v and the compatible w with dense phi(s) (numpy), actor off."""
    F = basis.n_features
    w, v, e_w, e_v = np.zeros(F), np.zeros(F), np.zeros(F), np.zeros(F)
    m = basis.n_active
    for s, a, r, s2, end in steps:
        phi, phi2 = basis.features(s[None])[0], basis.features(s2[None])[0]
        q = a * (phi @ w) + phi @ v  # mu = 0, the actor off: A(s, a) = a phi^T w
        delta = r + gamma * (0.0 if end else phi2 @ v) - q
        e_v, e_w = gamma * lam * e_v, gamma * lam * e_w
        cut = np.abs(e_v) < TRACE_FLOOR  # the compiled traces' floor
        e_v[cut], e_w[cut] = 0.0, 0.0
        e_v, e_w = e_v + phi, e_w + phi * a
        v = v + a_v / m * delta * e_v
        w = w + a_w / m * delta * e_w
    return w, v


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["tabular", "tiles"]),
       st.floats(0.05, 1.0))
def test_the_compiled_traces_equal_dense_td_lambda(seed, kind, lam):
    rng = np.random.default_rng(seed)
    basis = (TabularBasis((0.0, 0.0), (1.0, 1.0), (3, 4)) if kind == "tabular" else
             TileBasis((0.0, 0.0), (1.0, 1.0), (3, 2), tilings=3))
    steps = [(rng.uniform(-0.2, 1.2, 2), rng.uniform(-1, 1), rng.normal(), rng.uniform(0, 1, 2),
              bool(rng.random() < 0.2)) for _ in range(40)]
    ag = CopdacQ(basis, 1, np.array([-1.0]), np.array([1.0]), gamma=0.95, alpha_theta=0.0,
                 alpha_w=0.3, alpha_v=0.4, trace_decay=lam)
    for s, a, r, s2, end in steps:
        ag.update(ag.encode(s[None]), np.array([[a]]), np.array([r]), ag.encode(s2[None]),
                  np.array([end]), np.array([True]))
    w, v = dense_reference(basis, steps, 0.95, lam, 0.3, 0.4)
    np.testing.assert_allclose(ag.w[0, :, 0], w, atol=1e-12)
    np.testing.assert_allclose(ag.v[0], v, atol=1e-12)


def test_trace_decay_is_a_checked_setting():
    env = make_env("arm", resistance=3.0, goal=0.0726)
    assert DPGParams(trace_decay=0.7).resolve(env)["trace_decay"] == 0.7
    assert DPGParams(basis="tabular").resolve(env)["trace_decay"] == 0.0  # the thesis's
    assert DPGParams().resolve(env)["trace_decay"] == 0.7  # the arm's tiles (learner.md)
    assert DPGParams().resolve(make_env("mountaincar"))["trace_decay"] == 0.0
    with pytest.raises(ParameterError, match="trace_decay"):
        build_params(DPGParams, {"trace_decay": 1.5}, "learn")
