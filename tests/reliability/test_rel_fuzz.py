"""Bounded fuzzing of what ``armrl import``, ``show``, ``fqi`` and ``models`` read
(docs/security.md): a dataset with some bytes changed, cut short, or a metadata value
replaced by any JSON, and a library index with any JSON in it, either read or are
refused in one line naming the file; never a traceback, a hang, a half-written output or
a changed input."""

from __future__ import annotations

import json
import shutil

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.reliability.helpers import invoke, tree_digest

pytest.importorskip("minari")

JSON = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70)
                    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4),
                    max_leaves=8)
FUZZ = settings(max_examples=100, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """Minari datasets in each layout and an imitation folder, made once."""
    from tests.io.helpers import episodes, make_dataset, save_trajectories, trajectories

    root = tmp_path_factory.mktemp("fuzz")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MINARI_DATASETS_PATH", str(root / "minari"))
        for fmt in ("arrow", "hdf5"):
            make_dataset(f"fuzz/{fmt}-v0", episodes(), data_format=fmt)
    save_trajectories(root / "imitation", trajectories(), files=1)
    (root / "transitions").mkdir()
    result = invoke("sample", "--env", "arm", "--n", 60, "-o",
                    root / "transitions" / "t.parquet")
    assert result.exit_code == 0, result.output
    return root


def _copy(pristine, tmp_path, which: str):
    """A fresh copy of one pristine dataset folder, and the files in it."""
    src = pristine / which if which in ("imitation", "transitions") else \
        pristine / "minari" / "fuzz" / f"{which}-v0"
    dst = tmp_path / which
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    return dst, sorted(p for p in dst.rglob("*") if p.is_file())


def _import(folder, tmp_path):
    """``import`` of the dataset (``show`` of a transitions file, then ``fqi`` on it)."""
    if folder.name == "transitions":
        out = tmp_path / "fqi"
        shutil.rmtree(out, ignore_errors=True)
        shown = invoke("show", folder / "t.parquet")
        if shown.exit_code != 0:
            return shown, out
        return invoke("fqi", "--samples", folder / "t.parquet", "--n-init", 1, "--n-fqi", 0,
                      "-o", out), out
    out = tmp_path / "out.parquet"
    out.unlink(missing_ok=True)
    args = ["import", folder, "-o", out] + (["--domain", "gym:Pendulum-v1"]
                                           if folder.name == "imitation" else [])
    return invoke(*args), out


def _reads_or_refuses(result, out, folder, before=None) -> None:
    """Exit 0 with the output written, or exit 2 with one line naming the dataset; the
    dataset's files unchanged either way (``before``: their digests)."""
    if before is not None:
        assert tree_digest(folder) == before
    assert "Traceback" not in result.output, result.output
    if result.exit_code == 0:
        assert out.exists()
        return
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert len(lines) == 1 and lines[0].startswith("armrl: error: "), result.stderr
    assert folder.name in lines[0], lines[0]
    assert not out.exists()


@pytest.mark.slow
@FUZZ
@given(which=st.sampled_from(["arrow", "hdf5", "imitation", "transitions"]),
       pick=st.integers(0, 99),
       spots=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1,
                      max_size=8))
def test_changed_bytes_are_read_or_refused_in_one_line(pristine, tmp_path, which, pick,
                                                       spots):
    folder, files = _copy(pristine, tmp_path, which)
    target = files[pick % len(files)]
    data = bytearray(target.read_bytes())
    for where, byte in spots:
        if data:
            data[min(int(where * len(data)), len(data) - 1)] = byte
    target.write_bytes(bytes(data))
    before = tree_digest(folder)
    _reads_or_refuses(*_import(folder, tmp_path), folder, before)


@pytest.mark.slow
@FUZZ
@given(which=st.sampled_from(["arrow", "hdf5", "imitation", "transitions"]),
       pick=st.integers(0, 99), keep=st.floats(0.0, 0.99))
def test_files_cut_short_are_refused_in_one_line(pristine, tmp_path, which, pick, keep):
    folder, files = _copy(pristine, tmp_path, which)
    target = files[pick % len(files)]
    data = target.read_bytes()
    target.write_bytes(data[:int(keep * len(data))])
    before = tree_digest(folder)
    _reads_or_refuses(*_import(folder, tmp_path), folder, before)


@pytest.mark.slow
@FUZZ
@given(which=st.sampled_from(["arrow", "hdf5", "imitation"]), path=st.lists(
    st.integers(0, 50), min_size=1, max_size=3), value=JSON)
def test_any_json_in_the_metadata_is_read_or_refused_in_one_line(pristine, tmp_path, which,
                                                                 path, value):
    """One value of ``metadata.json`` (Minari) or ``state.json`` (imitation), picked by
    ``path`` through the nested keys and items, replaced by any JSON value."""
    folder, _ = _copy(pristine, tmp_path, which)
    meta = folder / ("state.json" if which == "imitation" else "data/metadata.json")
    doc = _replace(json.loads(meta.read_text()), path, value)
    meta.write_text(json.dumps(doc))
    before = tree_digest(folder)
    _reads_or_refuses(*_import(folder, tmp_path), folder, before)


def _replace(doc, path, value):
    """``doc`` with the value ``path`` picks through its nested keys and items (taken
    modulo each level's size) replaced by ``value``."""
    node = doc
    for step in path[:-1]:
        if isinstance(node, dict) and node:
            child = node[sorted(node)[step % len(node)]]
        elif isinstance(node, list) and node:
            child = node[step % len(node)]
        else:
            break
        if not isinstance(child, dict | list):
            break
        node = child
    if isinstance(node, dict) and node:
        node[sorted(node)[path[-1] % len(node)]] = value
    elif isinstance(node, list) and node:
        node[path[-1] % len(node)] = value
    return doc


