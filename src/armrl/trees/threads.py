"""Rows shared over threads by the compiled kernels that release the GIL (Q-MAX, a
forest's predict): each thread fills its own contiguous block of the output, so the
result does not depend on the number of threads."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable

from joblib import Parallel, delayed


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system says)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # no affinity on this system (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def row_blocks(n: int, n_jobs: int, unit: int) -> list[tuple[int, int]]:
    """At most ``n_jobs`` contiguous ranges covering ``range(n)``, of about equal size,
    cut at multiples of ``unit`` (so never more ranges than units)."""
    units = -(-n // unit)
    parts = max(1, min(n_jobs, units))
    cuts = [min(n, unit * (units * k // parts)) for k in range(parts + 1)]
    return [(a, b) for a, b in itertools.pairwise(cuts) if b > a]


def over_rows(fill: Callable[[int, int], None], n: int, n_jobs: int, unit: int) -> None:
    """``fill(start, stop)`` for the :func:`row_blocks` of ``n`` rows, on as many threads
    (inline when there is one block)."""
    blocks = row_blocks(n, n_jobs, unit)
    if len(blocks) == 1:
        fill(*blocks[0])
    elif blocks:
        # threads of this process whatever joblib backend is active (a pipeline's Dask or
        # loky one would run ``fill`` elsewhere, and its writes into the caller's arrays
        # would be lost)
        Parallel(n_jobs=len(blocks), require="sharedmem")(delayed(fill)(*b) for b in blocks)
