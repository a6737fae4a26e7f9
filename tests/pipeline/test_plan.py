"""The plan is pure, and the loop that executes it keeps make's semantics."""

import yaml

from armrl.io.atomic import TMP_MARK
from armrl.pipeline import run, status
from armrl.pipeline.graph import build_graph
from armrl.pipeline.manifest import load_manifest
from armrl.pipeline.plan import BLOCKED, READY, UP_TO_DATE, WOULD_RUN, Step, plan, select
from armrl.pipeline.store import read_record
from tests.pipeline.helpers import QUICK, chain, run_then_change_near_random, write_manifest


def plan_of(m, **kwargs):
    graph = build_graph(load_manifest(m))
    records = {nid: read_record(graph.stage_dir(nid)) for nid in graph.nodes}
    return {nid: (s.state, list(s.reasons), list(s.waits_on))
            for nid, s in plan(graph, records, **kwargs).items()}, graph, records


def tree(folder):
    return {str(p): p.stat().st_mtime_ns for p in sorted(folder.rglob("*"))}


def test_a_fresh_manifest_plans_its_first_wave_ready_and_the_rest_waiting(tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    steps, _, _ = plan_of(m)
    assert steps == {
        "near/random": (READY, ["never run"], []),
        "near/count": (WOULD_RUN, ["never run"], ["near/random"]),
        "far/random": (READY, ["never run"], []),
        "far/count": (WOULD_RUN, ["never run"], ["far/random", "near/count"]),
    }
    assert [(s.state, s.reasons) for s in status(m)] == [("never run", ["never run"])] * 4


def test_planning_writes_nothing(tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    run(m)
    leftover = tmp_path / "artifacts/demo/near" / f"{TMP_MARK}random.x"
    leftover.mkdir()
    before = tree(tmp_path)
    plan_of(m)
    plan_of(m, force=True)
    status(m)
    report = run(m, dry_run=True, force=True)
    assert [p.node_id for p in report.planned] == ["near/random", "near/count", "far/random",
                                                   "far/count"]
    assert tree(tmp_path) == before  # not even a killed run's leftovers: a run may own them
    run(m)
    assert not leftover.exists()


def test_an_upstream_change_plans_downstream_to_wait(tmp_path, count_stage):
    m = run_then_change_near_random(tmp_path)
    steps, _, _ = plan_of(m)
    assert steps == {
        "near/random": (READY, ["param n: 400 -> 300"], []),
        "near/count": (WOULD_RUN, ["upstream near/random will re-run"], ["near/random"]),
        "far/random": (UP_TO_DATE, [], []),
        "far/count": (WOULD_RUN, ["upstream near/count will re-run"], ["near/count"]),
    }
    planned = run(m, dry_run=True).planned
    assert [(p.node_id, p.state, p.reasons) for p in planned] == [
        ("near/random", READY, ["param n: 400 -> 300"]),
        ("near/count", WOULD_RUN, ["upstream near/random will re-run"]),
        ("far/count", WOULD_RUN, ["upstream near/count will re-run"])]


def test_settled_steps_are_kept_blocked_ones_block_downstream(tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    run(m)
    settled = {"near/random": Step("near/random", BLOCKED, ("failed: no",)),
               "far/random": Step("far/random", UP_TO_DATE)}
    steps, _, _ = plan_of(m, force=True, settled=settled)
    assert steps == {
        "near/random": (BLOCKED, ["failed: no"], []),
        "near/count": (BLOCKED, ["upstream near/random did not run"], []),
        "far/random": (UP_TO_DATE, [], []),  # not forced again
        "far/count": (BLOCKED, ["upstream near/count did not run"], []),
    }


def test_an_unselected_upstream_node_is_used_as_it_is(tmp_path, count_stage):
    doc = chain()
    m = write_manifest(tmp_path, doc)
    run(m)
    doc["stages"][0]["params"]["n"] = 300  # every random is stale now
    write_manifest(tmp_path, doc)
    _, graph, _ = plan_of(m)
    steps, _, _ = plan_of(m, selected=select(graph, ["count"]))
    assert steps == {"near/count": (UP_TO_DATE, [], []), "far/count": (UP_TO_DATE, [], [])}


def test_a_rerun_that_rewrites_the_same_bytes_skips_downstream(tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    run(m)
    out = tmp_path / "artifacts/demo/near/random/transitions.parquet"
    good = out.read_bytes()
    out.write_bytes(b"tampered")
    rows = {s.node_id: (s.state, s.reasons) for s in status(m)}
    assert rows["near/random"] == ("stale", ["output transitions (transitions.parquet) was "
                                             "modified"])
    assert rows["near/count"] == ("stale", ["upstream near/random is stale"])
    report = run(m)
    assert out.read_bytes() == good
    assert report.ran == ["near/random"]
    assert report.skipped == ["far/random", "near/count", "far/count"]
    assert report.reasons == {"near/random": ["output transitions (transitions.parquet) was "
                                              "modified"]}


def test_the_lock_is_rewritten_after_every_wave_and_progress_counts_every_node(
        tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    lock = tmp_path / "m.lock"
    seen = []

    def progress(nid, done, total):
        stages = yaml.safe_load(lock.read_text())["stages"] if lock.exists() else {}
        seen.append((nid, done, total, sorted(stages)))

    run(m, progress=progress)
    assert seen == [
        ("near/random", 1, 4, []),
        ("far/random", 2, 4, []),
        ("near/count", 3, 4, ["far/random", "near/random"]),  # locked after wave 1
        ("far/count", 4, 4, ["far/random", "near/count", "near/random"]),
    ]
    seen.clear()
    run(m, progress=progress)
    assert [s[:3] for s in seen] == [("near/random", 1, 4), ("near/count", 2, 4),
                                     ("far/random", 3, 4), ("far/count", 4, 4)]


def test_a_dry_run_reports_progress_for_nothing(tmp_path):
    m = write_manifest(tmp_path, QUICK)
    run(m)
    calls = []
    report = run(m, dry_run=True, progress=lambda *a: calls.append(a))
    assert report.skipped == ["near/random", "far/random"] and report.planned == []
    assert calls == [] and report.lock_path is None
