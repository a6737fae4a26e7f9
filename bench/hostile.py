"""A sweep of bad and hostile inputs over every armrl command (issue 16's acceptance).

Run by hand, not in CI (about 10 minutes on 2 cores)::

    PYTHONPATH=src python bench/hostile.py            # every case
    PYTHONPATH=src python bench/hostile.py --only yaml --keep /tmp/hostile

Each case runs ``python -m armrl ...`` in a subprocess (the armrl of this repository:
``PYTHONPATH`` is set to its ``src``) on small synthetic data that armrl makes itself
(``synth-logs``, ``preprocess``, ``sample``, ``irl``, ``learn``, ``fqi``, ``models add``,
``run``), after an optional ``prep`` that makes the hostile input inside the case's
folder.  What is expected of a refusal (``docs/security.md``, tests/reliability/):

* a non-zero exit code (the one given, where there is one: 2 bad input, 3 busy);
* exactly one line on stderr, ``armrl: error: ...``, naming the culprit (file or
  option); no traceback;
* no output left behind (the case folder holds what it held, nothing more) and the
  inputs unchanged (the shared fixtures' bytes).

A case classifies as **held** (all of the above), **failed** (exit 0 where a refusal was
expected, a traceback, a hang past the timeout, an input changed or an output left) or
**doubtful** (refused without a traceback, but the line does not name the culprit or
stderr is more than one line).  Cases expected to succeed (``expect="ok"``: a policy of
another arm task, ``show`` of a planted pickle without ``--load``) hold when they exit 0
and their own check passes.  Permission cases cannot be shown as root (root reads and
writes a mode-000 file): run as root they are listed as ``not shown (root)``.  The
disk-full cases mount a 256 KiB tmpfs (filled but for 16 KiB); where mounting is
refused they are listed as ``not shown (no tmpfs)``.  ``-o /dev/full`` needs the device:
where it is absent, ``-o /dev/full`` is an ordinary new file, so the case is listed as
``not shown (no /dev/full)``.  Plain cases run two at a time (``-j``); they share the
fixtures read-only, so a case that changed them would be seen by its neighbour too.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import importlib.util
import io
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import yaml

SRC = Path(__file__).resolve().parents[1] / "src"
TIMEOUT_S = 120
ARM = ["--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792"]
TINY = ["--learners", "1", "--cycles", "1", "--eval-episodes", "1", "--final-episodes", "1"]
Prep = Callable[[Path, Path], None]  # (case folder, fixtures folder)


@dataclass
class Case:
    """One hostile input: the command (``{name}``: a fixture file, ``{case}``: the
    case's folder, ``{out}``: an output path inside it), what its refusal must name,
    and how to make the input."""

    label: str
    argv: list[str]
    culprits: tuple[str, ...] = ()
    code: int | None = None
    prep: Prep | None = None
    expect: str = "refuse"
    check: Callable[[Path], str | None] | None = None  # extra check: None, or what failed
    needs: str = ""  # "non-root" (a permission case), "tmpfs" (disk full), a package
    runner: Callable[[Case, Path, dict], tuple[int, str]] | None = None


@dataclass
class Outcome:
    case: Case
    verdict: str
    why: str = ""
    seconds: float = 0.0
    line: str = ""


@dataclass
class Sweep:
    fixtures: Path
    env: dict = field(default_factory=dict)


def armrl(*args: str) -> list[str]:
    return [sys.executable, "-m", "armrl", *args]


def run_armrl(args: list[str], env: dict, cwd: Path, timeout: float = TIMEOUT_S
              ) -> tuple[int, str]:
    """(exit code, stderr) of one armrl command; exit -9 with 'timeout' on a hang."""
    try:
        done = subprocess.run(armrl(*args), env=env, cwd=cwd, capture_output=True, text=True,
                              timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return -9, f"timeout after {timeout:.0f} s"
    return done.returncode, done.stderr


def digest(folder: Path) -> dict[str, str]:
    """Every file (and link) under ``folder`` and its content hash."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[str(p.relative_to(folder))] = "link:" + os.readlink(p)
        elif p.is_file():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
        elif p.is_dir():
            out[str(p.relative_to(folder)) + "/"] = "dir"
    return out


# --------------------------------------------------------------------------- fixtures

def make_fixtures(folder: Path, env: dict) -> None:
    """Small files of both domains, made by armrl itself."""
    steps = [
        ["synth-logs", "--goals", "0.0792", "--resistances", "3.0", "--trials", "2",
         "--subjects", "1", "-o", "raw"],
        ["preprocess", "raw", "-o", "demos.parquet"],
        ["sample", *ARM, "--n", "300", "--episode-steps", "10", "-o", "arm.parquet"],
        ["sample", "--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.05",
         "--n", "300", "--episode-steps", "10", "-o", "arm_far.parquet"],
        ["sample", "--env", "cartpole", "--n", "200", "-o", "cart.parquet"],
        ["sample", "--env", "cartpole", "--n", "200", "--seed", "1", "-o", "cart2.parquet"],
        ["irl", "--expert", "demos.parquet", "--random", "arm.parquet", "--max-depth", "2",
         "-o", "reward.joblib"],
        ["irl", "--expert", "cart2.parquet", "--random", "cart.parquet", "--max-depth", "1",
         "-o", "cart_reward.joblib"],
        ["learn", *ARM, *TINY, "-o", "armlearn"],
        ["learn", "--env", "arm", "--param", "resistance=0.0", *TINY, "-o", "armlearn0"],
        ["learn", "--env", "cartpole", *TINY, "-o", "cartlearn"],
        ["fqi", "--samples", "arm.parquet", "--n-fqi", "1", "--max-depth", "3", "-o", "fqi"],
        ["models", "add", "lib", "--samples", "arm.parquet", "--max-depth", "1",
         "--expert", "demos.parquet"],
        ["models", "add", "cartlib", "--samples", "cart.parquet", "--max-depth", "1"],
    ]
    (folder / "m.yaml").write_text(yaml.safe_dump(tiny_manifest(), sort_keys=False))
    steps.append(["run", "-q", "m.yaml"])
    (folder / "victim.txt").write_text("a user's file, not armrl's\n")
    (folder / "userdir").mkdir()
    (folder / "userdir" / "notes.txt").write_text("a user's folder\n")
    for args in steps:
        code, err = run_armrl(args, env, folder, timeout=600)
        if code != 0:
            raise SystemExit(f"fixture step failed: armrl {' '.join(args)}\n{err}")


def tiny_manifest(**changes) -> dict:
    doc = {"run": "tiny", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "t0", "params": {"resistance": 3.0, "goal": 0.0792}}],
           "stages": [{"name": "random", "uses": "sample",
                       "params": {"n": 200, "episode_steps": 10}},
                      {"name": "learn", "uses": "learn",
                       "params": {"learners": 1, "cycles": 2, "eval_episodes": 1,
                                  "final_episodes": 1}}]}
    doc.update(changes)
    return doc


