"""Item 7: strict YAML.  Duplicate keys, alias bombs and recursive aliases in a manifest
are refused in one line naming the file and the line."""

from __future__ import annotations

import pytest

from armrl.errors import InputDataError
from armrl.io.yamlfile import MAX_EXPANDED_BYTES, MAX_EXPANDED_NODES, load_yaml
from tests.reliability.helpers import assert_refused, invoke

GOOD = """\
run: demo
seed: 0
domain: arm
artifacts: artifacts
tasks:
  - name: a
    params: {resistance: 0.0, goal: 0.0528}
stages:
  - name: random
    uses: sample
    params: {n: 100, episode_steps: 10}
"""

BOMB = "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 10)}]\n" for i in range(1, 7))


@pytest.mark.parametrize(("text", "culprits"), [
    (GOOD.replace("seed: 0\n", "seed: 0\nseed: 1\n"),
     ("line 3:", "duplicate key 'seed'", "first on line 2")),
    (GOOD.replace("{n: 100, episode_steps: 10}", "{n: 100, n: 5}"),
     ("line 11:", "duplicate key 'n'")),
    (GOOD.replace("  - name: a\n", "  - name: a\n    name: b\n"), ("line 7:", "'name'")),
    (GOOD + "description: &b0 [x, x, x, x, x, x, x, x, x, x]\n" + BOMB.replace("l0", "b0"),
     ("aliases expand to more than", "line 16:")),
    (GOOD + "description: &r [1, *r]\n", ("recursive alias", "line 12:")),
    (GOOD.replace("seed: 0", "seed: [0"), ("invalid YAML", "line")),
], ids=["dup-top", "dup-params", "dup-task", "alias-bomb", "recursive-alias", "syntax"])
def test_manifest_yaml_refused_with_file_and_line(tmp_path, text, culprits):
    m = tmp_path / "m.yaml"
    m.write_text(text)
    for command in ("run", "status"):
        line = assert_refused(invoke(command, m), str(m), *culprits)
        assert "line" in line
    assert not (tmp_path / "artifacts").exists() and not (tmp_path / "m.lock").exists()


def test_good_manifest_with_anchors_and_merge_keys_still_loads(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 3\nd: [*b, *b]\n")
    assert load_yaml(m) == {"base": {"x": 1, "y": 2}, "c": {"x": 3, "y": 2},
                            "d": [{"x": 1, "y": 2}] * 2}


def test_expansion_limit_counts_every_use(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("a: &a [" + ", ".join(["0"] * 999) + "]\nb: [" + ", ".join(["*a"] * 101)
                 + "]\n")
    assert 101 * 1000 > MAX_EXPANDED_NODES
    with pytest.raises(InputDataError, match="line 2"):
        load_yaml(m)


def test_few_nodes_standing_for_gigabytes_are_refused_at_the_use_that_crosses(tmp_path):
    """A 1 MB string aliased 20 times: 21 nodes, far under the node bound, but 21 MB of
    text (a 1 MB manifest of such aliases stood for 9.9 GB once hashed)."""
    m = tmp_path / "m.yaml"
    uses = [f"u{i}: *s" for i in range(20)]
    m.write_text("s: &s " + "x" * 2**20 + "\n" + "\n".join(uses) + "\n")
    assert 21 < MAX_EXPANDED_NODES and 21 * 2**20 > MAX_EXPANDED_BYTES
    crossing = MAX_EXPANDED_BYTES // 2**20 + 2  # the line of the use past the bound
    with pytest.raises(InputDataError, match=f"line {crossing}: aliases expand to more than "
                                             f"{MAX_EXPANDED_BYTES:,} characters"):
        load_yaml(m)
    m.write_text("s: &s " + "x" * 2**20 + "\n" + "\n".join(uses[:10]) + "\n")
    assert len(load_yaml(m)["u9"]) == 2**20  # 11 MB: under the bound, loads


def test_every_yaml_reader_uses_the_one_loader():
    """armrl reads YAML in one place (armrl.io.yamlfile): no other module calls PyYAML's
    loaders."""
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "src" / "armrl"
    offenders = [str(p) for p in src.rglob("*.py") if p.name != "yamlfile.py"
                 and any(word in p.read_text() for word in ("yaml.safe_load", "yaml.load(",
                                                            "SafeLoader", "yaml.Loader"))]
    assert offenders == []


def test_json_escapes_of_a_character_beyond_the_bmp_are_joined_and_lone_ones_refused(
        tmp_path):
    """PyYAML reads "\\ud800\\udc00" (JSON's escape of U+10000) as two lone surrogates, which
    no file name holds (found by fuzzing: a UnicodeEncodeError when the run used it)."""
    m = tmp_path / "m.yaml"
    m.write_text('run: "a\\ud800\\udc00"\nk: ["\\ud83d\\ude00"]\n')
    assert load_yaml(m) == {"run": "a\U00010000", "k": ["\U0001F600"]}
    m.write_text('run: "a\\ud800"\n')
    with pytest.raises(InputDataError, match="lone surrogate"):
        load_yaml(m)
    m.write_text('artifacts: "a\\0b"\n')  # a path with a NUL: a ValueError when used
    with pytest.raises(InputDataError, match="a NUL character"):
        load_yaml(m)


def test_a_document_nested_past_the_recursion_limit_is_one_line(tmp_path):
    """Before, 900 nested lists were a RecursionError traceback from PyYAML's composer."""
    m = tmp_path / "m.yaml"
    m.write_text("a: " + "[" * 900 + "]" * 900 + "\n")
    line = assert_refused(invoke("status", m), str(m), "nested too deeply")
    assert "Traceback" not in line
