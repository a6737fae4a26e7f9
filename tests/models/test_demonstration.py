"""The demonstration list: where a task's demonstrations end (docs/design.md §10.8)."""

import numpy as np
import pytest

from armrl.errors import InputDataError
from armrl.io.transitions import Transitions
from armrl.models import (
    NewModel,
    add_models,
    admissible_sources,
    create_library,
    demonstration_evidence,
    end_states,
    fit_demonstration_model,
    matching_matrix,
    open_library,
)
from armrl.models.demonstration import DemonstrationModel
from tests.straight_demos import episodes


def test_end_states_are_the_terminations_or_else_each_episodes_last_state():
    tr = episodes([0.05, 0.07])
    np.testing.assert_allclose(end_states(tr)[:, 0], [0.05, 0.07])
    untermed = episodes([0.05, 0.07], terminate=False)
    np.testing.assert_allclose(end_states(untermed)[:, 0], [0.05, 0.07])
    assert len(end_states(untermed, episode_ends=False)) == 0  # a learner's: no evidence


def test_a_demonstration_model_by_hand():
    """Ends 0.09 and 0.11, from 0: mean 0.10; sd 0.01, below the floor 0.1 x the x range
    0.11 = 0.011, which binds; xdot is always 0 (range 0, taken as 1): floor 0.1."""
    model = fit_demonstration_model(episodes([0.09, 0.11]), end_floor=0.1, end_radius=2.0)
    assert model.mean == pytest.approx((0.10, 0.0))
    assert model.sd == pytest.approx((0.011, 0.1))
    score, margin = model.assess(episodes([0.10 + 0.011 * 1.5]))  # 1.5 floored sds away
    assert score == pytest.approx(-1.5) and margin == pytest.approx(0.5)
    assert model.assess(episodes([0.10 + 0.011 * 3]))[1] == pytest.approx(-1.0)
    # the batch's median end state counts: one stray episode of three does not reject
    assert model.assess(episodes([0.10, 0.10, 0.30]))[1] == pytest.approx(2.0)
    again = DemonstrationModel.from_data(model.to_data())
    assert again == model


def test_it_separates_two_experts_with_different_goals():
    """Two synthetic experts (noisy stops around 0.0726 and 0.1017): each accepts fresh
    demonstrations of its own goal and rejects the other's."""
    rng = np.random.default_rng(0)
    demos = {g: [episodes(g + 0.002 * rng.normal(size=10)) for _ in range(2)]
             for g in (0.0726, 0.1017)}
    models = {g: fit_demonstration_model(d[0], 0.1, 2.0) for g, d in demos.items()}
    for g, model in models.items():
        for h, d in demos.items():
            margin = model.assess(d[1])[1]
            assert (margin >= 0) is (g == h), (g, h, margin)


def test_a_demonstration_batch_needs_an_episode():
    empty = Transitions(episode=np.zeros(0), step=np.zeros(0), s=np.zeros((0, 2)),
                        a=np.zeros((0, 1)), s2=np.zeros((0, 2)), r=np.zeros(0),
                        terminated=np.zeros(0, bool), truncated=np.zeros(0, bool),
                        state_names=("x", "xdot"), action_names=("f",))
    with pytest.raises(InputDataError, match="at least one"):
        fit_demonstration_model(empty, 0.1, 2.0)


@pytest.fixture
def library(tmp_path):
    """Two sources with transition and demonstration models, ending at 0.05 and 0.10."""
    from armrl.models import ModelParams, fit_model

    new = []
    for name, end in (("near", 0.05), ("far", 0.10)):
        demos = episodes([end - 0.001, end + 0.001], steps=30)
        new += [NewModel(name, fit_model(demos, "transition", ModelParams(model="lg")), demos),
                NewModel(name, fit_demonstration_model(demos, 0.1, 2.0), demos)]
    lib, notes = add_models(create_library(tmp_path / "lib"), new)
    assert "demonstration list: added far (2/10)" in notes
    return lib


def test_the_library_keeps_and_reopens_its_demonstration_list(library):
    again = open_library(library.folder)
    assert [e.name for e in again.entries["demonstration"]] == ["near", "far"]
    assert isinstance(again.model(again.entries["demonstration"][0]), DemonstrationModel)
    m = matching_matrix(again, "demonstration", [episodes([0.05]), episodes([0.10])],
                        ["a", "b"])
    assert m.best == ["near", "far"] and m.margins.shape == (2, 2)


def test_evidence_admits_only_the_sources_it_does_not_reject(library):
    here = demonstration_evidence(library, end_states(episodes([0.05, 0.051])))
    assert here["near"][1] > 0 > here["far"][1]
    assert admissible_sources(library, here) == {"near"}
    assert admissible_sources(library) == {"near", "far"}  # no evidence: no veto
    assert demonstration_evidence(library, np.empty((0, 2))) == {}


def test_an_index_written_before_the_demonstration_list_reads_as_empty(library):
    import json

    path = library.folder / "index.json"
    doc = json.loads(path.read_text())
    del doc["lists"]["demonstration"], doc["max_size"]["demonstration"]
    path.write_text(json.dumps(doc))
    old = open_library(library.folder)
    assert old.entries["demonstration"] == [] and old.max_size["demonstration"] == 10