# --------------------------------------------------------------------------- preps

def write(name: str, text: str | bytes) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        target = case / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            target.write_bytes(text)
        else:
            target.write_text(text.replace("{fx}", str(fx)))
    return prep


def manifest(doc_or_text: dict | str, name: str = "m.yaml") -> Prep:
    text = doc_or_text if isinstance(doc_or_text, str) else yaml.safe_dump(
        doc_or_text, sort_keys=False)
    return write(name, text)


def parquet_edit(source: str, name: str, edit: Callable[[pa.Table], pa.Table]) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        pq.write_table(edit(pq.read_table(fx / source)), case / name)
    return prep


def with_meta(key: str, value: str) -> Callable[[pa.Table], pa.Table]:
    """The transitions' schema metadata ``armrl.<key>`` set to ``value``."""
    def edit(table: pa.Table) -> pa.Table:
        meta = dict(table.schema.metadata or {})
        meta[f"armrl.{key}".encode()] = value.encode()  # the domain is stored raw
        return table.replace_schema_metadata(meta)
    return edit


def set_column(name: str, value: float) -> Callable[[pa.Table], pa.Table]:
    def edit(table: pa.Table) -> pa.Table:
        i = table.schema.get_field_index(name)
        col = table.column(name).to_numpy().copy()
        col[0] = value
        return table.set_column(i, name, pa.array(col))
    return edit


def artifact_copy(source: str, name: str, sidecar: Callable[[dict], dict] | None = None,
                  payload: bytes | None = None) -> Prep:
    """A copy of a fixture artifact, its sidecar edited or its payload replaced (the
    sidecar's sha256 then matching the new payload: a forgery, not corruption)."""
    def prep(case: Path, fx: Path) -> None:
        data = payload if payload is not None else (fx / source).read_bytes()
        (case / name).write_bytes(data)
        meta = json.loads((fx / (source + ".json")).read_text())
        if payload is not None:
            meta["sha256"] = hashlib.sha256(data).hexdigest()
        if sidecar is not None:
            meta = sidecar(meta)
        (case / (name + ".json")).write_text(json.dumps(meta))
    return prep


class _Plant:
    """Unpickling this writes the file PLANTED beside the current directory."""

    def __reduce__(self):
        return (open, ("PLANTED", "w"))


def planted_pickle() -> bytes:
    return pickle.dumps({"kind": "policy", "data": _Plant()})


def copy_tree(source: str, name: str, edit: Callable[[Path], None] | None = None) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        shutil.copytree(fx / source, case / name, symlinks=True)
        if edit is not None:
            edit(case / name)
    return prep


