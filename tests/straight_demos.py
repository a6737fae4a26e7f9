"""Straight demonstration episodes with known end states, for the demonstration list's
tests."""

import numpy as np

from armrl.io.transitions import Transitions


def episodes(ends, steps=5, terminate=True, start=0.0):
    """One straight episode per end position (x), from ``start``, stopping there."""
    rows = []
    for e, end in enumerate(ends):
        x = np.linspace(start, end, steps + 1)
        for t in range(steps):
            rows.append((e, t, x[t], x[t + 1], terminate and t == steps - 1))
    ep, step, s, s2, term = map(np.array, zip(*rows, strict=True))
    n = len(ep)
    return Transitions(episode=ep, step=step, s=np.column_stack([s, np.zeros(n)]),
                       a=np.zeros((n, 1)), s2=np.column_stack([s2, np.zeros(n)]),
                       r=np.zeros(n), terminated=term, truncated=np.zeros(n, bool),
                       state_names=("x", "xdot"), action_names=("f",), domain="arm",
                       params={"resistance": 3.0})
