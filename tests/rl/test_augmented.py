"""The model-augmented learner's lambda schedule across matches (armrl.rl.augmented)."""

import numpy as np
import pytest

import armrl.rl.augmented as augmented
from armrl.envs import make_env
from armrl.models.library import Entry
from armrl.models.matching import Match
from armrl.rl.basis import TabularBasis
from armrl.rl.biasing import Biasing, lambda_schedule
from armrl.rl.fqi import FQIParams

W_IN, W_DECAY = 0.1, 0.01


def scripted(monkeypatch, keys):
    """An Augmentation of one learner whose matching returns ``keys`` in turn (None: a
    rejection), each matched pair solved to its own constant theta_M (cached)."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    basis = TabularBasis((-0.02, -0.5), (0.15, 0.5), (3, 3))
    aug = augmented.Augmentation(env, library=None, basis=basis,
                                 biasing=Biasing(1, W_IN, W_DECAY), fqi=FQIParams(),
                                 schedule=("every", 10), rng=np.random.default_rng(0))
    thetas = {}
    for key in keys:
        if key is not None:
            thetas.setdefault((key, "r"), np.full((basis.n_features, 1), float(len(thetas))))
    aug.cache.update(thetas)
    answers = iter(keys)

    def fake_match(lib, batch, with_samples=True):
        key = next(answers)
        if key is None:
            return Match(None, None)
        return Match(Entry(key, "transition", 10), Entry("r", "reward", 10))

    monkeypatch.setattr(augmented, "match", fake_match)
    return aug


def run_steps(aug, n):
    """``n`` learning steps of the one learner: observe, then the biasing step."""
    d_s = len(aug.env.state_names)
    theta = np.zeros((1, aug.basis.n_features, 1))
    lams = []
    for _ in range(n):
        one = np.ones(1, bool)
        aug.observe(np.zeros((1, d_s)), np.zeros((1, 1)), np.zeros(1), np.zeros((1, d_s)),
                    np.zeros(1, bool), one)
        lams.append(float(aug.biasing.apply(theta, one)[0]))
    return np.array(lams)


def test_a_new_match_restarts_lambda_and_a_returning_one_resumes(monkeypatch):
    # matching at steps 10, 20, 30, 40, 50: A, rejected, A again, B (new), A again
    aug = scripted(monkeypatch, ["A", None, "A", "B", "A"])
    lams = run_steps(aug, 59)
    step = np.arange(1, 60)
    expect = np.zeros(59)
    a1, a2, a3 = (step >= 10) & (step < 20), (step >= 30) & (step < 40), step >= 50
    b = (step >= 40) & (step < 50)
    # A: first chosen at step 10, its lambda at step t is lambda_(t - 10 + 1) ...
    for part in (a1, a2, a3):
        expect[part] = lambda_schedule(step[part] - 10 + 1, W_IN, W_DECAY)
    expect[b] = lambda_schedule(step[b] - 40 + 1, W_IN, W_DECAY)  # ... B is new: from 1
    np.testing.assert_allclose(lams, expect)
    assert lams[:9].sum() == 0 and lams[19:29].sum() == 0  # none before, none while rejected
    assert lams[29] < W_IN and lams[39] == pytest.approx(W_IN)


def test_the_log_gives_the_lambda_of_the_next_step(monkeypatch):
    aug = scripted(monkeypatch, ["A", None, "A"])
    lams = run_steps(aug, 31)
    log = aug.log
    assert log["biasing"] == [True, False, True]
    assert log["lambda"][0] == pytest.approx(lams[9]) and log["lambda"][1] == 0.0
    assert log["lambda"][2] == pytest.approx(lams[29])


def test_own_reward_labels_the_matched_samples_and_solves_once_per_transition(monkeypatch):
    from armrl.io.transitions import Transitions
    from armrl.rl.policies import LinearPolicy

    env = make_env("arm", resistance=3.0, goal=0.0726)
    basis = TabularBasis((-0.02, -0.5), (0.15, 0.5), (3, 3))
    s = np.random.default_rng(0).uniform(size=(6, 2))
    stored = Transitions(episode=np.zeros(6), step=np.arange(6), s=s, a=np.zeros((6, 1)),
                         s2=s, r=np.full(6, np.nan), terminated=np.zeros(6, bool),
                         truncated=np.zeros(6, bool), state_names=env.state_names,
                         action_names=env.action_names)

    class Lib:  # only the stored samples: the reward model must not be used
        def samples(self, entry):
            return stored

    labels = []

    def fake_fqi(samples, env, params, rng, reward=None):
        labels.append(reward)
        return type("R", (), {"pi_tabular": LinearPolicy(basis, np.ones((9, 1)))})()

    monkeypatch.setattr(augmented, "fitted_q_iteration", fake_fqi)
    aug = augmented.Augmentation(env, library=Lib(), basis=basis, biasing=Biasing(1, 0.1, 0.0),
                                 fqi=FQIParams(), schedule=("every", 10),
                                 rng=np.random.default_rng(0),
                                 own_reward=lambda tr: 10 * tr.s[:, 0])
    for reward_model in ("r1", "r2"):  # another reward model: the same own-reward world
        theta = aug._solve(Match(Entry("A", "transition", 6), Entry(reward_model, "reward", 6)))
        assert theta.shape == (9, 1)
    assert len(labels) == 1 and np.allclose(labels[0], 10 * s[:, 0])
    assert list(aug.cache) == [("A", "own")]
