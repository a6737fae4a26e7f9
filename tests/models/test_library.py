import json

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import InputDataError
from armrl.models import (
    ModelParams,
    NewModel,
    add_models,
    create_library,
    fit_model,
    match,
    matching_matrix,
    open_library,
)
from armrl.rl.rollout import sample_random

P = ModelParams()  # depth-3 linear-Gaussian trees, the thesis's


def arm(k, seed, goal=0.0792, n=800):
    env = make_env("arm", resistance=k, goal=goal)
    return sample_random(env, n, np.random.default_rng(seed))


def new(name, tr, kinds=("transition", "reward")):
    return [NewModel(name, fit_model(tr, kind, P), tr) for kind in kinds]


@pytest.mark.slow
def test_add_then_match_finds_the_same_task(tmp_path):
    lib = create_library(tmp_path / "lib", max_size=5)
    for k in (0.0, 1.5, 3.0):  # the true reward is the same for every resistance
        lib, _ = add_models(lib, new(f"k{k}", arm(k, 1), ("transition",)))
    lib, _ = add_models(lib, new("k1.5", arm(1.5, 1), ("reward",)))
    lib = open_library(tmp_path / "lib")
    assert [e.name for e in lib.entries["transition"]] == ["k0.0", "k1.5", "k3.0"]
    m = matching_matrix(lib, "transition", [arm(k, 2) for k in (0.0, 1.5, 3.0)],
                        ["a", "b", "c"])
    assert m.best == ["k0.0", "k1.5", "k3.0"]
    assert np.all(np.argmax(m.scores, axis=1) == np.arange(3))
    found = match(lib, arm(1.5, 3))
    assert found.key == ("k1.5", "k1.5") and found.transition.n_samples == 800
    assert found.transition_margin >= 0 and found.reward_margin >= 0  # accepted: not below


def test_a_rejected_match_reports_the_negative_margin(tmp_path):
    lib = create_library(tmp_path / "lib")
    lib, _ = add_models(lib, new("k0.0", arm(0.0, 1)))
    found = match(lib, arm(3.0, 2))  # the resistance differs: the transition list rejects
    assert found.key == (None, None) and found.transition_margin < 0
    assert np.isnan(found.reward_margin)  # the reward list is not reached
    model = lib.model(lib.entries["transition"][0])
    assert found.transition_margin == pytest.approx(model.margin(arm(3.0, 2)))


def test_for_a_vouched_source_a_rejecting_reward_list_still_chooses(tmp_path):
    """Same dynamics, another reward: the reward list rejects; for a source whose goal
    demonstration evidence vouched for, the match stands, the reward margin reported."""
    tr = arm(3.0, 1)
    tr.r = make_env("arm", resistance=3.0, goal=0.0792).outcome(tr.s, tr.a, tr.s2)[0]
    lib, _ = add_models(create_library(tmp_path / "lib"), new("src", tr))
    batch = arm(3.0, 2)
    batch.r = 5.0 + batch.s[:, 0]  # a reward unlike the source's
    vetoed = match(lib, batch)
    assert vetoed.key == (None, None) and vetoed.reward_margin < 0
    chosen = match(lib, batch, vouched={"src"})
    assert chosen.key == ("src", "src") and chosen.reward_margin == vetoed.reward_margin
    assert match(lib, batch, vouched={"other"}).key == (None, None)


@pytest.mark.slow
def test_a_full_list_evicts_the_model_most_similar_to_the_new_one(tmp_path):
    lib = create_library(tmp_path / "lib", max_size=2)
    lib, _ = add_models(lib, new("k0.0", arm(0.0, 1), ("transition",)))
    lib, _ = add_models(lib, new("k3.0", arm(3.0, 1), ("transition",)))
    lib, notes = add_models(lib, new("k2.5", arm(2.5, 1), ("transition",)))
    assert [e.name for e in lib.entries["transition"]] == ["k0.0", "k2.5"]
    assert "k2.5 replaces k3.0" in notes[0]
    assert not (tmp_path / "lib" / "k3.0.transition.joblib").exists()


@pytest.mark.slow
def test_a_crash_in_the_middle_of_add_leaves_the_old_library(tmp_path, monkeypatch):
    lib = create_library(tmp_path / "lib")
    lib, _ = add_models(lib, new("k0.0", arm(0.0, 1)))
    before = sorted(p.name for p in (tmp_path / "lib").iterdir())
    import armrl.models.library as library_mod

    def crash(*args, **kwargs):
        raise OSError("killed while writing samples")

    monkeypatch.setattr(library_mod, "write_transitions", crash)
    with pytest.raises(OSError):
        add_models(lib, new("k3.0", arm(3.0, 1)))
    monkeypatch.undo()
    after = open_library(tmp_path / "lib")
    assert [e.name for e in after.entries["transition"]] == ["k0.0"]
    assert sorted(p.name for p in (tmp_path / "lib").iterdir()) == before
    assert [p.name for p in tmp_path.iterdir()] == ["lib"]  # no half-written folder left


def test_a_corrupt_index_is_a_clear_error(tmp_path):
    lib = create_library(tmp_path / "lib")
    add_models(lib, new("k0.0", arm(0.0, 1)))
    index = tmp_path / "lib" / "index.json"
    index.write_text("{not json")
    with pytest.raises(InputDataError, match="corrupt library index"):
        open_library(tmp_path / "lib")
    index.write_text(json.dumps({"schema": 1}))
    with pytest.raises(InputDataError, match=r"corrupt library index: max_size: expected"):
        open_library(tmp_path / "lib")
    with pytest.raises(InputDataError, match="not a model library"):
        open_library(tmp_path / "nothing")


def test_fixed_reward_library_matches_the_transition_model_alone_and_keeps_its_policy(
        tmp_path):
    from armrl.rl.basis import TabularBasis
    from armrl.rl.policies import LinearPolicy, load_policy

    lib = create_library(tmp_path / "lib", fixed_reward=True)
    policy = LinearPolicy(TabularBasis((-0.02, -0.5), (0.15, 0.5), (12, 12)),
                          np.full((144, 1), 0.3))
    tr = arm(3.0, 1)
    lib, _ = add_models(lib, [NewModel("k3.0", fit_model(tr, "transition", P), tr,
                                       policy=policy)])
    found = match(lib, arm(3.0, 2))
    assert found.key == ("k3.0", None)
    # an opaque "policy" artifact to the library; a policy again once loaded
    np.testing.assert_array_equal(load_policy(lib.policy_path(found.transition)).theta,
                                  policy.theta)
    assert match(lib, arm(0.0, 2)).key == (None, None)  # far: rejected


@pytest.mark.slow
def test_a_policy_is_kept_as_an_opaque_policy_artifact_and_carried_over(tmp_path):
    from armrl.io.artifacts import load_artifact

    class Opaque:  # the library only asks for plain data
        def to_data(self):
            return {"type": "anything", "x": np.arange(3)}

    tr = arm(3.0, 1)
    lib = create_library(tmp_path / "lib")
    lib, _ = add_models(lib, [NewModel("a", fit_model(tr, "transition", P), tr,
                                       policy=Opaque())])
    lib, _ = add_models(lib, [NewModel("b", fit_model(tr, "transition", P), tr)])
    a, b = lib.entries["transition"]
    data = load_artifact(lib.policy_path(a), kind="policy").data
    assert data["type"] == "anything" and data["x"].tolist() == [0, 1, 2]
    assert lib.policy_path(b) is None