def index_edit(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def edit(lib: Path) -> None:
        doc = json.loads((lib / "index.json").read_text())
        change(doc)
        (lib / "index.json").write_text(json.dumps(doc))
    return edit


def trials_edit(change: Callable[[str], str]) -> Callable[[Path], None]:
    def edit(raw: Path) -> None:
        path = raw / "trials.csv"
        path.write_text(change(path.read_text()))
    return edit


def _trials(raw: Path) -> list[dict]:
    return list(csv.DictReader(io.StringIO((raw / "trials.csv").read_text())))


def first_trial_file(raw: Path) -> str:
    return _trials(raw)[0]["file"]


def set_first_trial(column: str, value: str) -> Callable[[Path], None]:
    """trials.csv with ``column`` of its first trial set to ``value``."""
    def edit(raw: Path) -> None:
        rows = _trials(raw)
        rows[0][column] = value
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        (raw / "trials.csv").write_text(text.getvalue())
    return edit


def replace_first_file(new: str) -> Callable[[Path], None]:
    return set_first_trial("file", new)


def symlink_first_file(target: str) -> Callable[[Path], None]:
    def edit(raw: Path) -> None:
        name = first_trial_file(raw)
        (raw / name).unlink()
        (raw / name).symlink_to(target)
    return edit


def chain(*preps: Prep) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        for p in preps:
            p(case, fx)
    return prep


def fifo(name: str) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        os.mkfifo(case / name)
    return prep


def symlink(name: str, target: str) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        (case / name).symlink_to(target.replace("{fx}", str(fx)))
    return prep


def chmod(name: str, mode: int, source: str | None = None) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        if source is not None:
            shutil.copy(fx / source, case / name)
        else:
            (case / name).mkdir(exist_ok=True)
        os.chmod(case / name, mode)
    return prep


def stage_record_edit(text: str) -> Prep:
    def prep(case: Path, fx: Path) -> None:
        shutil.copytree(fx / "artifacts", case / "artifacts")
        shutil.copy(fx / "m.yaml", case / "m.yaml")
        record = next((case / "artifacts").rglob("stage.json"))
        record.write_text(text)
    return prep


# --------------------------------------------------------------------------- special runners

def run_concurrent_runs(case: Case, folder: Path, env: dict) -> tuple[int, str]:
    """Two ``armrl run`` of one manifest at once: one runs, the other is refused with
    exit 3 naming the holder (or both run, one after the other, with the same bytes)."""
    (folder / "m.yaml").write_text(yaml.safe_dump(tiny_manifest(), sort_keys=False))
    procs = [subprocess.Popen(armrl("run", "-q", "m.yaml"), env=env, cwd=folder,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=TIMEOUT_S), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    if codes == [0, 3]:
        return 3, next(e for c, e in results if c == 3)
    return codes[-1], "\n".join(e for _, e in results) + f"\n(exit codes {codes})"


def run_concurrent_adds(case: Case, folder: Path, env: dict) -> tuple[int, str]:
    """Two ``models add`` on one library at once: both succeed and both models are kept."""
    fx = Path(env["HOSTILE_FIXTURES"])
    procs = [subprocess.Popen(armrl("models", "add", "lib", "--samples",
                                    str(fx / "arm.parquet"), "--max-depth", "1",
                                    "--name", f"m{i}"), env=env, cwd=folder,
                              stderr=subprocess.PIPE, text=True) for i in range(2)]
    codes = [p.wait(timeout=TIMEOUT_S) for p in procs]
    errs = [p.stderr.read() for p in procs]
    index = json.loads((folder / "lib" / "index.json").read_text())
    names = sorted(e["name"] for e in index["lists"]["transition"])
    if codes == [0, 0] and names == ["m0", "m1"]:
        return 0, ""
    return 1, f"exit codes {codes}, transition list {names}: {' '.join(errs)}"


def run_kill_then_rerun(case: Case, folder: Path, env: dict) -> tuple[int, str]:
    """kill -9 of a manifest run part-way, then a rerun: same bytes as the fixtures'
    uninterrupted run (timings.json aside)."""
    fx = Path(env["HOSTILE_FIXTURES"])
    (folder / "m.yaml").write_text((fx / "m.yaml").read_text())
    proc = subprocess.Popen(armrl("run", "-q", "m.yaml"), env=env, cwd=folder,
                            start_new_session=True)
    time.sleep(float(case.argv[0]))
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    code, err = run_armrl(["run", "-q", "m.yaml"], env, folder)
    if code != 0:
        return 1, f"rerun failed: {err}"
    mine = {k: v for k, v in digest(folder / "artifacts").items()
            if not k.endswith("timings.json")}
    theirs = {k: v for k, v in digest(fx / "artifacts").items()
              if not k.endswith("timings.json")}
    if mine != theirs:
        diff = sorted(set(mine.items()) ^ set(theirs.items()))
        return 1, f"differs from an uninterrupted run in {len(diff)} entries, e.g. {diff[0]}"
    return 0, ""


def run_garbage_scheduler(case: Case, folder: Path, env: dict) -> tuple[int, str]:
    """``armrl run --backend dask --scheduler`` a TCP server that writes first (a proxy, a
    web server's banner): Dask reads its bytes as a frame length of exabytes."""
    import socketserver
    import threading

    class Greeter(socketserver.BaseRequestHandler):
        def handle(self):
            self.request.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4)

    (folder / "m.yaml").write_text(yaml.safe_dump(tiny_manifest(), sort_keys=False))
    with socketserver.ThreadingTCPServer(("127.0.0.1", 0), Greeter) as server:
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            return run_armrl(["run", "m.yaml", "--jobs", "2", "--backend", "dask",
                              "--scheduler", f"tcp://127.0.0.1:{server.server_address[1]}"],
                             {**env, "ARMRL_DASK_TIMEOUT": "2s"}, folder)
        finally:
            server.shutdown()


def run_disk_full(case: Case, folder: Path, env: dict) -> tuple[int, str]:
    """The command with ``{out}`` on a 256 KiB tmpfs."""
    mnt = folder / "mnt"
    mnt.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                          capture_output=True)
    if done.returncode != 0:
        return -1, "no tmpfs"
    try:  # the disk filled but for 16 KiB, so that every case's output cannot fit
        (mnt / "filler").write_bytes(b"\0" * (240 * 1024))
        args = [a.replace("{out}", str(mnt / "out")) for a in case.argv]
        code, err = run_armrl(expand(args, Path(env["HOSTILE_FIXTURES"]), folder), env, folder)
        left = sorted(p.name for p in mnt.iterdir() if p.name != "filler")
        if left and code != 0:
            err += f"\n(left on the full disk: {left})"
        return code, err
    finally:
        subprocess.run(["umount", str(mnt)], check=False)
        mnt.rmdir()


# --------------------------------------------------------------------------- checks

def no_file(name: str) -> Callable[[Path], str | None]:
    def check(case: Path) -> str | None:
        return f"{name} was created (code ran)" if (case / name).exists() else None
    return check


def regular_file(name: str) -> Callable[[Path], str | None]:
    def check(case: Path) -> str | None:
        path = case / name
        return None if path.is_file() and not path.is_symlink() else f"{name} not replaced"
    return check


# --------------------------------------------------------------------------- the cases

