"""The Dask backend gives the serial run's bytes (SPEC 4.8)."""

import pytest
from conftest import QUICK, output_hashes, write_manifest

from armrl.pipeline import run

distributed = pytest.importorskip("distributed")


def test_dask_cluster_run_equals_serial_run_byte_for_byte(tmp_path):
    serial = write_manifest(tmp_path, {**QUICK, "artifacts": "serial"}, "a.yaml")
    on_dask = write_manifest(tmp_path, {**QUICK, "artifacts": "dask"}, "b.yaml")
    run(serial)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        report = run(on_dask, jobs=2, backend="dask", scheduler=cluster.scheduler_address)
    assert report.ran == ["near/random", "far/random"] and report.exit_code == 0
    assert output_hashes(tmp_path / "serial/demo") == output_hashes(tmp_path / "dask/demo")
    assert run(on_dask).ran == []  # what the cluster wrote is up to date


def test_an_unreachable_scheduler_is_a_user_error(tmp_path):
    from armrl.errors import ParameterError

    m = write_manifest(tmp_path, QUICK)
    with pytest.raises(ParameterError, match="cannot connect"):
        run(m, jobs=2, backend="dask", scheduler="tcp://127.0.0.1:9")
