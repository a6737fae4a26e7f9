"""Provenance (issue 16 item 1; docs/design.md §3.3): every policy, reward, task model
and library records its domain, and every command that combines artifacts refuses one
of another domain in one line, writing nothing; another task of the same domain is
fine, and an artifact saved before provenance loads with one warning."""

from __future__ import annotations

import json

import pytest

from armrl.io.provenance import mismatch, provenance, same_domain
from tests.reliability.helpers import assert_refused, invoke, tree_digest

TINY_LEARN = ["--learners", 1, "--cycles", 1, "--eval-episodes", 1, "--final-episodes", 1]


def _ok(*args) -> None:
    result = invoke(*args)
    assert result.exit_code == 0, (args, result.output)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """Arm and cart-pole transitions, policies, a cart-pole reward and libraries of both,
    made by the command line once for the module."""
    d = tmp_path_factory.mktemp("prov")
    arm = ["--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792"]
    _ok("sample", *arm, "--n", 200, "--episode-steps", 10, "-o", d / "arm.parquet")
    _ok("sample", "--env", "cartpole", "--n", 200, "-o", d / "cart.parquet")
    _ok("sample", "--env", "cartpole", "--n", 200, "--seed", 1, "-o", d / "cart2.parquet")
    _ok("irl", "--expert", d / "cart2.parquet", "--random", d / "cart.parquet",
        "--max-depth", 1, "-o", d / "cart_reward.joblib")
    _ok("learn", "--env", "cartpole", *TINY_LEARN, "-o", d / "cartlearn")
    _ok("learn", "--env", "arm", "--param", "resistance=0.0", *TINY_LEARN, "-o",
        d / "armlearn")
    _ok("models", "add", d / "armlib", "--samples", d / "arm.parquet", "--max-depth", 1)
    _ok("models", "add", d / "cartlib", "--samples", d / "cart.parquet", "--max-depth", 1)
    return {"d": d, "arm": d / "arm.parquet", "cart": d / "cart.parquet",
            "cart_reward": d / "cart_reward.joblib",
            "cart_policy": d / "cartlearn" / "policy_best.joblib",
            "arm_policy": d / "armlearn" / "policy_best.joblib",
            "armlib": d / "armlib", "cartlib": d / "cartlib"}


ARM = ["--env", "arm", "--param", "resistance=3.0"]
CASES = [
    ("evaluate --policy", ["evaluate", *ARM, "--policy", "{cart_policy}", "--episodes", "1"],
     "policy_best.joblib"),
    ("sample --policy", ["sample", *ARM, "--policy", "{cart_policy}", "-o", "{out}"],
     "policy_best.joblib"),
    ("learn --bias", ["learn", *ARM, "--bias", "{cart_policy}", *map(str, TINY_LEARN),
                      "-o", "{out}"], "policy_best.joblib"),
    ("learn --reward", ["learn", *ARM, "--reward", "{cart_reward}", *map(str, TINY_LEARN),
                        "-o", "{out}"], "cart_reward.joblib"),
    ("learn --models", ["learn", *ARM, "--models", "{cartlib}", *map(str, TINY_LEARN),
                        "-o", "{out}"], "cartlib"),
    ("fqi --reward", ["fqi", "--samples", "{arm}", "--reward", "{cart_reward}", "--n-fqi", "1",
                      "-o", "{out}"], "cart_reward.joblib"),
    ("models add --samples", ["models", "add", "{armlib}", "--samples", "{cart}"],
     "cart.parquet"),
    ("models add --reward", ["models", "add", "{out}", "--samples", "{arm}", "--reward",
                             "{cart_reward}"], "cart_reward.joblib"),
    ("models add --policy", ["models", "add", "{out}", "--samples", "{arm}", "--policy",
                             "{cart_policy}"], "policy_best.joblib"),
    ("models match transition", ["models", "match", "{armlib}", "--samples", "{cart}"],
     "cart.parquet"),
    ("models match reward", ["models", "match", "{armlib}", "--samples", "{cart}", "--kind",
                             "reward"], "cart.parquet"),
]


@pytest.mark.parametrize(("label", "args", "culprit"), CASES, ids=[c[0] for c in CASES])
def test_another_domain_is_refused_in_one_line(made, tmp_path, label, args, culprit):
    files = {**made, "out": tmp_path / "out"}
    before = tree_digest(made["d"])
    line = assert_refused(invoke(*[a.format(**files) for a in args]), culprit)
    assert "'cartpole'" in line and "'arm'" in line, line
    assert tree_digest(made["d"]) == before and not files["out"].exists()


