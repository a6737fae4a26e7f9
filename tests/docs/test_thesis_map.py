"""docs/thesis_map.md: every thesis algorithm and reproduced result points at code that exists."""

import ast
import importlib
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MAP = (REPO / "docs" / "thesis_map.md").read_text()
ROWS = [line for line in MAP.splitlines()
        if line.startswith("| ") and "---" not in line and not line.startswith("| thesis |")]
ALGORITHMS = ["3.1", "4.1", "4.2", "4.3", "4.4", "5.1", "5.2", "5.3", "5.4",
              "6.1", "6.2", "6.3", "6.4", "6.5"]
RESULTS = ["Fig. 4.1", "Fig. 4.2", "Fig. 4.3", "Table 5.1", "Table 5.2", "Table 6.1",
           "Table 6.2", "Table 6.3", "Table 6.4", "Fig. 6.1", "Fig. 7.1", "Fig. 7.2",
           "Fig. 7.3", "Fig. 7.4"]
CODE = re.compile(r"`(armrl(?:\.\w+)+):(\w+(?:\.\w+)?)`")
TEST = re.compile(r"`(tests/[\w/]+\.py)(?:::(\w+))?`")
BENCH = re.compile(r"`((?:bench|configs)/[\w/.]+\.(?:py|yaml))`")


def _first_cells():
    return [row.split("|")[1].strip() for row in ROWS]


@pytest.mark.parametrize("number", ALGORITHMS)
def test_every_numbered_algorithm_has_a_row(number):
    assert f"Alg. {number}" in _first_cells(), f"Alg. {number} is not in docs/thesis_map.md"


@pytest.mark.parametrize("name", RESULTS)
def test_every_reproduced_table_and_figure_has_a_row(name):
    assert any(cell.startswith(name) for cell in _first_cells()), name


def test_each_row_names_code():
    for row in ROWS:
        assert CODE.search(row), f"no module:function in: {row}"


@pytest.mark.parametrize(("module", "name"), sorted(set(CODE.findall(MAP))))
def test_each_named_function_exists(module, name):
    obj = importlib.import_module(module)
    for part in name.split("."):
        assert hasattr(obj, part), f"{module}:{name} does not exist"
        obj = getattr(obj, part)


@pytest.mark.parametrize(("path", "test"), sorted(set(TEST.findall(MAP))))
def test_each_named_test_exists(path, test):
    file = REPO / path
    assert file.is_file(), path
    if test:
        names = {n.name for n in ast.walk(ast.parse(file.read_text()))
                 if isinstance(n, ast.FunctionDef)}
        assert test in names, f"{path}::{test} does not exist"


@pytest.mark.parametrize("path", sorted(set(BENCH.findall(MAP))))
def test_each_named_bench_script_or_manifest_exists(path):
    assert (REPO / path).is_file(), path