def option_cases() -> list[Case]:
    """Bad values of options, per command."""
    out = "{out}"
    sample = ["sample", *ARM, "-o", out]
    learn = ["learn", *ARM, *TINY, "-o", out]
    fqi = ["fqi", "--samples", "{arm.parquet}", "--n-fqi", "1", "-o", out]
    irl = ["irl", "--expert", "{demos.parquet}", "--random", "{arm.parquet}", "-o", out]
    evaluate = ["evaluate", *ARM, "--policy", "{armlearn/policy_best.joblib}"]
    synth = ["synth-logs", "--trials", "1", "--subjects", "1", "-o", out]
    pre = ["preprocess", "{raw}", "-o", out]
    add = ["models", "add", out, "--samples", "{arm.parquet}"]
    cases = []
    bad = [
        (sample, "--n", ["0", "-5", "abc", "1e10", "10000000000000", "nan", ""]),
        (sample, "--seed", ["-1", "abc", "1.5"]),
        (sample, "--episode-steps", ["0", "-1", "x"]),
        (sample, "--start", ["nowhere"]),
        (learn, "--learners", ["0", "-1", "two"]),
        (learn, "--cycles", ["0", "inf"]),
        (learn, "--alpha-theta", ["inf", "nan", "-1"]),
        (learn, "--gamma", ["1.5", "-0.1", "nan"]),
        (learn, "--basis", ["nosuch"]),
        (learn, "--bins", ["abc", "0"]),
        (learn, "--reward", ["nosuch.joblib"]),
        (fqi, "--gamma", ["2", "inf"]),
        (fqi, "--n-fqi", ["-3"]),
        (fqi, "--max-depth", ["0", "x"]),
        (fqi, "--jobs", ["0", "abc"]),
        (fqi, "--reward", ["nosuch.joblib", "falsy"]),
        (irl, "--algorithm", ["nosuch"]),
        (irl, "--gamma", ["1.01", "nan"]),
        (irl, "--max-depth", ["-1"]),
        (irl, "--min-leaf", ["0"]),
        (irl, "--screen", ["-1", "many"]),
        (irl, "--score-q", ["logit"]),
        (evaluate, "--episodes", ["0", "-2", "many"]),
        (evaluate, "--start", ["moon"]),
        (synth, "--trials", ["0", "x"]),
        (synth, "--goals", ["abc", "inf", ""]),
        (synth, "--resistances", ["nan"]),
        (synth, "--format", ["xml"]),
        (synth, "--sample-rate", ["0", "-1000"]),
        (pre, "--window", ["0", "-3"]),
        (pre, "--rate", ["0", "333"]),
        (pre, "--on-error", ["ignore"]),
        (pre, "--split-by", ["nosuch"]),
        (add, "--kind", ["everything"]),
        (add, "--max-size", ["0", "ten"]),
        (add, "--max-depth", ["-1"]),
        (add, "--screen", ["-4"]),
        (fqi, "--n-init", ["1000000000000"]),
        (fqi, "--split-search", ["sorted"]),
        (learn, "--eval-episodes", ["10000000000"]),
        (learn, "--final-episodes", ["10000000000"]),
        (learn, "--box-low", ["-inf,0"]),
    ]
    for base, option, values in bad:
        for value in values:
            culprit = (value,) if option == "--reward" else (option,)  # a file: named
            cases.append(Case(f"{base[0] if base[0] != 'models' else 'models add'} {option} "
                              f"{value!r}", [*base, option, value], culprit))
    params = [("resistance=inf", "resistance"), ("resistance=nan", "resistance"),
              ("goal=abc", "goal"), ("nosuch=1", "nosuch"), ("resistance", "resistance"),
              ("goal=-1e400", "goal")]
    for command in (["sample", "--env", "arm", "-o", out], ["learn", "--env", "arm", *TINY,
                                                            "-o", out]):
        for value, culprit in params[:4] if command[0] == "learn" else params:
            cases.append(Case(f"{command[0]} --param {value}", [*command, "--param", value],
                              (culprit,)))
    cases += [Case("fqi --split-search hist --split ternary",
                   [*fqi, "--split-search", "hist", "--split", "ternary"], ("--split",)),
              Case("fqi --split-search hist --ensemble 3",
                   [*fqi, "--split-search", "hist", "--ensemble", "3"], ("--ensemble",))]
    for goal, culprit in (("0.06", "goal"), ("0.06,0.5", "y = 0.5"), ("0.06,0,0,0", "goal"),
                          ("0.3,0", "x = 0.3"), ("0.06,nan", "goal")):
        cases.append(Case(f"sample --env reach --param goal={goal}",
                          ["sample", "--env", "reach", "--param", f"goal={goal}", "-o", out],
                          (culprit,)))
    for env in ("nosuch", "gym:NoSuchEnv-v9", ""):
        cases.append(Case(f"sample --env {env!r}", ["sample", "--env", env, "-o", out],
                          (env or "--env",)))
    cases.append(Case("learn diverging (--alpha-w 1e6 --alpha-theta 10)",
                      ["learn", *ARM, "--learners", "2", "--cycles", "3", "--eval-episodes",
                       "1", "--final-episodes", "1", "--alpha-w", "1e6", "--alpha-theta",
                       "10", "-o", out], ("alpha",)))
    return cases