def test_another_task_of_the_same_domain_is_fine(made, tmp_path):
    """A policy of the arm with resistance 0 evaluates and biases on resistance 3 and
    another goal (transfer, Ch. 6); a continuous cart-pole policy on the discrete one."""
    _ok("evaluate", *ARM, "--param", "goal=0.0528", "--policy", made["arm_policy"],
        "--episodes", 1)
    _ok("learn", *ARM, "--bias", made["arm_policy"], *TINY_LEARN, "-o", tmp_path / "o")
    _ok("evaluate", "--env", "cartpole", "--param", "discrete=true", "--param",
        "pole_mass=0.5", "--policy", made["cart_policy"], "--episodes", 1)


def test_outputs_record_their_domain(made):
    side = json.loads(made["arm_policy"].with_name("policy_best.joblib.json").read_text())
    assert side["provenance"] == {"domain": "arm", "env_params": side["provenance"][
        "env_params"], "states": ["x", "xdot"], "actions": ["f"]}
    assert side["provenance"]["env_params"]["resistance"] == 0.0
    reward = json.loads(made["cart_reward"].with_name("cart_reward.joblib.json").read_text())
    assert reward["provenance"]["domain"] == "cartpole"
    index = json.loads((made["armlib"] / "index.json").read_text())
    assert index["provenance"]["domain"] == "arm"
    model = json.loads((made["armlib"] / "arm.transition.joblib.json").read_text())
    assert model["provenance"]["env_params"]["resistance"] == 3.0


def _strip(path, *keys) -> None:
    doc = json.loads(path.read_text())
    for key in keys:
        doc.pop(key, None)
        doc.get("params", {}).pop(key, None)
    path.write_text(json.dumps(doc))


def test_a_policy_saved_before_provenance_loads_with_one_warning(made, tmp_path):
    """The documented rule: no record, no check, one warning naming the file."""
    legacy = tmp_path / "legacy"
    _ok("learn", "--env", "cartpole", *TINY_LEARN, "-o", legacy)
    _strip(legacy / "policy_best.joblib.json", "provenance")
    result = invoke("evaluate", *ARM, "--policy", legacy / "policy_best.joblib",
                    "--episodes", 1)
    assert result.exit_code == 0, result.output
    warned = [ln for ln in result.stderr.splitlines() if ln.startswith("armrl: warning:")]
    assert len(warned) == 1 and "records no domain" in warned[0], result.stderr


def test_a_reward_saved_before_provenance_is_checked_by_its_params(made, tmp_path):
    """irl recorded ``domain`` among a reward's params before provenance: still refused."""
    old = tmp_path / "old.joblib"
    old.write_bytes(made["cart_reward"].read_bytes())
    (tmp_path / "old.joblib.json").write_text(
        made["cart_reward"].with_name("cart_reward.joblib.json").read_text())
    _strip(tmp_path / "old.joblib.json", "provenance")
    assert_refused(invoke("fqi", "--samples", made["arm"], "--reward", old, "--n-fqi", 1,
                          "-o", tmp_path / "out"), "old.joblib", "'cartpole'")


def test_a_library_saved_before_provenance_takes_its_samples_domain(made, tmp_path):
    lib = tmp_path / "lib"
    _ok("models", "add", lib, "--samples", made["arm"], "--max-depth", 1)
    _strip(lib / "index.json", "provenance")
    before = tree_digest(lib)
    assert_refused(invoke("models", "add", lib, "--samples", made["cart"]), "cart.parquet",
                   "'cartpole'")
    assert tree_digest(lib) == before


def test_a_forged_provenance_is_one_line(made, tmp_path):
    policy = tmp_path / "p.joblib"
    policy.write_bytes(made["arm_policy"].read_bytes())
    side = json.loads(made["arm_policy"].with_name("policy_best.joblib.json").read_text())
    (tmp_path / "p.joblib.json").write_text(json.dumps({**side, "provenance": "arm"}))
    assert_refused(invoke("evaluate", *ARM, "--policy", policy, "--episodes", 1),
                   "p.joblib.json", "provenance")


ARM_P = provenance("arm", {"resistance": 0.0}, ["theta", "omega"], ["tau"])


@pytest.mark.parametrize(("other", "same"), [
    (provenance("arm", {"resistance": 3.0, "goal": 0.1}, ["theta", "omega"], ["tau"]), True),
    (provenance("cartpole", {}, ["theta", "omega"], ["tau"]), False),
    (provenance("arm", {}, ["theta"], ["tau"]), False),
    (provenance("arm", {}, ["theta", "omega"], ["a"]), False),
    ({"domain": "arm", "env_params": {}}, True),  # a reward from before: no spaces recorded
    ({"domain": "gym:Pendulum-v1", "env_params": {}}, False),
])
def test_the_rule(other, same):
    assert same_domain(ARM_P, other) is same
    assert (mismatch(ARM_P, other) is None) is same
