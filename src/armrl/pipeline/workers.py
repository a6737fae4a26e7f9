"""Where the jobs of a wave run: in this process, on loky processes, or on a Dask cluster.

Each job runs :func:`armrl.pipeline.store.execute`, which writes its stage
folder atomically; results come back in submission order, so a parallel run
records, and locks, the same as a serial one (README, "Manifests").
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

from armrl.errors import ArmrlError, ParameterError
from armrl.pipeline.store import Job, execute

BACKENDS = ("loky", "dask")
DEFAULT_DASK_TIMEOUT = "10s"


class Workers:
    """Runs waves of jobs on one backend; a Dask client is opened at the first wave.

    Use it as a context manager: leaving it closes the Dask client (and the
    local cluster it started), if any.

    Parameters
    ----------
    n_jobs : int
        Parallel workers (1 with loky: every job runs in this process).
    backend : str
        ``"loky"`` or ``"dask"``.
    scheduler : str or None
        Address of a Dask scheduler (default: a local cluster of ``n_jobs``
        processes).
    timeout : str
        How long to try connecting to ``scheduler``, in Dask's notation
        (``"10s"``, ``"500ms"``, ``"2m"``).
    """

    def __init__(self, n_jobs: int, backend: str, scheduler: str | None,
                 timeout: str = DEFAULT_DASK_TIMEOUT) -> None:
        self.n_jobs, self.backend = n_jobs, backend
        self.scheduler, self.timeout = scheduler, timeout
        self._stack = contextlib.ExitStack()
        self._dask_open = False

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, *exc_info) -> None:
        self._stack.close()

    def run(self, jobs: list[Job]) -> Iterator[tuple[Job, dict]]:
        """Run one wave of independent jobs.

        Parameters
        ----------
        jobs : list of Job
            Jobs none of which reads another's outputs.

        Yields
        ------
        tuple of (Job, dict)
            Each job with its stage record, or with ``{"error": message}`` if
            it raised an :class:`ArmrlError` (an error the user caused; any
            other exception propagates), in submission order.
        """
        if self.n_jobs == 1 and self.backend == "loky":
            for job in jobs:
                yield job, _safe_execute(job)
            return
        import joblib

        if self.backend == "dask":
            self._open_dask()
            results = joblib.Parallel(n_jobs=self.n_jobs)(
                joblib.delayed(_safe_execute)(j) for j in jobs)
        else:
            results = joblib.Parallel(n_jobs=min(self.n_jobs, len(jobs)), return_as="generator")(
                joblib.delayed(_safe_execute)(j) for j in jobs)
        yield from zip(jobs, results, strict=True)

    def _open_dask(self) -> None:
        """Connect to the Dask cluster once, and route joblib to it until closed."""
        if self._dask_open:
            return
        import joblib

        self._stack.enter_context(_dask_client(self.scheduler, self.n_jobs, self.timeout))
        self._stack.enter_context(joblib.parallel_config(backend="dask"))
        self._dask_open = True


def stop_workers_on_signals() -> None:
    """On SIGINT or SIGTERM, kill joblib's worker processes (loky's reusable pool, which
    outlives a process killed by a signal) and exit with 128 + the signal's number.  For
    scripts that start pools (``bench/``): nobody has to find their workers by name."""

    def stop(signum, frame):
        from joblib.externals.loky import reusable_executor

        executor = reusable_executor._executor  # None: no pool was started
        if executor is not None:
            executor.shutdown(wait=False, kill_workers=True)
        raise SystemExit(128 + signum)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, stop)


def _safe_execute(job: Job) -> dict:
    """Run a job; an error the user caused becomes ``{"error": message}`` (bugs propagate)."""
    try:
        return execute(job)
    except ArmrlError as exc:
        return {"error": str(exc)}


@contextlib.contextmanager
def _dask_client(scheduler: str | None, n_jobs: int, timeout: str) -> Iterator:
    """A Dask client on ``scheduler``, or on a local cluster of ``n_jobs`` processes.

    ``timeout`` bounds the attempt to connect to ``scheduler`` (a Dask
    duration; :func:`armrl.pipeline.run` takes it from the environment
    variable ``ARMRL_DASK_TIMEOUT``, default ``"10s"``).
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--backend dask needs the 'distributed' package "
                             "(pip install 'armrl[dask]')") from None
    if scheduler:
        seconds = _seconds(timeout)
        try:
            client = _within(seconds, f"--scheduler {scheduler}: no Dask scheduler answered "
                                      f"within {seconds:g} s (ARMRL_DASK_TIMEOUT); is it one?",
                             lambda: Client(scheduler, timeout=seconds))
        except OSError as exc:
            raise ParameterError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        except MemoryError:
            # A server that is not Dask's answers bytes that Dask's handshake reads as a
            # frame length of exabytes: the allocation fails, not the machine.
            raise ParameterError(f"--scheduler {scheduler}: what answered there does not "
                                 f"speak Dask's protocol; is it a Dask scheduler?") from None
        with client:
            yield client
        return
    with LocalCluster(n_workers=n_jobs, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster, Client(cluster) as c:
        yield c


def _within(seconds: float, message: str, make):
    """``make()``, run in a daemon thread and waited for at most ``seconds`` (plus one): a
    server that accepts the connection and never answers as Dask does (an HTTP server)
    kept Dask's own handshake waiting past its timeout.  Its error is raised here, and a
    ParameterError with ``message`` on the deadline (the thread is left to die with the
    process)."""
    out: dict = {}

    def work() -> None:
        try:
            out["value"] = make()
        except BaseException as exc:  # re-raised in the caller's thread
            out["error"] = exc

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    thread.join(seconds + 1.0)
    if thread.is_alive():
        raise ParameterError(message)
    if "error" in out:
        raise out["error"]
    return out["value"]


def _seconds(timeout: str) -> float:
    """A Dask duration in seconds; ParameterError unless it is a positive duration."""
    from dask.utils import parse_timedelta  # dask comes with distributed

    try:
        seconds = parse_timedelta(timeout)
    except (ValueError, KeyError, IndexError, TypeError):
        seconds = None
    if seconds is None or not seconds > 0:
        raise ParameterError(f"ARMRL_DASK_TIMEOUT: expected a positive duration such as "
                             f"'10s' or '500ms', got {timeout!r}")
    return seconds