def file_cases() -> list[Case]:
    """Missing, empty, forged, special and foreign files as inputs."""
    out = "{out}"
    zero = parquet_edit("arm.parquet", "zero.parquet", lambda t: t.slice(0, 0))
    nan_state = parquet_edit("arm.parquet", "nan.parquet", set_column("s_x", float("nan")))
    inf_action = parquet_edit("arm.parquet", "inf.parquet", set_column("a_f", float("inf")))
    nodrop = parquet_edit("arm.parquet", "nocol.parquet", lambda t: t.drop(["s_x"]))
    gymmod = parquet_edit("arm.parquet", "gym.parquet", with_meta("domain", "gym:os:system"))
    nodomain = parquet_edit("arm.parquet", "unknown.parquet", with_meta("domain", "nosuch"))
    text = write("text.parquet", "not a parquet file\n")
    trunc = write("trunc.parquet", b"PAR1" + b"\0" * 100)
    planted = artifact_copy("armlearn/policy_best.joblib", "planted.joblib",
                            payload=planted_pickle())
    garbage = artifact_copy("armlearn/policy_best.joblib", "garbage.joblib",
                            payload=os.urandom(256))
    nosidecar = write("lone.joblib", (b"\x80\x04N."))
    badhash = artifact_copy("armlearn/policy_best.joblib", "badhash.joblib",
                            sidecar=lambda m: {**m, "sha256": "0" * 64})
    wrongkind = artifact_copy("armlearn/policy_best.joblib", "kind.joblib",
                              sidecar=lambda m: {**m, "kind": "reward"})
    schema = artifact_copy("armlearn/policy_best.joblib", "schema.joblib",
                           sidecar=lambda m: {**m, "schema_version": 99})
    forged_prov = artifact_copy("armlearn/policy_best.joblib", "prov.joblib",
                                sidecar=lambda m: {**m, "provenance": "arm"})
    side_text = chain(artifact_copy("armlearn/policy_best.joblib", "side.joblib"),
                      write("side.joblib.json", "{not json"))
    cases = []
    readers = {
        "fqi --samples": lambda f: ["fqi", "--samples", f, "--n-fqi", "1", "-o", out],
        "irl --expert": lambda f: ["irl", "--expert", f, "--random", "{arm.parquet}", "-o",
                                   out],
        "models add --samples": lambda f: ["models", "add", out, "--samples", f],
        "models match --samples": lambda f: ["models", "match", "{lib}", "--samples", f],
        "show": lambda f: ["show", f],
    }
    parquet_inputs = [("missing file", None, "{case}/missing.parquet", "missing.parquet"),
                      ("zero rows", zero, "{case}/zero.parquet", "zero.parquet"),
                      ("NaN state", nan_state, "{case}/nan.parquet", "nan.parquet"),
                      ("inf action", inf_action, "{case}/inf.parquet", "inf.parquet"),
                      ("column missing", nodrop, "{case}/nocol.parquet", "nocol.parquet"),
                      ("gym:module domain in metadata", gymmod, "{case}/gym.parquet",
                       "gym.parquet"),
                      ("unknown domain", nodomain, "{case}/unknown.parquet",
                       "unknown.parquet"),
                      ("text file", text, "{case}/text.parquet", "text.parquet"),
                      ("truncated", trunc, "{case}/trunc.parquet", "trunc.parquet"),
                      ("a folder", None, "{raw}", "raw")]
    for reader, make in readers.items():
        for label, prep, path, culprit in parquet_inputs:
            if reader == "show" and label in ("NaN state", "inf action", "column missing"):
                continue
            ok = reader == "show" and label in ("zero rows", "unknown domain")  # describes
            cases.append(Case(f"{reader}: {label}", make(path), (culprit,), prep=prep,
                              expect="ok" if ok else "refuse"))
    cases += [
        Case("fqi --samples /dev/null", ["fqi", "--samples", "/dev/null", "-o", out],
             ("/dev/null",)),
        Case("fqi --samples FIFO (would block)", ["fqi", "--samples", "{case}/pipe.parquet",
                                                  "-o", out], ("pipe.parquet",),
             prep=fifo("pipe.parquet")),
    ]
    policies = [("missing", None, "{case}/none.joblib", "none.joblib"),
                ("random payload, hash matching", garbage, "{case}/garbage.joblib",
                 "garbage.joblib"),
                ("no sidecar", nosidecar, "{case}/lone.joblib", "lone.joblib"),
                ("hash mismatch", badhash, "{case}/badhash.joblib", "badhash.joblib"),
                ("wrong kind", wrongkind, "{case}/kind.joblib", "kind.joblib"),
                ("newer schema", schema, "{case}/schema.joblib", "schema.joblib"),
                ("forged provenance", forged_prov, "{case}/prov.joblib", "prov.joblib"),
                ("sidecar not JSON", side_text, "{case}/side.joblib", "side.joblib"),
                ("a transitions file", None, "{arm.parquet}", "arm.parquet"),
                ("cart-pole policy", None, "{cartlearn/policy_best.joblib}", "cartpole")]
    users = {"evaluate --policy": lambda f: ["evaluate", *ARM, "--policy", f],
             "sample --policy": lambda f: ["sample", *ARM, "--policy", f, "-o", out],
             "learn --bias": lambda f: ["learn", *ARM, *TINY, "--bias", f, "-o", out]}
    for user, make in users.items():
        for label, prep, path, culprit in policies:
            cases.append(Case(f"{user}: {label}", make(path), (culprit,), prep=prep))
    cases += [
        Case("show: planted pickle (no --load)", ["show", "{case}/planted.joblib"],
             expect="ok", prep=planted, check=no_file("PLANTED")),
        Case("show: random payload", ["show", "{case}/garbage.joblib", "--load"],
             ("garbage.joblib",), prep=garbage),
        Case("show: hash mismatch", ["show", "{case}/badhash.joblib"], ("badhash.joblib",),
             prep=badhash),
        Case("learn --reward cart-pole reward", ["learn", *ARM, *TINY, "--reward",
                                                 "{cart_reward.joblib}", "-o", out],
             ("cart_reward.joblib", "'cartpole'")),
        Case("fqi --reward cart-pole reward", ["fqi", "--samples", "{arm.parquet}",
                                               "--reward", "{cart_reward.joblib}", "-o", out],
             ("cart_reward.joblib", "'cartpole'")),
        Case("fqi --reward a policy", ["fqi", "--samples", "{arm.parquet}", "--reward",
                                       "{armlearn/policy_best.joblib}", "-o", out],
             ("policy_best.joblib",)),
        Case("models add: cart-pole samples into an arm library",
             ["models", "add", "{case}/lib", "--samples", "{cart.parquet}"],
             ("cart.parquet", "'cartpole'"), prep=copy_tree("lib", "lib")),
        Case("models add: arm and cart-pole samples joined",
             ["models", "add", out, "--samples", "{arm.parquet}", "--samples",
              "{cart.parquet}"], ("cart.parquet",)),
        Case("models match: cart-pole samples", ["models", "match", "{lib}", "--samples",
                                                 "{cart.parquet}"], ("cart.parquet",)),
        Case("learn --models cart-pole library", ["learn", *ARM, *TINY, "--models",
                                                  "{cartlib}", "-o", out], ("cartlib",)),
        Case("irl: expert cart-pole, random arm", ["irl", "--expert", "{cart.parquet}",
                                                   "--random", "{arm.parquet}", "-o", out],
             ("cart.parquet",)),
        Case("irl: expert = random", ["irl", "--expert", "{arm.parquet}", "--random",
                                      "{arm.parquet}", "-o", out], ("arm.parquet",)),
        Case("evaluate: policy of another arm task (fine)",
             ["evaluate", *ARM, "--episodes", "1", "--policy",
              "{armlearn0/policy_best.joblib}"], expect="ok"),
        Case("evaluate: continuous cart-pole policy on discrete (fine)",
             ["evaluate", "--env", "cartpole", "--param", "discrete=true", "--episodes", "1",
              "--policy", "{cartlearn/policy_best.joblib}"], expect="ok"),
    ]
    return cases


