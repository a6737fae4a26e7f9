"""A library index is data (issue 16 item 5): names that would lead out of the folder,
a list holding another kind's entry and a non-numeric size are one-line errors."""

import json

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
