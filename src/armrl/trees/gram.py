"""Batched least squares from Gram matrices (the linear leaves' sufficient statistics).

A child of a candidate split is summarised by ``G = Z^T Z``, ``g = Z^T y`` and
``yy = y^T y``.  Thousands of such small systems (p = d + 1) are solved at once
by a Cholesky factorisation written as a loop over the p columns, vectorised
over the batch.  A column whose pivot falls below ``RANK_TOL`` times its
diagonal is dropped (Gram-Schmidt skipping a dependent column): the residual
sum of squares is then exactly the least-squares one of a rank-deficient
system, and the coefficients are the basic solution with the dropped
coefficients set to zero.
"""

from __future__ import annotations

import numpy as np

RANK_TOL = 1e-10
"""Relative pivot below which a column counts as linearly dependent on the earlier ones."""


def vech_pairs(p: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices ``(i, j)``, ``i <= j``, of the upper triangle of a p x p matrix."""
    i, j = np.triu_indices(p)
    return i, j


def unvech(vech: np.ndarray, p: int) -> np.ndarray:
    """Symmetric matrices (p, p, N), batch last, from their upper triangles (q, N)."""
    index = np.zeros((p, p), dtype=np.intp)
    i, j = vech_pairs(p)
    index[i, j] = np.arange(len(i))
    index[j, i] = np.arange(len(i))
    return vech[index]


def cholesky(gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower Cholesky factors of PSD matrices (p, p, N), batch last, dependent columns dropped.

    Returns
    -------
    chol : (p, p, N) lower-triangular factors; a dropped column is all zero.
    keep : (p, N) bool, False for dropped columns.
    """
    p = gram.shape[0]
    chol = np.zeros_like(gram)
    keep = np.zeros((p, gram.shape[2]), dtype=bool)
    for j in range(p):
        pivot2 = gram[j, j] - np.sum(chol[j, :j] ** 2, axis=0)
        ok = pivot2 > RANK_TOL * gram[j, j]
        inv = np.where(ok, 1.0 / np.sqrt(np.where(ok, pivot2, 1.0)), 0.0)
        chol[j, j] = np.where(ok, np.sqrt(np.where(ok, pivot2, 0.0)), 0.0)
        for i in range(j + 1, p):
            chol[i, j] = (gram[i, j] - np.sum(chol[i, :j] * chol[j, :j], axis=0)) * inv
        keep[j] = ok
    return chol, keep


def forward(chol: np.ndarray, keep: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``chol @ u = rhs`` (rhs (p, k, N)), with ``u = 0`` on dropped columns."""
    u = np.zeros_like(rhs)
    for j in range(chol.shape[0]):
        r = rhs[j] - np.einsum("jn,jkn->kn", chol[j, :j], u[:j]) if j else rhs[j]
        u[j] = np.where(keep[j], r / np.where(keep[j], chol[j, j], 1.0), 0.0)
    return u


def backward(chol: np.ndarray, keep: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Solve ``chol.T @ beta = u``, with ``beta = 0`` on dropped columns."""
    beta = np.zeros_like(u)
    p = chol.shape[0]
    for j in range(p - 1, -1, -1):
        r = u[j] - np.einsum("in,ikn->kn", chol[j + 1 :, j], beta[j + 1 :])
        beta[j] = np.where(keep[j], r / np.where(keep[j], chol[j, j], 1.0), 0.0)
    return beta


def residual_sse(gram: np.ndarray, zty: np.ndarray, yty: np.ndarray) -> np.ndarray:
    """Least-squares residual sum of squares per output and system, batch last.

    Parameters
    ----------
    gram : (p, p, N) ``Z^T Z``.
    zty : (p, k, N) ``Z^T y``.
    yty : (k, N) ``y^T y`` per output.

    Returns
    -------
    (k, N) residual sums of squares, clipped at 0.
    """
    chol, keep = cholesky(gram)
    u = forward(chol, keep, zty)
    return np.maximum(yty - np.sum(u**2, axis=0), 0.0)


def solve(gram: np.ndarray, zty: np.ndarray, yty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares coefficients (p, k, N) and residual sums of squares (k, N), batch last."""
    chol, keep = cholesky(gram)
    u = forward(chol, keep, zty)
    sse = np.maximum(yty - np.sum(u**2, axis=0), 0.0)
    return backward(chol, keep, u), sse
