"""A library index is data (issue 16 item 5): names that would lead out of the folder,
a list holding another kind's entry and a non-numeric size are one-line errors."""

import json
import re

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import InputDataError
from armrl.models import ModelParams, NewModel, add_models, create_library, fit_model, open_library
from armrl.rl.rollout import sample_random


@pytest.fixture
def library(tmp_path):
    tr = sample_random(make_env("arm", resistance=3.0, goal=0.0792), 300,
                       np.random.default_rng(0))
    lib, _ = add_models(create_library(tmp_path / "lib"),
                        [NewModel("a", fit_model(tr, "transition", ModelParams(max_depth=1)),
                                  tr)])
    return lib.folder


def edit(folder, change):
    path = folder / "index.json"
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(("label", "change", "message"), [
    ("escaping name", lambda d: d["lists"]["transition"][0].update(name="../../x"),
     "lists.transition[0].name: '../../x' is not a safe name"),
    ("absolute name", lambda d: d["lists"]["transition"][0].update(name="/etc/passwd"),
     "lists.transition[0].name: '/etc/passwd' is not a safe name"),
    ("number as name", lambda d: d["lists"]["transition"][0].update(name=3),
     "lists.transition[0].name: 3 is not a safe name"),
    ("kind of another list", lambda d: d["lists"]["transition"][0].update(kind="reward"),
     "lists.transition[0].kind: 'reward' in the transition list"),
    ("size in words", lambda d: d["max_size"].update(transition="ten"),
     "corrupt library index"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_a_forged_index_is_a_one_line_error_naming_the_field(library, label, change, message):
    path = edit(library, change)
    with pytest.raises(InputDataError, match="^" + str(path).replace(".", r"\.")) as err:
        open_library(library)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_the_cli_reports_a_forged_index_in_one_line(library):
    from click.testing import CliRunner

    from armrl.cli import cli

    edit(library, lambda d: d["lists"]["transition"][0].update(name="../../x"))
    out = CliRunner().invoke(cli, ["models", "show", str(library)])
    assert out.exit_code == 2 and out.stderr.count("\n") == 1
    assert out.stderr.startswith("armrl: error: ") and "'../../x' is not a safe name" in out.stderr


@pytest.mark.parametrize(("label", "change", "message"), [
    ("negative size", lambda d: d["max_size"].update(transition=-1),
     "max_size.transition: expected an integer >= 1, got -1"),
    ("zero size", lambda d: d["max_size"].update(reward=0),
     "max_size.reward: expected an integer >= 1, got 0"),
    ("fractional size", lambda d: d["max_size"].update(transition=2.5),
     "max_size.transition: expected an integer >= 1, got 2.5"),
    ("boolean size", lambda d: d["max_size"].update(transition=True),
     "max_size.transition: expected an integer >= 1, got True"),
    ("null list", lambda d: d["lists"].update(transition=None),
     "lists.transition: expected a list, got None"),
    ("listed twice", lambda d: d["lists"]["transition"].append(d["lists"]["transition"][0]),
     "lists.transition: lists 'a' twice"),
    ("more than its size", lambda d: d["max_size"].update(transition=1) or d["lists"][
        "transition"].append({**d["lists"]["transition"][0], "name": "b"}),
     "lists.transition: 2 models, more than its max_size 1"),
    ("entry of another shape", lambda d: d["lists"]["transition"][0].update(n_samples="300"),
     "lists.transition[0].n_samples: expected int, got '300'"),
    ("a list, not an object", lambda d: d.clear() or d.update({"x": [1]}),
     "schema: expected an integer"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_an_impossible_index_is_refused_and_nothing_is_evicted(library, label, change,
                                                                message):
    """Before, a max_size of -1 made `models add` evict and delete the existing model (the
    list was 'full'); now every impossible index is refused in one line, and the models
    and the index stay as they were."""
    from tests.reliability.helpers import assert_refused, invoke, tree_digest

    path = edit(library, change)
    with pytest.raises(InputDataError, match=re.escape(message)) as err:
        open_library(library)
    assert str(err.value).startswith(f"{path}: corrupt library index") or "schema" in str(
        err.value)
    before = tree_digest(library)
    samples = library.parent / "s.parquet"
    assert invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--n", 300, "-o",
                  samples).exit_code == 0
    assert_refused(invoke("models", "add", library, "--samples", samples, "--name", "new",
                          "--kind", "transition"), str(path))
    assert tree_digest(library) == before


def test_a_file_the_index_does_not_own_is_never_deleted(library):
    """An update swaps in a whole new folder: a user's file inside the library's folder
    would vanish with the old one, so `models add` refuses it and changes nothing."""
    from tests.reliability.helpers import assert_refused, invoke, tree_digest

    (library / "notes.txt").write_text("mine")
    before = tree_digest(library)
    samples = library.parent / "s.parquet"
    assert invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--n", 300, "-o",
                  samples).exit_code == 0
    assert_refused(invoke("models", "add", library, "--samples", samples, "--name", "new",
                          "--kind", "transition"), "notes.txt", "move it out")
    assert tree_digest(library) == before
