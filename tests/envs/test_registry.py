import pytest

from armrl.envs import make_env, parse_param_strings, resolve_params
from armrl.errors import ParameterError


def test_cli_strings_are_converted_by_declared_type():
    params = parse_param_strings(["pole_mass=0.1", "discrete=true"])
    env = make_env("cartpole", **params)
    assert env.pole_mass == 0.1 and env.discrete is True


def test_defaults_are_filled_in():
    assert resolve_params("arm", {}) == {"resistance": 0.0, "goal": 0.0792, "start": "random"}


@pytest.mark.parametrize(("name", "params", "message"), [
    ("arm", {"resistence": 1.0}, "unknown parameter 'resistence'"),
    ("arm", {"resistance": "heavy"}, "'resistance': expected a number"),
    ("arm", {"resistance": -1.0}, "must be >= 0.0"),
    ("arm", {"goal": 2.0}, "must be <= 0.15"),
    ("arm", {"start": "middle"}, "expected one of"),
    ("cartpole", {"discrete": "maybe"}, "expected true or false"),
    ("cartpole", {"pole_mass": True}, "expected a number"),
    ("pendulum", {"g": -1.0}, "must be >= 0.0"),
    ("acrobot", {}, "unknown environment 'acrobot'"),
])
def test_bad_parameters_name_the_field(name, params, message):
    with pytest.raises(ParameterError, match=message):
        make_env(name, **params)


def test_bad_param_string():
    with pytest.raises(ParameterError, match="expected KEY=VALUE"):
        parse_param_strings(["pole_mass"])


def test_describe_envs_lists_every_environment_and_its_parameters():
    from armrl.envs import ENVS, describe_envs

    text = describe_envs()
    for name, entry in ENVS.items():
        assert f"{name}: {entry.help}" in text
        for p in entry.params:
            assert f"    {p.name} ({p.type.__name__}, default {p.default!r}): " in text
    assert text.splitlines()[-1].startswith("gym:<id>:")
