"""How far a classifier's probabilities can be trusted, and temperature scaling.

The measures take, per answer, whether it was right and the probability it
came with: expected calibration error over equal-width bins, the Brier score
of the full probability vectors, and accuracy against coverage (the answers
kept when only the most confident ones are kept).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "accuracy_at_coverage",
    "brier_score",
    "calibration_summary",
    "expected_calibration_error",
    "reliability_bins",
]


def _check_pair(correct, confidence) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(correct, dtype=bool).ravel()
    p = np.asarray(confidence, dtype=np.float64).ravel()
    if c.shape != p.shape:
        raise ValueError(
            f"correct and confidence must have the same length, got {c.size} and {p.size}"
        )
    if p.size and (not np.isfinite(p).all() or p.min() < 0 or p.max() > 1):
        raise ValueError("confidence must hold probabilities in [0, 1]")
    return c, p


def reliability_bins(correct, confidence, n_bins: int = 10) -> dict:
    """Return the answers binned by confidence: per bin, how many, how confident, how often right.

    Bins are equal-width on [0, 1]; bin ``b`` holds the confidences in
    ``(b / n_bins, (b + 1) / n_bins]`` (the first bin also holds 0).

    Parameters
    ----------
    correct : array-like of bool of shape (n,)
        Whether each answer was right.
    confidence : array-like of shape (n,)
        The probability each answer came with.
    n_bins : int, default=10
        Number of equal-width bins on [0, 1].

    Returns
    -------
    bins : dict
        ``edges`` (n_bins + 1), ``count``, ``confidence`` (mean per bin, NaN
        when empty) and ``accuracy`` (per bin, NaN when empty).

    Examples
    --------
    >>> from skslice import reliability_bins
    >>> b = reliability_bins([True, False, True, True], [0.95, 0.95, 0.55, 0.6], n_bins=2)
    >>> b["count"].tolist(), b["accuracy"].tolist()
    ([0, 4], [nan, 0.75])
    """
    c, p = _check_pair(correct, confidence)
    n_bins = int(n_bins)
    if n_bins < 1:
        raise ValueError(f"n_bins must be at least 1, got {n_bins}")
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    idx = np.clip(np.ceil(p * n_bins).astype(np.int64) - 1, 0, n_bins - 1)
    count = np.bincount(idx, minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        conf = np.bincount(idx, weights=p, minlength=n_bins) / count
        acc = np.bincount(idx, weights=c.astype(np.float64), minlength=n_bins) / count
    return {"edges": edges, "count": count, "confidence": conf, "accuracy": acc}


def expected_calibration_error(correct, confidence, n_bins: int = 10) -> float:
    """Return the expected calibration error: the mean gap between confidence and accuracy.

    ``sum_b (n_b / n) |accuracy_b - confidence_b|`` over ``n_bins`` equal-width
    confidence bins (:func:`reliability_bins`).

    Parameters
    ----------
    correct : array-like of bool of shape (n,)
        Whether each answer was right.
    confidence : array-like of shape (n,)
        The probability each answer came with, in [0, 1].
    n_bins : int, default=10
        Number of equal-width confidence bins on [0, 1].

    Returns
    -------
    ece : float
        0 for perfectly calibrated answers; NaN for no answers.

    Examples
    --------
    >>> from skslice import expected_calibration_error
    >>> expected_calibration_error([True, True, False, False], [0.9, 0.9, 0.9, 0.9])
    0.4
    """
    b = reliability_bins(correct, confidence, n_bins)
    n = b["count"].sum()
    if n == 0:
        return float("nan")
    keep = b["count"] > 0
    gap = np.abs(b["accuracy"][keep] - b["confidence"][keep])
    return float(round(np.sum(b["count"][keep] * gap) / n, 12))


def brier_score(y_true, proba, classes) -> float:
    """Return the multi-class Brier score: the probabilities' mean squared distance to the truth.

    ``mean_i sum_k (p_ik - [y_i = k])^2``, between 0 (certain and right) and 2.
    A true label not among ``classes`` (an object the classifier does not know)
    counts as a zero target vector.

    Parameters
    ----------
    y_true : array-like of shape (n,)
        The true label of each answer.
    proba : array-like of shape (n, n_classes)
        The probability vector of each answer (rows summing to 1), columns in the order
        of ``classes``.
    classes : array-like of shape (n_classes,)
        The labels of the columns of ``proba``.

    Returns
    -------
    brier : float
        The mean over answers, in [0, 2]; NaN for no answers.

    Examples
    --------
    >>> from skslice import brier_score
    >>> brier_score(["a", "b"], [[1.0, 0.0], [0.5, 0.5]], ["a", "b"])
    0.25
    """
    P = np.asarray(proba, dtype=np.float64)
    classes = np.asarray(classes)
    y = np.asarray(y_true)
    if P.ndim != 2 or P.shape != (y.size, classes.size):
        raise ValueError(f"proba must have shape ({y.size}, {classes.size}), got {P.shape}")
    if y.size == 0:
        return float("nan")
    target = (y[:, None] == classes[None, :]).astype(np.float64)
    return float(np.mean(np.sum((P - target) ** 2, axis=1)))


def accuracy_at_coverage(correct, confidence, coverage: float) -> float:
    """Return the accuracy of the most confident answers that make up ``coverage`` of all.

    The answers are sorted by confidence (ties keep their order) and the first
    ``ceil(coverage * n)`` are kept.

    Parameters
    ----------
    correct : array-like of bool of shape (n,)
        Whether each answer was right.
    confidence : array-like of shape (n,)
        The probability each answer came with, in [0, 1].
    coverage : float in (0, 1]
        The share of the answers kept, the most confident first (1: all of them).

    Returns
    -------
    accuracy : float
        NaN for no answers.

    Examples
    --------
    >>> from skslice import accuracy_at_coverage
    >>> accuracy_at_coverage([True, False, True, True], [0.9, 0.3, 0.8, 0.7], 0.75)
    1.0
    """
    c, p = _check_pair(correct, confidence)
    if not 0 < coverage <= 1:
        raise ValueError(f"coverage must be in (0, 1], got {coverage!r}")
    if c.size == 0:
        return float("nan")
    order = np.argsort(-p, kind="stable")
    k = max(1, int(np.ceil(coverage * c.size - 1e-9)))
    return float(c[order[:k]].mean())


def calibration_summary(
    y_true,
    y_pred,
    confidence,
    proba=None,
    classes=None,
    *,
    n_bins: int = 10,
    coverages=(0.5, 0.8, 0.9, 0.95, 1.0),
    threshold: float = 0.9,
) -> dict:
    """Return the calibration measures of a set of answers in one dict.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n,)
        True and predicted labels.
    confidence : array-like of shape (n,)
        The probability each answer came with.
    proba, classes : optional
        Full probability vectors and their labels, for the Brier score.
    n_bins : int, default=10
        Bins of the expected calibration error.
    coverages : tuple of float
        Coverages at which the accuracy is reported.
    threshold : float, default=0.9
        ``wrong_confident`` counts the wrong answers with confidence at least this.

    Returns
    -------
    summary : dict
        ``n``, ``accuracy``, ``ece``, ``brier`` (None without ``proba``),
        ``wrong_confident`` and ``accuracy_at`` (coverage -> accuracy).

    Examples
    --------
    >>> from skslice import calibration_summary
    >>> s = calibration_summary(["a", "b", "b"], ["a", "b", "a"], [0.9, 0.8, 0.95])
    >>> s["n"], s["wrong_confident"], s["accuracy_at"][0.5]
    (3, 1, 0.5)
    """
    y_true = np.asarray(y_true)
    correct = y_true == np.asarray(y_pred)
    c, p = _check_pair(correct, confidence)
    return {
        "n": int(c.size),
        "accuracy": float(c.mean()) if c.size else float("nan"),
        "ece": expected_calibration_error(c, p, n_bins),
        "brier": None if proba is None else brier_score(y_true, proba, classes),
        "wrong_confident": int(np.sum(~c & (p >= threshold))),
        "accuracy_at": {cov: accuracy_at_coverage(c, p, cov) for cov in coverages},
    }


class TemperatureScaling:
    """Temperature scaling of probability vectors: ``softmax(log p / T)``.

    ``T`` minimises the negative log-likelihood of held-out labels; ``T > 1``
    softens overconfident probabilities. The order of the classes, and so the
    answer, never changes.
    """

    def __init__(self, bounds: tuple[float, float] = (0.05, 50.0)):
        self.bounds = bounds

    @staticmethod
    def _scaled(logp: np.ndarray, T: float) -> np.ndarray:
        z = logp / T
        z = z - z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)

    @staticmethod
    def _log(P: np.ndarray) -> np.ndarray:
        return np.log(np.clip(np.asarray(P, dtype=np.float64), 1e-12, None))

    def fit(self, P, y_index) -> TemperatureScaling:
        """Fit ``T`` on probabilities ``P`` (n, c) and true column indices ``y_index``."""
        from scipy.optimize import minimize_scalar

        logp = self._log(P)
        y = np.asarray(y_index, dtype=np.int64)
        rows = np.arange(y.size)

        def nll(log_t):
            q = self._scaled(logp, float(np.exp(log_t)))
            return -np.mean(np.log(np.clip(q[rows, y], 1e-300, None)))

        lo, hi = np.log(self.bounds[0]), np.log(self.bounds[1])
        res = minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
        self.temperature_ = float(np.exp(res.x))
        return self

    def transform(self, P) -> np.ndarray:
        """Scaled probabilities, row by row."""
        return self._scaled(self._log(P), self.temperature_)
