"""Multinomial logistic regression by L-BFGS (scipy): D-CSIRL's score (thesis §4.5.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import log_softmax


@dataclass(frozen=True)
class LogisticRegression:
    """Fitted weights of ``log p(k | x) = log_softmax(x W + b)_k``.

    Attributes
    ----------
    classes : (K,) class labels, in column order.
    weights : (d, K); bias : (K,).
    mean, scale : (d,) feature standardisation applied before ``weights``.
    """

    classes: np.ndarray
    weights: np.ndarray
    bias: np.ndarray
    mean: np.ndarray
    scale: np.ndarray

    def log_proba(self, X: np.ndarray) -> np.ndarray:
        """``(n, K)`` log class probabilities."""
        Z = (np.asarray(X, dtype=float) - self.mean) / self.scale
        return log_softmax(Z @ self.weights + self.bias, axis=1)

    def to_data(self) -> dict:
        return {"classes": self.classes, "weights": self.weights, "bias": self.bias,
                "mean": self.mean, "scale": self.scale}


def fit_logistic(X: np.ndarray, y: np.ndarray, C: float = 1.0,
                 standardize: bool = True) -> LogisticRegression:
    """L2-regularised multinomial logistic regression (the penalty ``||W||^2 / (2C)``,
    as scikit-learn's default ``C = 1``; the bias is not penalised).

    Parameters
    ----------
    X : (n, d) features; y : (n,) class labels (at least two classes).
    """
    X = np.asarray(X, dtype=float)
    classes, labels = np.unique(y, return_inverse=True)
    d = X.shape[1]
    K = len(classes)
    mean = X.mean(axis=0) if standardize else np.zeros(d)
    scale = X.std(axis=0) if standardize else np.ones(d)
    scale = np.where(scale > 0, scale, 1.0)
    Z = (X - mean) / scale
    Y = np.eye(K)[labels]

    def loss(flat: np.ndarray) -> tuple[float, np.ndarray]:
        W, b = flat[: d * K].reshape(d, K), flat[d * K:]
        logp = log_softmax(Z @ W + b, axis=1)
        G = np.exp(logp) - Y
        value = -(logp * Y).sum() + (W * W).sum() / (2 * C)
        grad = np.concatenate([(Z.T @ G + W / C).ravel(), G.sum(axis=0)])
        return value, grad

    from scipy.optimize import minimize  # here: its import costs every armrl command 0.4 s

    res = minimize(loss, np.zeros(d * K + K), jac=True, method="L-BFGS-B",
                   options={"maxiter": 500})
    W, b = res.x[: d * K].reshape(d, K), res.x[d * K:]
    return LogisticRegression(classes, W, b, mean, scale)
