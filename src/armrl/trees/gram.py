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
    """Symmetric matrices (N, p, p) from their upper triangles (q, N), q = p (p + 1) / 2."""
    i, j = vech_pairs(p)
    out = np.empty((vech.shape[1], p, p))
    out[:, i, j] = vech.T
    out[:, j, i] = vech.T
    return out


def cholesky(gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower Cholesky factors of PSD matrices (N, p, p), dependent columns dropped.

    Returns
    -------
    chol : (N, p, p) lower-triangular factors; a dropped column is all zero.
    keep : (N, p) bool, False for dropped columns.
    """
    n_batch, p, _ = gram.shape
    chol = np.zeros_like(gram)
    keep = np.zeros((n_batch, p), dtype=bool)
    for j in range(p):
        row = chol[:, j, :j]
        pivot2 = gram[:, j, j] - np.einsum("nk,nk->n", row, row)
        ok = pivot2 > RANK_TOL * gram[:, j, j]
        pivot = np.sqrt(np.where(ok, pivot2, 1.0))
        chol[:, j, j] = np.where(ok, pivot, 0.0)
        if j + 1 < p:
            below = gram[:, j + 1 :, j] - np.einsum("nik,nk->ni", chol[:, j + 1 :, :j], row)
            chol[:, j + 1 :, j] = np.where(ok[:, None], below / pivot[:, None], 0.0)
        keep[:, j] = ok
    return chol, keep


def forward(chol: np.ndarray, keep: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``chol @ u = rhs`` (rhs (N, p, k)), with ``u = 0`` on dropped columns."""
    u = np.zeros_like(rhs)
    p = chol.shape[1]
    for j in range(p):
        r = rhs[:, j, :] - np.einsum("nk,nko->no", chol[:, j, :j], u[:, :j, :])
        diag = np.where(keep[:, j], chol[:, j, j], 1.0)
        u[:, j, :] = np.where(keep[:, j, None], r / diag[:, None], 0.0)
    return u


def backward(chol: np.ndarray, keep: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Solve ``chol.T @ beta = u``, with ``beta = 0`` on dropped columns."""
    beta = np.zeros_like(u)
    p = chol.shape[1]
    for j in range(p - 1, -1, -1):
        r = u[:, j, :] - np.einsum("nk,nko->no", chol[:, j + 1 :, j], beta[:, j + 1 :, :])
        diag = np.where(keep[:, j], chol[:, j, j], 1.0)
        beta[:, j, :] = np.where(keep[:, j, None], r / diag[:, None], 0.0)
    return beta


def residual_sse(gram: np.ndarray, zty: np.ndarray, yty: np.ndarray) -> np.ndarray:
    """Least-squares residual sum of squares per system and output.

    Parameters
    ----------
    gram : (N, p, p) ``Z^T Z``.
    zty : (N, p, k) ``Z^T y``.
    yty : (N, k) ``y^T y`` per output.

    Returns
    -------
    (N, k) residual sums of squares, clipped at 0.
    """
    chol, keep = cholesky(gram)
    u = forward(chol, keep, zty)
    return np.maximum(yty - np.einsum("npk,npk->nk", u, u), 0.0)


def solve(gram: np.ndarray, zty: np.ndarray, yty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares coefficients (N, p, k) and residual sums of squares (N, k)."""
    chol, keep = cholesky(gram)
    u = forward(chol, keep, zty)
    sse = np.maximum(yty - np.einsum("npk,npk->nk", u, u), 0.0)
    return backward(chol, keep, u), sse
