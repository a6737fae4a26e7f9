import pytest

from armrl.errors import ParameterError
from armrl.trees import CRITERIA, ForestParams, TreeParams
from armrl.trees.params import CRITERION_NAMES, tree_params_from_dict


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("criterion", "mse"),
        ("split", "quaternary"),
        ("splitter", "worst"),
        ("max_depth", -1),
        ("max_depth", 2.5),
        ("min_samples_split", 1),
        ("min_samples_leaf", 0),
        ("thresholds", "all"),
        ("max_candidates", 0),
        ("max_features", 0),
        ("delta", -1.0),
        ("delta", (0.1, 0.0)),
        ("delta_scale", 0.0),
        ("sigma_floor", -1.0),
        ("min_samples_leaf", True),
    ],
)
def test_bad_values_name_their_field(field, value):
    with pytest.raises(ParameterError, match=f"TreeParams: parameter '{field}'"):
        TreeParams(**{field: value})


def test_forest_params_and_round_trip():
    with pytest.raises(ParameterError, match="n_estimators"):
        ForestParams(n_estimators=0)
    assert ForestParams(tree={"criterion": "r2"}).tree == TreeParams(criterion="r2")
    with pytest.raises(ParameterError, match="parameter 'tree'"):
        ForestParams(tree="sse")
    with pytest.raises(ParameterError, match="parameter 'depth'"):
        ForestParams(tree={"depth": 3})
    p = TreeParams(criterion="log_cdf", delta=(0.1, 0.2), max_depth=3)
    assert tree_params_from_dict(p.to_dict()) == p
    with pytest.raises(ParameterError, match="unknown"):
        tree_params_from_dict({"depth": 3})


def test_registry_covers_every_criterion_name():
    assert tuple(CRITERIA) == CRITERION_NAMES


def test_a_threshold_set_with_the_random_splitter_is_an_error():
    with pytest.raises(ParameterError, match="no effect with splitter 'random'"):
        TreeParams(splitter="random", thresholds="bins")