@pytest.fixture(scope="module")
def pristine_library(tmp_path_factory):
    """A library of two transition models and one reward model, and samples to add."""
    root = tmp_path_factory.mktemp("fuzzlib")
    samples = root / "s.parquet"
    assert invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--n", 300,
                  "-o", samples).exit_code == 0
    for name in ("a", "b"):
        result = invoke("models", "add", root / "lib", "--samples", samples, "--reward",
                        "true", "--name", name, "--max-depth", 2)
        assert result.exit_code == 0, result.output
    return root


@pytest.mark.slow
@FUZZ
@given(path=st.lists(st.integers(0, 50), min_size=1, max_size=4), value=JSON,
       command=st.sampled_from(["show", "add"]))
def test_any_json_in_a_library_index_is_read_or_refused_and_never_deletes(
        pristine_library, tmp_path, path, value, command):
    """``models show`` and ``models add`` on a library whose index has one value replaced
    by any JSON: they work, or refuse in one line; no file the pristine index owned is
    removed or changed unless ``add`` succeeded (an eviction under a valid index)."""
    lib = tmp_path / "lib"
    shutil.rmtree(lib, ignore_errors=True)
    shutil.copytree(pristine_library / "lib", lib)
    index = lib / "index.json"
    index.write_text(json.dumps(_replace(json.loads(index.read_text()), path, value)))
    before = tree_digest(lib)
    args = (["models", "show", lib] if command == "show" else
            ["models", "add", lib, "--samples", pristine_library / "s.parquet", "--reward",
             "true", "--name", "c", "--max-depth", 1])
    result = invoke(*args)
    assert "Traceback" not in result.output, result.output
    if result.exit_code == 0 and command == "add":
        return  # a valid index: the add (and any eviction it allows) is the library's own
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armrl: error: "), result.stderr
    assert tree_digest(lib) == before


MANIFEST = {"run": "fz", "seed": 0, "domain": "arm", "artifacts": "artifacts",
            "tasks": [{"name": "t0", "params": {"resistance": 3.0, "goal": 0.0792}}],
            "stages": [{"name": "random", "uses": "sample",
                        "params": {"n": 60, "episode_steps": 10}},
                       {"name": "fqi", "uses": "fqi", "inputs": {"samples": "random.transitions"},
                        "params": {"n_init": 1, "n_fqi": 0}}]}


@pytest.fixture(scope="module")
def pristine_run(tmp_path_factory):
    """A manifest whose two stages have run (their records and outputs on disk)."""
    import yaml

    root = tmp_path_factory.mktemp("fuzzrun")
    (root / "m.yaml").write_text(yaml.safe_dump(MANIFEST, sort_keys=False))
    result = invoke("run", root / "m.yaml")
    assert result.exit_code == 0, result.output
    return root


@pytest.mark.slow
@FUZZ
@given(path=st.lists(st.integers(0, 50), min_size=1, max_size=4), value=JSON,
       command=st.sampled_from(["status", "dry-run", "run"]))
def test_any_value_in_a_manifest_is_run_or_refused_in_one_line(pristine_run, tmp_path, path,
                                                               value, command):
    """One value of the manifest replaced by any JSON value (YAML reads JSON): ``status``,
    ``run --dry-run`` and ``run`` exit 0 or 2 without a traceback; ``status`` and
    ``--dry-run`` refuse in one line and change nothing of the run folder (``run`` may
    print a failed stage's line beside its summary, and rerun what the edit made stale)."""
    run = tmp_path / "run"
    shutil.rmtree(run, ignore_errors=True)
    shutil.copytree(pristine_run, run)
    doc = _replace(json.loads(json.dumps(MANIFEST)), path, value)
    (run / "m.yaml").write_text(json.dumps(doc))
    before = tree_digest(run / "artifacts")
    args = {"status": ["status", run / "m.yaml"],
            "dry-run": ["run", "--dry-run", run / "m.yaml"],
            "run": ["run", "-q", run / "m.yaml"]}[command]
    result = invoke(*args)
    assert "Traceback" not in result.output, result.output
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    if result.exit_code == 2 and command != "run":
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armrl: error: "), result.stderr
        assert tree_digest(run / "artifacts") == before


@pytest.mark.slow
@FUZZ
@given(stage=st.sampled_from(["random", "fqi"]), path=st.lists(st.integers(0, 50),
                                                               min_size=1, max_size=4),
       value=JSON, command=st.sampled_from(["status", "run"]))
def test_any_value_in_a_stage_record_is_read_or_refused(pristine_run, tmp_path, stage, path,
                                                        value, command):
    """One value of a stage's ``stage.json`` replaced by any JSON: ``status`` reports (an
    unreadable or mismatched record makes its stage stale) and ``run`` reruns what is
    stale or refuses in one line; no file outside the run folder is touched."""
    run = tmp_path / "run"
    shutil.rmtree(run, ignore_errors=True)
    shutil.copytree(pristine_run, run)
    record = run / "artifacts" / "fz" / "t0" / stage / "stage.json"
    record.write_text(json.dumps(_replace(json.loads(record.read_text()), path, value)))
    outside = tree_digest(pristine_run)
    args = ["status", run / "m.yaml"] if command == "status" else ["run", "-q", run / "m.yaml"]
    result = invoke(*args)
    assert "Traceback" not in result.output, result.output
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armrl: error: "), result.stderr
    assert tree_digest(pristine_run) == outside


def test_the_pristine_datasets_import(pristine, tmp_path):
    """The fuzzing starts from datasets that read (else every case is a refusal)."""
    for which in ("arrow", "hdf5", "imitation"):
        folder, _ = _copy(pristine, tmp_path, which)
        result, out = _import(folder, tmp_path)
        assert result.exit_code == 0, (which, result.output)
