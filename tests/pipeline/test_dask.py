"""The Dask backend gives the serial run's bytes (docs/design.md, 12.6)."""

import time

import pytest

from armrl.errors import ParameterError
from armrl.pipeline import run
from tests.pipeline.helpers import QUICK, output_hashes, write_manifest

distributed = pytest.importorskip("distributed")


@pytest.mark.slow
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


def test_an_unreachable_scheduler_is_a_user_error(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMRL_DASK_TIMEOUT", "1s")  # the default, 10 s, is for real clusters
    m = write_manifest(tmp_path, QUICK)
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="cannot connect"):
        run(m, jobs=2, backend="dask", scheduler="tcp://127.0.0.1:9")
    assert time.perf_counter() - start < 8


@pytest.mark.parametrize("timeout", ["soon", "0s", "-1s", ""])
def test_a_bad_connect_timeout_is_a_user_error(tmp_path, monkeypatch, timeout):
    monkeypatch.setenv("ARMRL_DASK_TIMEOUT", timeout)
    m = write_manifest(tmp_path, QUICK)
    with pytest.raises(ParameterError, match="ARMRL_DASK_TIMEOUT: expected a positive duration"):
        run(m, jobs=2, backend="dask", scheduler="tcp://127.0.0.1:9")


@pytest.mark.slow
def test_a_scheduler_address_that_is_no_dask_scheduler_fails_within_the_timeout(
        tmp_path, monkeypatch):
    """An HTTP server accepts the connection and never answers as Dask does: before, the
    run waited past ARMRL_DASK_TIMEOUT for good; now one line after about the timeout."""
    import http.server
    import threading
    import time

    from tests.reliability.helpers import assert_refused, invoke

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        monkeypatch.setenv("ARMRL_DASK_TIMEOUT", "2s")
        manifest = write_manifest(tmp_path, QUICK)
        start = time.monotonic()
        result = invoke("run", manifest, "--jobs", 2, "--backend", "dask", "--scheduler",
                        f"tcp://127.0.0.1:{server.server_address[1]}")
        assert_refused(result, "no Dask scheduler answered within 2 s")
        assert time.monotonic() - start < 20
    finally:
        server.shutdown()


def test_a_server_that_answers_garbage_is_named_not_reported_as_out_of_memory(
        tmp_path, monkeypatch):
    """A proxy or web server that writes first: Dask's handshake read its bytes as a frame
    length of exabytes and failed to allocate it, which armrl reported as "out of memory"."""
    import socketserver
    import threading

    class Greeter(socketserver.BaseRequestHandler):
        def handle(self):
            self.request.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4)

    server = socketserver.ThreadingTCPServer(("127.0.0.1", 0), Greeter)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        monkeypatch.setenv("ARMRL_DASK_TIMEOUT", "2s")
        m = write_manifest(tmp_path, QUICK)
        with pytest.raises(ParameterError, match="does not speak Dask's protocol"):
            run(m, jobs=2, backend="dask",
                scheduler=f"tcp://127.0.0.1:{server.server_address[1]}")
    finally:
        server.shutdown()
        server.server_close()
