"""A learned score of how likely an answer is to be about an object of the library.

The library (:class:`~skslice.ObjectUnityLibrary` with ``unknown_score="learned"``)
holds classes out at fit: the models fitted on the other classes answer the held-out
views of every class, and a logistic regression learns, from what those answers
look like, which views were of a class the models knew. This module holds what an
answer looks like (:func:`answer_features`) and the fitted regression
(:class:`KnownScore`); the library does the holding out.
"""

from __future__ import annotations

import numpy as np

#: Names of the columns of :func:`answer_features`.
FEATURES = (
    "log_probability",
    "margin",
    "entropy",
    "log_size_answer",
    "log_size_best",
    "log_agreement",
    "occluded",
    "observed_share",
)

#: Probabilities and size plausibilities below this are taken as this before the log.
FLOOR = 1e-3


def answer_features(decision: dict, agreement, occluded, observed_share) -> np.ndarray:
    """Return what each answer looks like, one row per sample (columns :data:`FEATURES`).

    ``decision`` is the library's decision (combined probability, renormalised
    and model probabilities, size plausibilities); ``agreement`` the
    probability the model of one slice fewer gives the answer; ``occluded``
    and ``observed_share`` (observed slices over ``K``) describe the cloud.
    Nothing depends on the number of classes except through the entropy,
    which is divided by its largest value.
    """
    proba = np.asarray(decision["proba"], dtype=float)
    n, c = proba.shape
    top = np.asarray(decision["top"])
    rows = np.arange(n)
    srt = np.sort(proba, axis=1)
    margin = srt[:, -1] - srt[:, -2] if c > 1 else np.ones(n)
    p = np.array([ps[b] for ps, b in zip(decision["probs"], decision["best"])]).reshape(n, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ent = -np.where(p > 0, p * np.log(p), 0.0).sum(axis=1) / max(np.log(c), 1e-12)
    size = np.asarray(decision["size_pvalues"], dtype=float)
    columns = [
        np.log(np.maximum(decision["confidence"], FLOOR)),
        margin,
        ent,
        np.log(np.maximum(size[rows, top], FLOOR)),
        np.log(np.maximum(size.max(axis=1), FLOOR)),
        np.log(np.maximum(np.asarray(agreement, dtype=float), FLOOR)),
        np.asarray(occluded, dtype=float),
        np.asarray(observed_share, dtype=float),
    ]
    return np.column_stack(columns)


class KnownScore:
    """A logistic regression on standardised answer features: P(the object is known).

    Stored as plain arrays (a library file holds no estimator for it).

    Parameters
    ----------
    C : float, default=1.0
        Inverse regularisation strength of the regression.
    """

    def __init__(self, C: float = 1.0):
        self.C = float(C)

    def fit(self, F_known, F_unknown) -> KnownScore:
        """Fit on the features of answers about known (label 1) and unknown objects (label 0).

        The two sets weigh the same whatever their sizes.
        """
        from sklearn.linear_model import LogisticRegression

        F = np.vstack([F_known, F_unknown])
        t = np.r_[np.ones(len(F_known)), np.zeros(len(F_unknown))]
        self.mean_ = F.mean(axis=0)
        scale = F.std(axis=0)
        self.scale_ = np.where(scale > 1e-12, scale, 1.0)
        reg = LogisticRegression(C=self.C, class_weight="balanced", max_iter=1000)
        reg.fit((F - self.mean_) / self.scale_, t)
        self.coef_ = reg.coef_.ravel().copy()
        self.intercept_ = float(reg.intercept_[0])
        return self

    def score(self, F) -> np.ndarray:
        """Return P(known) per row of answer features."""
        z = ((np.asarray(F, dtype=float) - self.mean_) / self.scale_) @ self.coef_
        return 1.0 / (1.0 + np.exp(-(z + self.intercept_)))
