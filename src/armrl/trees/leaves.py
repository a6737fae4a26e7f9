"""Leaf models: what a leaf predicts from its stored parameters.

Each leaf kind reads per-node arrays (``node_values``, first axis = node) and
tree-wide arrays (``leaf_info``) written by the criterion of the same kind
(:mod:`armrl.trees.criteria`).  All functions are vectorised over rows:
``nodes`` holds the leaf reached by each row.
"""

from __future__ import annotations

from functools import cache
from typing import ClassVar

import numpy as np
from scipy.special import ndtr

F_CDF_FLOOR = 1e-20
"""Lower bound on f_CDF (thesis §4.4.1)."""


def log_f_cdf(residual: np.ndarray, sigma: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """log max(1e-20, CDF(r + delta) - CDF(r - delta)) for a centred Gaussian (eq. 4.6).

    Computed on ``|r|`` (f_CDF is even in r) so that both CDF values are lower
    tails when ``|r| > delta``, which keeps the difference accurate.

    Parameters
    ----------
    residual : (..., k) sample minus mean.
    sigma : (..., k) standard deviations (positive).
    delta : (k,) box half-widths.
    """
    a = np.abs(residual)
    box = ndtr((delta - a) / sigma) - ndtr((-delta - a) / sigma)
    return np.log(np.maximum(box, F_CDF_FLOOR))


@cache
def _expected_table() -> tuple[np.ndarray, np.ndarray]:
    """``E[log f_CDF(z; 1, t)]``, z ~ N(0, 1), on a grid of ``log t`` (Gauss-Hermite, 120
    nodes: the integrand is smooth in z)."""
    z, w = np.polynomial.hermite_e.hermegauss(120)
    log_t = np.linspace(-12.0, 12.0, 961)
    values = log_f_cdf(z[None, :], np.ones((1, 1)), np.exp(log_t)[:, None]) @ (w / w.sum())
    return log_t, values


def expected_log_f_cdf(ratio: np.ndarray) -> np.ndarray:
    """Mean log f_CDF (eq. 4.6) of residuals that are Gaussian with the model's own sigma,
    as a function of ``ratio = delta / sigma`` alone (f_CDF of r with (sigma, delta) is
    that of r / sigma with (1, delta / sigma)): 0 as the ratio grows (the box holds every
    residual), ``log(2 ratio) - 1/2 - log(2 pi) / 2`` as it shrinks (the density's
    expected log).  Interpolated in ``log ratio``, clamped to [e^-12, e^12]."""
    log_t, values = _expected_table()
    return np.interp(np.log(ratio), log_t, values)


def gaussian_log_pdf(residual: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """log N(r; 0, sigma^2) elementwise: the density that f_CDF approximates when its box
    is small against sigma (eq. 4.6), without the box's saturation at 0 when it is not."""
    z = residual / sigma
    return -0.5 * z * z - np.log(sigma) - 0.5 * np.log(2.0 * np.pi)


class Leaf:
    """Base class of leaf models."""

    kind: ClassVar[str]

    @staticmethod
    def predict(node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Predictions (n, k) of the leaves ``nodes`` (n,) at rows ``X`` (n, d)."""
        raise NotImplementedError


class ConstantLeaf(Leaf):
    """The mean label of the leaf's samples."""

    kind = "constant"

    @staticmethod
    def predict(node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray) -> np.ndarray:
        return node_values["value"][nodes]


class LinearLeaf(Leaf):
    """A least-squares linear model of the leaf's inputs (thesis §4.2.2)."""

    kind = "linear"

    @staticmethod
    def predict(node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray) -> np.ndarray:
        coef = node_values["coef"][nodes]
        return np.einsum("nd,ndk->nk", X, coef) + node_values["intercept"][nodes]


class LinearGaussianLeaf(LinearLeaf):
    """Linear mean and per-output residual standard deviation (thesis §4.4.1)."""

    kind = "linear_gaussian"

    @staticmethod
    def log_prob(
        node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray, Y: np.ndarray
    ) -> np.ndarray:
        """Sum over outputs of log f_CDF (n,): the log of the product of box probabilities."""
        mean = LinearLeaf.predict(node_values, leaf_info, nodes, X)
        sigma = node_values["sigma"][nodes]
        return log_f_cdf(Y - mean, sigma, leaf_info["delta"]).sum(axis=1)

    @staticmethod
    def log_density(
        node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray, Y: np.ndarray,
        sigma_min: np.ndarray,
    ) -> np.ndarray:
        """Sum over outputs of the Gaussian log density (n,), each leaf's sigma floored at
        ``sigma_min`` (k,)."""
        mean = LinearLeaf.predict(node_values, leaf_info, nodes, X)
        sigma = np.maximum(node_values["sigma"][nodes], sigma_min)
        return gaussian_log_pdf(Y - mean, sigma).sum(axis=1)


class ClassLeaf(Leaf):
    """Class proportions of the leaf's samples; predicts the most probable class."""

    kind = "class"

    @staticmethod
    def predict_proba(node_values: dict, leaf_info: dict, nodes: np.ndarray) -> np.ndarray:
        return node_values["proba"][nodes]

    @staticmethod
    def predict(node_values: dict, leaf_info: dict, nodes: np.ndarray, X: np.ndarray) -> np.ndarray:
        proba = node_values["proba"][nodes]
        return leaf_info["classes"][np.argmax(proba, axis=1)][:, None]


LEAVES: dict[str, type[Leaf]] = {
    c.kind: c for c in (ConstantLeaf, LinearLeaf, LinearGaussianLeaf, ClassLeaf)
}
