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
    "log_distance_answer",
    "log_distance_any",
    "log_size_upper_answer",
    "log_size_upper_best",
    "log_vote_mean",
    "log_vote_min",
    "vote_share",
    "log_size_joint_answer",
    "log_size_joint_best",
)

#: The inputs of the learned score when ``known_score_inputs`` is None.
DEFAULT_INPUTS = FEATURES[:8]

#: Probabilities and size plausibilities below this are taken as this before the log.
FLOOR = 1e-3

#: Added to a normalised distance before the log (a copy of a training view is at 0).
DISTANCE_FLOOR = 0.05

#: At most this many training views per class measure its typical neighbour distance.
SCALE_SAMPLES = 400

#: Samples whose distances are computed at once (a block of CHUNK x training views).
CHUNK = 256

#: Normalised distances are taken as at most this (a class with no training view).
FAR = 1e3


def answer_features(
    decision: dict,
    agreement,
    occluded,
    observed_share,
    distances=None,
    size_upper=None,
    votes=None,
    size_joint=None,
) -> np.ndarray:
    """Return what each answer looks like, one row per sample (columns :data:`FEATURES`).

    ``decision`` is the library's decision (combined probability, renormalised
    and model probabilities, size plausibilities); ``agreement`` the
    probability the model of one slice fewer gives the answer; ``occluded``
    and ``observed_share`` (observed slices over ``K``) describe the cloud;
    ``distances`` (two columns, see :meth:`FeatureNovelty.distances`) the
    normalised distance to the answer's and to any class's training views,
    None for none known (columns of 0); ``size_upper`` the size plausibilities
    with every box taken as an upper bound (only a box too large counts, as
    for an occluded cloud), None: ``decision``'s; ``votes`` (three columns,
    see :func:`slice_votes`) the mean and the lowest probability of the
    answer over the models of every slice count and the share of them whose
    answer it is, None: columns of 0 (the first two as logs); ``size_joint``
    the size plausibilities of the three extents together
    (:meth:`~skslice._size.SizeModel.joint_pvalues`), None: ``decision``'s
    per-dimension ones. Nothing depends on the
    number of classes except through the entropy, which is divided by its
    largest value.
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
    if distances is None:
        columns += [np.zeros(n), np.zeros(n)]
    else:
        dist = np.asarray(distances, dtype=float).reshape(n, 2)
        columns += list(np.log(np.minimum(dist, FAR) + DISTANCE_FLOOR).T)
    upper = size if size_upper is None else np.asarray(size_upper, dtype=float)
    columns += [
        np.log(np.maximum(upper[rows, top], FLOOR)),
        np.log(np.maximum(upper.max(axis=1), FLOOR)),
    ]
    if votes is None:
        columns += [np.zeros(n)] * 3
    else:
        v = np.asarray(votes, dtype=float).reshape(n, 3)
        columns += [np.log(np.maximum(v[:, 0], FLOOR)), np.log(np.maximum(v[:, 1], FLOOR))]
        columns.append(v[:, 2])
    joint = size if size_joint is None else np.asarray(size_joint, dtype=float)
    columns += [
        np.log(np.maximum(joint[rows, top], FLOOR)),
        np.log(np.maximum(joint.max(axis=1), FLOOR)),
    ]
    return np.column_stack(columns)


def slice_votes(probabilities, hits, used) -> np.ndarray:
    """Return how the models of every slice count agree with an answer, one row per sample.

    Parameters
    ----------
    probabilities : ndarray of shape (n_samples, n_slices)
        The probability the model of each slice count (of the answering
        model's view set) gives the answer.
    hits : ndarray of bool, shape (n_samples, n_slices)
        Whether the answer is that model's most probable class.
    used : ndarray of bool, shape (n_samples, n_slices)
        The slice counts that count: every one for a whole view, those of
        the observed slices for an occluded one (at least the first).

    Returns
    -------
    votes : ndarray of shape (n_samples, 3)
        The mean and the lowest of ``probabilities`` over the slice counts
        used, and the share of them whose answer it is.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._open_set import slice_votes
    >>> p = np.array([[0.9, 0.6, 0.3]])
    >>> slice_votes(p, p > 0.5, np.array([[True, True, False]])).round(2).tolist()
    [[0.75, 0.6, 1.0]]
    """
    used = np.asarray(used, dtype=bool)
    count = np.maximum(used.sum(axis=1), 1)
    p = np.asarray(probabilities, dtype=float)
    mean = np.where(used, p, 0.0).sum(axis=1) / count
    low = np.where(used, p, np.inf).min(axis=1)
    share = np.where(used, np.asarray(hits, dtype=bool), False).sum(axis=1) / count
    return np.column_stack([mean, np.where(np.isfinite(low), low, 0.0), share])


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

    def fit(self, F_known, F_unknown, columns=None) -> KnownScore:
        """Fit on the features of answers about known (label 1) and unknown objects (label 0).

        The two sets weigh the same whatever their sizes; ``columns`` (indices
        into the rows of :func:`answer_features`, None: all) are the inputs.
        """
        from sklearn.linear_model import LogisticRegression

        F = np.vstack([F_known, F_unknown])
        self.columns_ = np.arange(F.shape[1]) if columns is None else np.asarray(columns, int)
        F = F[:, self.columns_]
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
        F = np.asarray(F, dtype=float)
        # a score saved before ``columns_`` existed took the first columns
        columns = getattr(self, "columns_", np.arange(self.mean_.size))
        z = ((F[:, columns] - self.mean_) / self.scale_) @ self.coef_
        return 1.0 / (1.0 + np.exp(-(z + self.intercept_)))


def _sq_distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Return the squared Euclidean distances between the rows of ``A`` and of ``B``.

    Summed by ``einsum`` without BLAS, so that a row's distances do not depend
    on the other rows of its batch.
    """
    A = np.ascontiguousarray(A, dtype=np.float64)
    B = np.ascontiguousarray(B, dtype=np.float64)
    cross = np.einsum("ij,kj->ik", A, B, optimize=False)
    sq = np.einsum("ij,ij->i", A, A)[:, None] + np.einsum("ij,ij->i", B, B)[None, :]
    return np.maximum(sq - 2.0 * cross, 0.0)


class FeatureNovelty:
    """How far a sample lies from the training views, in the library's projected features.

    Keeps the projected features of the training views (float32, exact
    duplicates such as a view's mirrorings once per class). For a sample
    answered by the model of ``k`` slices, the distance to a class is the
    Euclidean distance over the first ``k`` slices to its nearest training
    view of that class, divided by the class's typical distance: the median,
    over (at most :data:`SCALE_SAMPLES`) of the class's training views, of the
    distance of a view to its nearest training view of the class in another
    group (a view's mirrorings and occluded copy share its group and are left
    out, as a new viewpoint would not have them). 1 is then as far as a new
    viewpoint of the class usually is.
    """

    def fit(self, features, y, groups, n_classes: int, width: int) -> FeatureNovelty:
        """Keep the training views ``features`` (class indices ``y``) and measure the scales."""
        X = np.asarray(features, dtype=np.float32)
        y = np.asarray(y, dtype=np.int64)
        groups = np.asarray(groups)
        keep = []
        for c in range(n_classes):
            rows = np.flatnonzero(y == c)
            _, first = np.unique(X[rows], axis=0, return_index=True)
            keep.append(rows[np.sort(first)])
        keep = np.concatenate(keep)
        self.features_, self.labels_, self.groups_ = X[keep], y[keep], groups[keep]
        self.width_ = int(width)
        n_slices = X.shape[1] // self.width_
        self.scales_ = np.ones((n_classes, n_slices))
        for c in range(n_classes):
            rows = np.flatnonzero(self.labels_ == c)
            if rows.size < 2:
                continue
            probe = rows[np.linspace(0, rows.size - 1, min(SCALE_SAMPLES, rows.size)).astype(int)]
            other = self.groups_[probe][:, None] != self.groups_[rows][None, :]
            for k in range(1, n_slices + 1):
                cols = slice(0, k * self.width_)
                d2 = _sq_distances(self.features_[probe, cols], self.features_[rows, cols])
                near = np.sqrt(np.where(other, d2, np.inf).min(axis=1))
                near = near[np.isfinite(near)]
                scale = float(np.median(near)) if near.size else 0.0
                self.scales_[c, k - 1] = scale if scale > 0 else 1.0
        return self

    def distances(self, features, n_slices, answer) -> np.ndarray:
        """Return per sample the normalised distance to the answer's class and to any class.

        Parameters
        ----------
        features : ndarray of shape (n_samples, n_features)
            Projected features of the samples.
        n_slices : array-like of int, shape (n_samples,)
            The slice count of each sample's answering model.
        answer : array-like of int, shape (n_samples,)
            Each sample's answer (class index).

        Returns
        -------
        distances : ndarray of shape (n_samples, 2)
            Distance to the nearest training view of the answer, and the
            smallest over the classes, each divided by its class's scale; a
            class without training views counts as infinitely far.
        """
        n_classes = self.scales_.shape[0]
        n_slices = np.asarray(n_slices, dtype=np.int64)
        answer = np.asarray(answer, dtype=np.int64)
        out = np.full((len(answer), 2), np.inf)
        features = np.asarray(features)
        present = np.unique(self.labels_)
        for k in np.unique(n_slices):
            cols = slice(0, int(k) * self.width_)
            ref = self.features_[:, cols]
            every = np.flatnonzero(n_slices == k)
            for start in range(0, every.size, CHUNK):
                rows = every[start : start + CHUNK]
                d2 = _sq_distances(features[rows, cols], ref)
                per_class = np.full((rows.size, n_classes), np.inf)
                for c in present:
                    near = d2[:, self.labels_ == c].min(axis=1)
                    per_class[:, c] = np.sqrt(near) / self.scales_[c, k - 1]
                out[rows, 0] = per_class[np.arange(rows.size), answer[rows]]
                out[rows, 1] = per_class.min(axis=1)
        return out