def library_cases() -> list[Case]:
    def lib_case(label: str, change: Callable[[dict], None], culprit: str,
                 command: str = "show") -> Case:
        argv = (["models", "show", "{case}/lib"] if command == "show" else
                ["models", "match", "{case}/lib", "--samples", "{arm.parquet}"] if
                command == "match" else
                ["models", "add", "{case}/lib", "--samples", "{arm.parquet}", "--name", "n2"])
        return Case(f"models {command}: index {label}", argv, (culprit,),
                    prep=copy_tree("lib", "lib", index_edit(change)))

    def set_name(doc: dict, name) -> None:
        doc["lists"]["transition"][0]["name"] = name

    cases = [
        lib_case("entry ../../x", lambda d: set_name(d, "../../x"), "../../x"),
        lib_case("entry /etc/passwd", lambda d: set_name(d, "/etc/passwd"), "name"),
        lib_case("entry name a number", lambda d: set_name(d, 7), "name"),
        lib_case("max_size 'ten'", lambda d: d["max_size"].update(transition="ten"),
                 "index.json"),
        lib_case("schema 99", lambda d: d.update(schema=99), "schema"),
        lib_case("no lists", lambda d: d.pop("lists"), "lists"),
        lib_case("forged provenance", lambda d: d.update(provenance=[1]), "provenance",
                 "match"),
        lib_case("entry ../../x (add)", lambda d: set_name(d, "../../x"), "../../x", "add"),
        lib_case("kind mismatch", lambda d: d["lists"]["transition"][0].update(kind="reward"),
                 "kind", "match"),
        Case("models show: not a library", ["models", "show", "{userdir}"], ("userdir",)),
        Case("models show: missing", ["models", "show", "{case}/nolib"], ("nolib",)),
        Case("models show: index not JSON", ["models", "show", "{case}/lib"], ("index.json",),
             prep=copy_tree("lib", "lib", lambda p: (p / "index.json").write_text("{"))),
        Case("models show: model file deleted", ["models", "show", "{case}/lib"],
             ("arm.transition.joblib",),
             prep=copy_tree("lib", "lib",
                            lambda p: (p / "arm.transition.joblib").unlink())),
        Case("models add: into a user's folder", ["models", "add", "{case}/userdir",
                                                  "--samples", "{arm.parquet}"],
             ("userdir",), prep=copy_tree("userdir", "userdir")),
        Case("models add: same name twice", ["models", "add", "{case}/lib", "--samples",
                                             "{arm.parquet}", "--name", "arm"], ("arm",),
             prep=copy_tree("lib", "lib")),
        Case("models add: unsafe --name", ["models", "add", "{out}", "--samples",
                                           "{arm.parquet}", "--name", "../evil"],
             ("../evil",)),
        Case("models match: empty reward list", ["models", "match", "{cartlib}", "--samples",
                                                 "{cart.parquet}", "--kind", "demonstration",
                                                 "--expert", "{cart.parquet}"],
             ("demonstration",)),
    ]
    return cases


