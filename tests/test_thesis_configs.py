"""The thesis's reproductions (configs/thesis) learn on the thesis's basis."""

from pathlib import Path

import pytest
import yaml

from armrl.stages import STAGES

THESIS = Path(__file__).resolve().parents[1] / "configs" / "thesis"
LEARNER_STAGES = {name for name, spec in STAGES.items() if "basis" in
                  getattr(spec.params, "__dataclass_fields__", {})}


def test_the_stages_with_a_learner_basis_are_learn_expert_and_fqi():
    assert LEARNER_STAGES == {"learn", "expert", "fqi"}


@pytest.mark.parametrize("path", sorted(THESIS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_thesis_learner_names_the_one_hot_grid(path):
    """The default basis is the domain's (tile coding on the arm); a reproduction of the
    thesis must say ``basis: tabular`` itself (docs/learner.md)."""
    doc = yaml.safe_load(path.read_text())
    for stage in doc["stages"]:
        if stage.get("uses", stage["name"]) in LEARNER_STAGES:
            assert (stage.get("params") or {}).get("basis") == "tabular", stage["name"]


THESIS_MATCHING = {"evidence": "models", "theta_m": "fqi", "bias_critic": False,
                   "w_input": 0.01}


@pytest.mark.parametrize("path", sorted(THESIS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_thesis_transfer_names_the_thesis_matching(path):
    """The defaults match with the Gaussian score and the demonstration evidence, bias
    toward the stored policy and its critic (docs/design.md §10.7, §10.8, §11.4); a
    reproduction of the thesis must say f_CDF, Alg. 6.3's lists, FQI's theta_M and no
    critic biasing itself, and the biasing rate its figures were measured with (w_input
    0.01, armrl's default before the critic was biased too; docs/design.md §11.2)."""
    doc = yaml.safe_load(path.read_text())
    for stage in doc["stages"]:
        params, inputs = stage.get("params") or {}, stage.get("inputs") or {}
        kind = stage.get("uses", stage["name"])
        if kind == "models":
            assert params.get("score") == "f_cdf", stage["name"]
        if kind == "learn" and "library" in inputs:
            assert {k: params.get(k) for k in THESIS_MATCHING} == THESIS_MATCHING, stage["name"]
        if kind == "learn" and "bias" in inputs:
            assert params.get("bias_critic") is False, stage["name"]
            assert params.get("w_input") == 0.01, stage["name"]
