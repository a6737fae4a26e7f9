"""Safe names: what may become a file or folder name."""

import pytest

from armrl.io.names import is_safe_name


@pytest.mark.parametrize("name", ["k3.0_g0.0792", "a", "Task-1", "0"])
def test_plain_names_are_safe(name):
    assert is_safe_name(name)


@pytest.mark.parametrize("name", ["", ".", "..", ".hidden", "a/b", "../x", "a\\b", "a\n",
                                  "a b", None, 3])
def test_path_tricks_and_non_strings_are_not(name):
    assert not is_safe_name(name)  # "a\n" passed the old re.match("^...$") check