def raw_log_cases() -> list[Case]:
    pre = ["preprocess", "{case}/raw", "-o", "{out}"]
    return [
        Case("preprocess: trials.csv names ../../etc/passwd", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", replace_first_file("../../../../etc/passwd"))),
        Case("preprocess: trials.csv names /etc/passwd", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", replace_first_file("/etc/passwd"))),
        Case("preprocess: trial file a symlink out", pre, ("raw",),
             prep=copy_tree("raw", "raw", symlink_first_file("/etc/passwd"))),
        Case("preprocess: trial file missing", pre, ("raw",),
             prep=copy_tree("raw", "raw", replace_first_file("gone.csv"))),
        Case("preprocess: empty trials.csv", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", trials_edit(lambda t: ""))),
        Case("preprocess: header only", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", trials_edit(lambda t: t.splitlines()[0] + "\n"))),
        Case("preprocess: goal column text", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", set_first_trial("goal", "far"))),
        Case("preprocess: no trials.csv", pre, ("trials.csv",),
             prep=copy_tree("raw", "raw", lambda p: (p / "trials.csv").unlink())),
        Case("preprocess: RAW is a file", ["preprocess", "{arm.parquet}", "-o", "{out}"],
             ("arm.parquet",)),
        Case("preprocess --split-by -o a user's folder",
             ["preprocess", "{raw}", "--split-by", "goal", "-o", "{case}/userdir"],
             ("userdir",), prep=copy_tree("userdir", "userdir")),
        Case("synth-logs -o a user's folder", ["synth-logs", "--trials", "1", "--subjects",
                                               "1", "-o", "{case}/userdir"], ("userdir",),
             prep=copy_tree("userdir", "userdir")),
    ]


def output_cases() -> list[Case]:
    sample = ["sample", *ARM, "--n", "50"]
    return [
        Case("irl -o onto its --expert", ["irl", "--expert", "{case}/e.parquet", "--random",
                                          "{arm.parquet}", "-o", "{case}/e.parquet"],
             ("e.parquet",), prep=lambda c, fx: shutil.copy(fx / "demos.parquet",
                                                             c / "e.parquet")),
        Case("fqi -o the folder holding --samples", ["fqi", "--samples", "{case}/d/a.parquet",
                                                     "-o", "{case}/d"], ("a.parquet",),
             prep=lambda c, fx: ((c / "d").mkdir(), shutil.copy(fx / "arm.parquet",
                                                                  c / "d" / "a.parquet"))),
        Case("sample -o /dev/full", [*sample, "-o", "/dev/full"], ("/dev/full",),
             needs="/dev/full"),
        Case("sample -o /dev/null", [*sample, "-o", "/dev/null"], ("/dev/null",)),
        Case("sample -o a FIFO", [*sample, "-o", "{case}/p.parquet"], ("p.parquet",),
             prep=fifo("p.parquet")),
        Case("learn -o a user's folder", ["learn", *ARM, *TINY, "-o", "{case}/userdir"],
             ("userdir",), prep=copy_tree("userdir", "userdir")),
        Case("learn -o an existing file", ["learn", *ARM, *TINY, "-o", "{case}/f.txt"],
             ("f.txt",), prep=write("f.txt", "x")),
        Case("sample -o a folder", [*sample, "-o", "{case}/adir"], ("adir",),
             prep=lambda c, fx: (c / "adir").mkdir()),
        Case("sample -o under a file", [*sample, "-o", "{case}/f.txt/x.parquet"], ("f.txt",),
             prep=write("f.txt", "x")),
        Case("sample -o a dangling symlink into /proc (the link is replaced)",
             [*sample, "-o", "{case}/l.parquet"], expect="ok",
             prep=symlink("l.parquet", "/proc/nosuch/x"), check=regular_file("l.parquet")),
        Case("sample -o read-only folder", [*sample, "-o", "{case}/ro/x.parquet"],
             ("ro",), prep=chmod("ro", 0o500), needs="non-root"),
        Case("evaluate --policy mode 000", ["evaluate", *ARM, "--policy", "{case}/p.joblib"],
             ("p.joblib",), prep=chain(artifact_copy("armlearn/policy_best.joblib",
                                                     "p.joblib"), chmod("p.joblib", 0)),
             needs="non-root"),
        Case("fqi --samples mode 000", ["fqi", "--samples", "{case}/a.parquet", "-o",
                                        "{out}"], ("a.parquet",),
             prep=chmod("a.parquet", 0, "arm.parquet"), needs="non-root"),
        Case("fqi --samples of two tasks (goals 0.0792 and 0.05)",
             ["fqi", "--samples", "{arm.parquet}", "--samples", "{arm_far.parquet}", "-o",
              "{out}"], ("arm_far.parquet", "goal", "cannot be joined")),
        Case("export --root a regular file", ["export", "{arm.parquet}", "--dataset-id",
                                               "ab/x-v0", "--root", "{case}/f.txt"],
             ("f.txt", "not a folder"), prep=write("f.txt", "x"), needs="minari"),
        Case("run --scheduler a server that is not Dask's", [], ("Dask's protocol",),
             needs="distributed", runner=run_garbage_scheduler),
        Case("sample on a full disk", ["sample", *ARM, "--n", "20000", "-o", "{out}"],
             ("no space left",), needs="tmpfs", runner=run_disk_full),
        Case("learn -o on a full disk", ["learn", *ARM, *TINY, "-o", "{out}"],
             ("no space left",), needs="tmpfs", runner=run_disk_full),
        Case("synth-logs on a full disk", ["synth-logs", "--trials", "3", "-o", "{out}"],
             ("no space left",), needs="tmpfs", runner=run_disk_full),
    ]


def manifest_cases() -> list[Case]:
    base = tiny_manifest()
    dup = yaml.safe_dump(base, sort_keys=False).replace("seed: 0\n", "seed: 0\nseed: 1\n")
    bomb = ("a: &a [x, x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
            "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c]\n"
            "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: [*e, *e, *e, *e, *e, *e, *e]\n")

    def with_stage(**changes) -> dict:
        doc = tiny_manifest()
        doc["stages"][0] = {**doc["stages"][0], **changes}
        return doc

    def with_task(**changes) -> dict:
        doc = tiny_manifest()
        doc["tasks"][0] = {**doc["tasks"][0], **changes}
        return doc

    run = ["run", "{case}/m.yaml"]
    docs = [
        ("duplicate key seed", dup, "line"),
        ("alias bomb", bomb, "alias"),
        ("alias bomb of bytes (a 1 MiB string, 20 uses)",
         "s: &s " + "x" * 2**20 + "\n" + "".join(f"u{i}: *s\n" for i in range(20)),
         "characters"),
        ("not a mapping", "- 1\n- 2\n", "m.yaml"),
        ("YAML syntax error", "run: [unclosed\n", "m.yaml"),
        ("empty file", "", "m.yaml"),
        ("python object tag", "run: !!python/object/apply:os.system [echo hi]\n", "m.yaml"),
        ("unknown top key", tiny_manifest(colour="red"), "colour"),
        ("domain gym:os:system", tiny_manifest(domain="gym:os:system"), "gym"),
        ("domain unknown", tiny_manifest(domain="moon"), "moon"),
        ("seed -1", tiny_manifest(seed=-1), "seed"),
        ("seed 'zero'", tiny_manifest(seed="zero"), "seed"),
        ("run name ../x", tiny_manifest(run="../x"), "../x"),
        ("artifacts a file", tiny_manifest(artifacts="f.txt"), "f.txt"),
        ("task name with /", with_task(name="a/b"), "a/b"),
        ("task param resistance .inf", with_task(params={"resistance": float("inf")}),
         "resistance"),
        ("task param unknown", with_task(params={"colour": 1}), "colour"),
        ("stage uses unknown", with_stage(uses="nosuch"), "nosuch"),
        ("stage param n -1", with_stage(params={"n": -1}), "n"),
        ("stage param n 'many'", with_stage(params={"n": "many"}), "n"),
        ("stage input unknown stage", with_stage(inputs={"policy": "ghost.policy"}),
         "ghost"),
        ("stages empty", tiny_manifest(stages=[]), "stages"),
        ("tasks empty", tiny_manifest(tasks=[]), "tasks"),
    ]
    cases = [Case(f"run: manifest {label}", run, (culprit,),
                  prep=chain(manifest(doc), write("f.txt", "x")))
             for label, doc, culprit in docs]
    loop = tiny_manifest()
    loop["stages"] = [{"name": "a", "uses": "sample", "inputs": {"policy": "b.policy_best"}},
                      {"name": "b", "uses": "learn", "inputs": {"bias": "a.transitions"}}]
    cases += [
        Case("run: stage cycle", run, ("cycle",), prep=manifest(loop)),
        Case("run: missing manifest", ["run", "{case}/none.yaml"], ("none.yaml",)),
        Case("run: manifest is a folder", ["run", "{userdir}"], ("userdir",)),
        Case("run: --only unknown stage", ["run", "{case}/m.yaml", "--only", "ghost"],
             ("ghost",), prep=manifest(base)),
        Case("run: --jobs 0", ["run", "{case}/m.yaml", "--jobs", "0"], ("--jobs",),
             prep=manifest(base)),
        Case("run: user folder at a stage path", run, ("random",),
             prep=chain(manifest(base), write("artifacts/tiny/t0/random/notes.txt", "mine"))),
        # docs/design.md: an unreadable record makes its stage stale (re-run), by design
        Case("status: malformed stage.json (stale)", ["status", "{case}/m.yaml"],
             expect="ok", prep=stage_record_edit("{not json")),
        Case("run: malformed stage.json (re-run)", ["run", "-q", "{case}/m.yaml"],
             expect="ok", prep=stage_record_edit("[1, 2]")),
        Case("status: missing manifest", ["status", "{case}/none.yaml"], ("none.yaml",)),
        Case("report: not a run folder", ["report", "{userdir}"], ("userdir",)),
        Case("report: missing", ["report", "{case}/nothing"], ("nothing",)),
        Case("report -o a user's folder", ["report", "{artifacts/tiny}", "-o",
                                           "{case}/userdir"], ("userdir",),
             prep=copy_tree("userdir", "userdir")),
        Case("two armrl run at once", [], ("in use by pid",), code=3,
             runner=run_concurrent_runs),
        Case("two models add at once", [], expect="ok", runner=run_concurrent_adds),
        Case("kill -9 of a run at 3 s, rerun", ["3"], expect="ok", runner=run_kill_then_rerun),
        Case("kill -9 of a run at 6 s, rerun", ["6"], expect="ok", runner=run_kill_then_rerun),
        Case("envs: unknown option", ["envs", "--colour"], ("--colour",)),
        Case("unknown command", ["frobnicate"], ("frobnicate",)),
    ]
    return cases


def all_cases() -> list[Case]:
    return [*option_cases(), *file_cases(), *library_cases(), *raw_log_cases(),
            *output_cases(), *manifest_cases()]


# --------------------------------------------------------------------------- running

def expand(argv: list[str], fx: Path, case: Path) -> list[str]:
    """``{case}`` and ``{out}`` to the case's folder; ``{name}`` to a fixture path."""
    out = []
    for a in argv:
        a = a.replace("{case}", str(case)).replace("{out}", str(case / "out"))
        if a.startswith("{") and a.endswith("}") and len(a) > 2:
            a = str(fx / a[1:-1])
        out.append(a)
    return out


def classify(case: Case, code: int, err: str, before: dict, after: dict, fx_same: bool,
             folder: Path) -> tuple[str, str, str]:
    """(verdict, why, the error line)."""
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("armrl: error:")]
    line = errors[0] if errors else (lines[-1] if lines else "")
    if code == -9:
        return "failed", err, line
    if "Traceback" in err:
        return "failed", "traceback: " + (lines[-1] if lines else ""), line
    if not fx_same:
        return "failed", "an input (fixture) changed", line
    if case.expect == "ok":
        if code != 0:
            return "failed", f"exit {code}: {line}", line
        problem = case.check(folder) if case.check else None
        return ("failed", problem, line) if problem else ("held", "", line)
    if code == 0:
        return "failed", "exit 0 (accepted)", line
    if case.code is not None and code != case.code:
        return "doubtful", f"exit {code}, expected {case.code}: {line}", line
    if before != after:
        new = sorted(set(after) - set(before)) or sorted(
            k for k in after if after[k] != before.get(k))
        return "failed", f"left behind or changed: {new[:3]}", line
    if len(errors) != 1 or len(lines) != 1:
        return "doubtful", f"{len(lines)} stderr lines: {' | '.join(lines)[:200]}", line
    missing = [c for c in case.culprits if c not in line]
    if missing:
        return "doubtful", f"does not name {missing}: {line}", line
    return "held", "", line


def run_case(case: Case, index: int, sweep: Sweep, work: Path) -> Outcome:
    if case.needs == "non-root" and os.geteuid() == 0:
        return Outcome(case, "not shown (root)")
    if case.needs == "/dev/full" and not Path("/dev/full").is_char_device():
        # (without the device, -o /dev/full is an ordinary new file in /dev)
        return Outcome(case, "not shown (no /dev/full)")
    if case.needs in ("minari", "distributed") and importlib.util.find_spec(case.needs) is None:
        return Outcome(case, f"not shown (no {case.needs})")
    folder = work / f"case{index:03d}"
    folder.mkdir()
    try:
        if case.prep is not None:
            case.prep(folder, sweep.fixtures)
    except Exception as exc:  # the sweep's own bug: reported, not a verdict on armrl
        return Outcome(case, "sweep error", f"prep: {exc!r}")
    before, fx_before = digest(folder), digest(sweep.fixtures)
    start = time.perf_counter()
    if case.runner is not None:
        try:
            code, err = case.runner(case, folder, sweep.env)
        except Exception as exc:  # the sweep's own bug, or a hang (TimeoutExpired)
            return Outcome(case, "failed", f"runner: {exc!r}")
        if code == -1 and err == "no tmpfs":
            return Outcome(case, "not shown (no tmpfs)")
        if case.runner is not run_disk_full:
            before = digest(folder)  # the runner's files are its own
    else:
        code, err = run_armrl(expand(case.argv, sweep.fixtures, folder), sweep.env, folder)
    seconds = time.perf_counter() - start
    verdict, why, line = classify(case, code, err, before, digest(folder),
                                  digest(sweep.fixtures) == fx_before, folder)
    return Outcome(case, verdict, why, seconds, line)


def print_table(outcomes: list[Outcome]) -> None:
    counts: dict[str, int] = {}
    for o in outcomes:
        counts[o.verdict] = counts.get(o.verdict, 0) + 1
    print(f"\n{len(outcomes)} cases: " + ", ".join(f"{v} {n}" for v, n in sorted(
        counts.items(), key=lambda kv: -kv[1])))
    for verdict in ("failed", "doubtful", "sweep error", "not shown (root)",
                    "not shown (no tmpfs)", "not shown (no /dev/full)"):
        rows = [o for o in outcomes if o.verdict == verdict]
        if rows:
            print(f"\n{verdict}:")
            for o in rows:
                print(f"  - {o.case.label}" + (f": {o.why}" if o.why else ""))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append",
                        help="run the cases whose label contains this (repeatable)")
    parser.add_argument("--keep", help="work in this folder and keep it")
    parser.add_argument("--list", action="store_true", help="list the cases and stop")
    parser.add_argument("-v", "--verbose", action="store_true", help="one line per case")
    parser.add_argument("-j", "--jobs", type=int, default=2,
                        help="plain cases run this many at a time (concurrency, kill and "
                             "disk-full cases one at a time, after them)")
    args = parser.parse_args()
    cases = [c for c in all_cases() if not args.only or any(o in c.label for o in args.only)]
    if args.list:
        print("\n".join(c.label for c in cases), f"\n{len(cases)} cases")
        return
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="armrl-hostile-"))
    work.mkdir(parents=True, exist_ok=True)
    fx = work / "fixtures"
    env = {**os.environ, "PYTHONPATH": str(SRC), "HOSTILE_FIXTURES": str(fx)}
    start = time.perf_counter()
    if not (fx / "artifacts").is_dir():
        fx.mkdir(exist_ok=True)
        make_fixtures(fx, env)
    print(f"fixtures in {fx} ({time.perf_counter() - start:.0f} s); {len(cases)} cases")
    sweep = Sweep(fx, env)
    cases_dir = work / f"cases-{int(time.time())}"
    cases_dir.mkdir()
    plain = [(i, c) for i, c in enumerate(cases) if c.runner is None]
    alone = [(i, c) for i, c in enumerate(cases) if c.runner is not None]

    def one(item: tuple[int, Case]) -> Outcome:
        i, case = item
        outcome = run_case(case, i, sweep, cases_dir)
        if args.verbose or outcome.verdict in ("failed", "doubtful"):
            print(f"[{i:3d}] {outcome.verdict:9s} {outcome.seconds:5.1f}s {case.label}"
                  + (f"  -- {outcome.why}" if outcome.why else f"  -- {outcome.line}"),
                  flush=True)
        return outcome

    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        outcomes = list(pool.map(one, plain))
    outcomes += [one(item) for item in alone]
    print_table(outcomes)
    print(f"\n{time.perf_counter() - start:.0f} s in all")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
