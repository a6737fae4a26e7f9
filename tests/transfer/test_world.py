
"""The matched model world (armrl.transfer.world): Alg. 6.3 steps 3-5 and §6.4's policy."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.models import ModelParams, NewModel, add_models, create_library, fit_model, match
from armrl.rl.basis import TabularBasis
from armrl.rl.policies import LinearPolicy
from armrl.rl.rollout import sample_random
from armrl.transfer import stored_policy, world_samples

P = ModelParams()


def arm(k, seed, n=800):
    env = make_env("arm", resistance=k, goal=0.0792)
    tr = sample_random(env, n, np.random.default_rng(seed))
    tr.r = env.outcome(tr.s, tr.a, tr.s2)[0]
    return tr


def test_the_world_is_the_matched_transition_samples_labelled_by_the_reward_model(tmp_path):
    source, other = arm(1.5, 1), arm(0.0, 4)
    source.r = np.zeros(len(source.r))  # stored labels the world must not keep
    lib = create_library(tmp_path / "lib")
    lib, _ = add_models(lib, [NewModel("t", fit_model(source, "transition", P), source),
                              NewModel("r", fit_model(other, "reward", P), other)])
    found = match(lib, arm(1.5, 3))
    assert found.key == ("t", "r")
    world = world_samples(lib, found)
    # step 3: the transition model's own samples (not the batch matched, not the reward's)
    np.testing.assert_array_equal(world.s, source.s)
    np.testing.assert_array_equal(world.s2, source.s2)
    # step 4: their rewards are the reward model's predictions on (s, a)
    model = lib.model(found.reward)
    X = np.column_stack([source.s, source.a])[:, list(model.inputs)]
    np.testing.assert_array_equal(world.r, model.tree.predict(X).ravel())
    assert not np.array_equal(world.r, source.r)


@pytest.mark.slow
def test_a_fixed_reward_match_gives_the_stored_policy_or_none(tmp_path):
    tr = arm(3.0, 1)
    policy = LinearPolicy(TabularBasis((-0.02, -0.5), (0.15, 0.5), (12, 12)),
                          np.full((144, 1), 0.3))
    lib = create_library(tmp_path / "lib", fixed_reward=True)
    lib, _ = add_models(lib, [NewModel("kept", fit_model(tr, "transition", P), tr,
                                       policy=policy),
                              NewModel("bare", fit_model(tr, "transition", P), tr)])
    kept, bare = lib.entries["transition"]
    back = stored_policy(lib, kept)
    assert isinstance(back, LinearPolicy) and back.basis == policy.basis
    np.testing.assert_array_equal(back.theta, policy.theta)
    assert stored_policy(lib, bare) is None
