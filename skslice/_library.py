"""The library of classifiers that recognises occluded objects by "object unity".

One classifier per view set and slice count
``k = 1..K``, trained on the first ``k`` slices of every training view of that
view set; at test time the view set(s) come from the area of the face the
camera views, the slice count from occlusion, and among the models consulted
the most confident answer wins; its probability is then calibrated.
"""

from __future__ import annotations

import contextlib
import functools
from numbers import Integral, Real

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.decomposition import PCA
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import (
    check_consistent_length,
    check_is_fitted,
    column_or_1d,
    validate_data,
)

from ._calibration import TemperatureScaling
from ._descriptor import DeferredDescriptorBatch, DescriptorBatch
from ._open_set import (
    DEFAULT_INPUTS,
    FEATURES,
    FeatureNovelty,
    KnownScore,
    answer_features,
    slice_votes,
)
from ._size import SizeModel
from ._trees import stack_trees, unstack_trees
from ._view_sets import candidate_view_sets

__all__ = [
    "ObjectUnityLibrary",
    "default_estimator",
    "published_estimator",
]

ALL_VIEWS = "all"


def default_estimator():
    """Return skslice's default classifier: gradient-boosted trees on the projected slices.

    ``HistGradientBoostingClassifier(max_iter=60, max_bins=63, random_state=0)``,
    used by :class:`ObjectUnityLibrary` together with ``slice_components=16``. Its
    probabilities come from a log-loss fit. See the Notes of
    :class:`ObjectUnityLibrary` for the measurement against
    :func:`published_estimator`, and :doc:`/method` for the iterations and bins,
    against scikit-learn's 100 iterations and 255 bins: on 2,083 objects of
    synthetic scenes 86.0 % right against 85.0 %, and the 25-object library
    fits its models in about two thirds of the time; on 870 clouds of
    synthetic scenes (10 objects) 97.3 % right at 90 % coverage against
    97.6 %, expected calibration error 0.021 against 0.019 (held-out views
    0.014 against 0.019).

    Returns
    -------
    estimator : HistGradientBoostingClassifier
        A new, unfitted ``HistGradientBoostingClassifier(max_iter=60, max_bins=63,
        random_state=0)``.

    Examples
    --------
    >>> from skslice import default_estimator
    >>> default_estimator().max_iter, default_estimator().max_bins
    (60, 63)
    """
    return HistGradientBoostingClassifier(max_iter=60, max_bins=63, random_state=0)


def published_estimator():
    """Return the authors' classifier: scaling, then an RBF SVM calibrated by sigmoid, cv=3.

    Returns
    -------
    estimator : Pipeline
        ``StandardScaler() -> CalibratedClassifierCV(SVC(gamma="auto"),
        method="sigmoid", cv=3)``, as in the authors' code.

    Examples
    --------
    >>> from skslice import published_estimator
    >>> published_estimator().steps[-1][0]
    'calibratedclassifiercv'
    """
    return make_pipeline(
        StandardScaler(),
        CalibratedClassifierCV(SVC(gamma="auto"), method="sigmoid", cv=3),
    )


#: The threshold of ``unknown_threshold="auto"`` for a library that held no
#: views out at fit (``calibration=None``), and for libraries saved before
#: ``auto_threshold_`` existed (see :doc:`/calibration`).
UNKNOWN_THRESHOLD = 0.6

#: ``unknown_threshold="auto"`` rejects this share of the held-out views (of every kind).
AUTO_FALSE_REJECTS = 0.05

#: A kind of training view with fewer held-out views than this does not set a threshold alone.
MIN_KIND_VIEWS = 20

#: Lowest temperature of the answer: calibration may sharpen underconfident
#: answers, by at most this much (a held-out split answered all right would
#: otherwise drive the temperature to 0 and make every answer certain).
MIN_TEMPERATURE = 0.8

#: ``unknown_score="sized"``: the answer's size plausibility at which its probability counts whole.
SIZED_SCALE = 0.2

#: ``unknown_score="learned"`` deals the classes into this many folds, each held out once.
KNOWN_SCORE_FOLDS = 2

#: Per-model calibrations: the value of ``calibration`` -> the method of each model.
PER_MODEL = {"model-temperature": "temperature", "sigmoid": "sigmoid", "isotonic": "isotonic"}

#: Batches up to this many samples are predicted with one OpenMP thread.
SMALL_BATCH = 1000


@functools.lru_cache(maxsize=1)
def _threadpools():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _few_threads(n_rows: int):
    """One OpenMP thread while predicting a small batch.

    HistGradientBoosting predicts with OpenMP threads on every core; when
    another process keeps a core busy, its threads wait for each other at
    every barrier. Recognising 10 objects from their clouds beside a BLAS job
    on two cores (15 calls): median 53 ms, worst 3.3 s with all threads;
    median 45 ms, worst 93 ms with this. Idle: 17.7 and 19.5 ms (noise level).
    """
    if n_rows > SMALL_BATCH:
        return contextlib.nullcontext()
    return _threadpools().limit(limits=1, user_api="openmp")


def _project(pca: PCA, X: np.ndarray) -> np.ndarray:
    """``pca.transform(X)``, each row computed on its own (independent of the batch).

    A BLAS product rounds a row differently depending on the shape of the
    batch it sits in. Here identical images (padded or empty slices, which are
    many) would then get features a few ulps apart, the trees would put split
    thresholds between them, and a sample's prediction would depend on which
    other samples it was predicted with. ``einsum`` without BLAS sums each
    output in a fixed order, which depends on the memory layout of its
    operands: both are made C-contiguous (a fitted PCA's components are a
    strided view, a loaded one's are contiguous), so that a library predicts
    the same after pickling.
    """
    centred = np.ascontiguousarray(X - pca.mean_)
    return np.einsum("ij,kj->ik", centred, np.ascontiguousarray(pca.components_), optimize=False)


def _temper(P: np.ndarray, T: float) -> np.ndarray:
    """Scale rows of probabilities by temperature ``T``: ``p ** (1 / T)``, renormalised.

    Classes of probability 0 (not in a model) stay at 0.
    """
    with np.errstate(divide="ignore"):
        z = np.log(P) / T
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def _fit_one(estimator, X, y):
    classes = np.unique(y)
    if classes.size == 1:
        return _Constant(classes[0])
    return clone(estimator).fit(X, y)


class _Constant:
    """A view set with a single class: it always answers that class, surely."""

    def __init__(self, label):
        self.classes_ = np.array([label])

    def predict_proba(self, X):
        return np.ones((np.asarray(X).shape[0], 1))


class _Rows:
    """The per-sample metadata of some rows of a batch (what planning and the size check read)."""

    def __init__(self, batch, rows: np.ndarray):
        for name in ("n_observed_slices", "occluded", "face_areas", "viewed_face"):
            setattr(self, name, getattr(batch, name)[rows])

    def __len__(self) -> int:
        return len(self.occluded)


class _Tempered:
    """A fitted classifier whose probabilities go through temperature scaling."""

    def __init__(self, estimator, scaling: TemperatureScaling):
        self.estimator = estimator
        self.scaling = scaling
        self.classes_ = estimator.classes_

    @property
    def temperature_(self) -> float:
        return self.scaling.temperature_

    @property
    def n_features_in_(self) -> int:
        return self.estimator.n_features_in_

    def predict_proba(self, X):
        return self.scaling.transform(self.estimator.predict_proba(X))


def _calibrate_one(estimator, method: str, X, y):
    """``estimator`` (fitted) calibrated on the held-out ``X, y`` by ``method``."""
    if isinstance(estimator, _Constant):
        return estimator
    if method == "temperature":
        index = {label: j for j, label in enumerate(estimator.classes_)}
        keep = np.array([label in index for label in y], dtype=bool)
        if not keep.any():
            return estimator
        scaling = TemperatureScaling().fit(
            estimator.predict_proba(X[keep]), [index[label] for label in y[keep]]
        )
        return _Tempered(estimator, scaling)
    from sklearn.frozen import FrozenEstimator

    return CalibratedClassifierCV(FrozenEstimator(estimator), method=method).fit(X, y)


def _rewrap(old, new):
    """Return the fitted model ``new`` in the calibration of ``old`` (its calibrator kept).

    ``old`` is a model of the library before :meth:`ObjectUnityLibrary.fit`
    refits it (``refit``): a bare model (``new`` replaces it), a
    :class:`_Tempered` one (the temperature kept) or a
    :class:`~sklearn.calibration.CalibratedClassifierCV` on a frozen model
    (its calibrators kept, the frozen model replaced). When ``new`` knows
    other classes than ``old``'s model (a view set one of whose classes had
    only held-out views), a calibrated ``old`` is kept as it is.
    """
    import copy

    from sklearn.frozen import FrozenEstimator

    if isinstance(old, _Tempered):
        same = np.array_equal(old.estimator.classes_, new.classes_)
        return _Tempered(new, old.scaling) if same else old
    if isinstance(old, CalibratedClassifierCV):
        if not np.array_equal(old.classes_, new.classes_):
            return old
        frozen = FrozenEstimator(new)
        out = copy.copy(old)
        out.estimator = frozen
        out.calibrated_classifiers_ = []
        for pair in old.calibrated_classifiers_:
            pair = copy.copy(pair)
            pair.estimator = frozen
            out.calibrated_classifiers_.append(pair)
        return out
    return new


def _merge_consultations(parts: dict, rows: np.ndarray) -> dict:
    """Join consultations of disjoint subsets of ``rows`` into one, in the order of ``rows``.

    ``parts`` maps a key to ``(subset, consultation)``, the subset's rows in
    increasing order and its :meth:`ObjectUnityLibrary._consult_untempered`.
    """
    where = {r: i for i, r in enumerate(rows.tolist())}
    out = {}
    for subset, c in parts.values():
        at = [where[r] for r in subset.tolist()]
        for name, value in c.items():
            if isinstance(value, np.ndarray):
                if name not in out:
                    out[name] = np.empty((rows.size, *value.shape[1:]), dtype=value.dtype)
                out[name][at] = value
            else:
                slots = out.setdefault(name, [None] * rows.size)
                for i, v in zip(at, value):
                    slots[i] = v
    return out


def _uses_distances(columns) -> bool:
    """Return whether the learned score's input ``columns`` include a distance."""
    return any(FEATURES[j].startswith("log_distance") for j in columns)


def _shuffled_class_groups(y, groups, min_groups: int, random_state: int) -> list:
    """Per class with at least ``min_groups`` groups: its rows and each row's rank of group.

    The groups of each such class are shuffled (one generator for all
    classes, in the order of the classes); ``rank[i]`` is the place of row
    ``i``'s group in its class's shuffled order. When fewer than two classes
    qualify, the list is empty (nothing is held out).
    """
    y = np.asarray(y)
    groups = np.asarray(groups)
    rng = np.random.default_rng(random_state)
    out = []
    for c in np.unique(y):
        rows = np.flatnonzero(y == c)
        ids, of_row = np.unique(groups[rows], return_inverse=True)
        if ids.size < min_groups:
            continue
        place = np.empty(ids.size, dtype=np.int64)
        place[np.searchsorted(ids, rng.permutation(ids))] = np.arange(ids.size)
        out.append((rows, place[of_row], ids.size))
    return out if len(out) >= 2 else []


def calibration_split(y, groups, fraction: float, random_state: int = 0) -> np.ndarray:
    """Which samples to hold out for calibration: a ``fraction`` of each class's groups.

    Whole groups are held out (a view, its mirrorings and its occluded copies
    are near-copies and must stay on one side). A class with fewer than five
    groups is not held out at all; when fewer than two classes would be held
    out, nothing is.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._library import calibration_split
    >>> y = np.repeat(["a", "b"], 20)
    >>> held = calibration_split(y, np.arange(40) // 2, 0.2)
    >>> int(held.sum()), bool(held[0] == held[1])
    (8, True)
    """
    held = np.zeros(np.asarray(y).size, dtype=bool)
    for rows, rank, n_groups in _shuffled_class_groups(y, groups, 5, random_state):
        held[rows] = rank < max(1, round(fraction * n_groups))
    return held


def crossfit_folds(y, groups, n_folds: int, random_state: int = 0) -> np.ndarray:
    """Deal each class's groups into ``n_folds`` folds for cross-fitting; -1: never held out.

    The groups of a class are shuffled (one generator for all classes, in
    the order of the classes) and dealt in turn, so that each fold holds
    ``1 / n_folds`` of every class's groups, give or take one. Whole groups
    go to one fold (a view, its mirrorings and its occluded copies). A class
    with fewer than five groups, or fewer than ``n_folds``, is never held
    out (-1); when fewer than two classes would be held out, nothing is.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._library import crossfit_folds
    >>> y = np.repeat(["a", "b"], 20)
    >>> fold = crossfit_folds(y, np.arange(40) // 2, 5)
    >>> np.bincount(fold).tolist(), bool(fold[0] == fold[1])
    ([8, 8, 8, 8, 8], True)
    """
    n_folds = int(n_folds)
    fold = np.full(np.asarray(y).size, -1, dtype=np.int64)
    for rows, rank, _ in _shuffled_class_groups(y, groups, max(5, n_folds), random_state):
        fold[rows] = rank % n_folds
    return fold


def lowest_quantile(scores, kinds) -> float:
    """Return the lowest, over the kinds of views, of each kind's ``AUTO_FALSE_REJECTS`` quantile.

    The threshold below which at most ``AUTO_FALSE_REJECTS`` of the views of
    every kind fall. A kind with fewer than ``MIN_KIND_VIEWS`` views does not
    count on its own; when no kind has that many, the quantile of all views.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._library import lowest_quantile
    >>> scores = np.r_[np.linspace(0.5, 1, 40), np.linspace(0.2, 1, 40)]
    >>> kinds = np.repeat(["grid", "table"], 40)
    >>> round(lowest_quantile(scores, kinds), 3), round(lowest_quantile(scores, None), 3)
    (0.24, 0.281)
    """
    scores = np.asarray(scores, dtype=float)
    if kinds is None:
        return float(np.quantile(scores, AUTO_FALSE_REJECTS))
    kinds = np.asarray(kinds)
    names, counts = np.unique(kinds, return_counts=True)
    big = names[counts >= MIN_KIND_VIEWS]
    if big.size == 0:
        return float(np.quantile(scores, AUTO_FALSE_REJECTS))
    return float(min(np.quantile(scores[kinds == k], AUTO_FALSE_REJECTS) for k in big))


def threshold_kinds(view_kinds, occluded) -> np.ndarray:
    """Return the kind of each training view for the automatic thresholds.

    Its kind of view (``view_kinds``; none: one kind), whole or occluded:
    the occluded copies of the training views are answered less confidently
    than the whole views, as the objects cut by their neighbours in a
    cluttered frame are.

    Examples
    --------
    >>> from skslice._library import threshold_kinds
    >>> threshold_kinds(["grid", "table"], [None, True]).tolist()
    ['grid whole', 'table occluded']
    >>> threshold_kinds(None, [False, True]).tolist()
    ['whole', 'occluded']
    """
    state = np.where([o is True for o in occluded], "occluded", "whole")
    if view_kinds is None:
        return state
    return np.char.add(np.char.add(np.asarray(view_kinds).astype(str), " "), state)


def default_groups(batch: DescriptorBatch, y) -> np.ndarray:
    """Calibration groups when none are given: one label and one measured box per group.

    Mirrorings of a view share its box, so they fall into one group; samples
    without a measured box are groups of their own.
    """
    keys = {}
    out = np.empty(len(batch), dtype=np.int64)
    for i in range(len(batch)):
        fa = batch.face_areas[i]
        key = (y[i], tuple(fa.tolist())) if np.isfinite(fa).all() else ("#", i)
        out[i] = keys.setdefault(key, len(keys))
    return out


class ObjectUnityLibrary(ClassifierMixin, BaseEstimator):
    """A library of classifiers, one per view set and slice count ("object unity").

    For each view set and each slice count ``k = 1..K`` (``K`` the number of
    slices of the descriptor), a clone of ``estimator`` is fitted on all
    training samples of that view set, their features truncated to the first
    ``k`` slices (missing slices padded, as in the descriptor). An occluded
    object is seen only in part; since :class:`ViewNormalizer` turns its
    occluded end to the last slices, its first slices still match the first
    slices of whole training views.

    Prediction for a sample: the candidate view sets come from the area of the
    face the camera views compared with the other two faces
    (:func:`candidate_view_sets`, tolerance ``area_tolerance``); the slice
    counts are, for an occluded sample, every count from the observed one
    (at most ``K``) to ``K``, and ``K`` otherwise (``slice_rule``). A
    descriptor batch that carries the turned views of occluded samples
    (``ViewNormalizer(occluded_end="both")``, the default: the occluded end
    first instead of last) has each such sample consult the same rule on
    both orientations, each with its own observed slice count. An occluded
    sample's answer is the mean of the probability vectors of all the models
    it consulted (``combine="mean"``), or the vector of the most confident
    of them (``combine="max"``, the view as normalised and the fewer slices
    first on a tie); any other sample consults one model per view set, and
    the most confident answers.
    :meth:`explain` shows every model consulted with its probabilities.

    Knowing when it does not know. The models are fitted on most of the
    viewpoints of every object; on the others, held out, the library answers
    as at prediction (see ``combine``, on the models' own
    probabilities) and one temperature is fitted to the probability vectors
    of those answers (``calibration``), so calibration changes neither an
    answer nor, in effect, how answers rank by probability; the automatic
    unknown thresholds are taken on the same answers. Then (``refit``, the
    default) the models are refitted on every training view. The library
    also learns, per class, the distribution of the box its unoccluded
    training views measure (:class:`~skslice.ViewNormalizer`'s extents), and
    at prediction combines the two: a class whose training views make the
    observed box implausible (p-value below ``size_check``; for an occluded
    sample, only a box too large counts) gets probability 0, the others keep
    their calibrated probability. The *combined probability* of a sample's
    answer is that of its best class kept (:meth:`predict_confidence`);
    :meth:`predict_proba` renormalises the kept classes. With
    ``unknown_threshold``, :meth:`predict` answers ``unknown_label`` when the
    combined probability is below it or the size check keeps no class;
    ``"auto"`` takes the threshold that rejects at most 5 % of the held-out
    views of every kind (``auto_threshold_``): whole views and occluded
    copies, of each part of the training set that :meth:`fit` is told
    (``view_kinds``: the grid and the table views of a "grid+table" set).
    The occluded copies, answered least confidently, set it.

    Parameters
    ----------
    estimator : estimator object, default=None
        A classifier with ``predict_proba``; None uses :func:`default_estimator`
        (gradient-boosted trees). :func:`published_estimator` is the authors'
        calibrated RBF SVM (use it with ``slice_components=None``).
    view_sets : "auto", None or list of str, default=None
        None: a single view-independent set of all samples (measured best, see
        Notes); "auto": one set per view-set name found in the training
        samples, as published (one set of all samples when they have none); a
        list: those sets.
    area_tolerance : float, default=0.2
        Relative tolerance for equal face areas in the view-set rule.
    slice_rule : {"upward", "occlusion", "observed", "full"}, default="upward"
        Slice counts of the models consulted. "upward": for an occluded
        sample every count from the observed one to ``K`` (the most confident
        answer wins), ``K`` for the others; "occlusion" (the published rule):
        the observed count for an occluded sample, ``K`` for the others;
        "observed": always the observed count; "full": always ``K`` (a single
        model per view set). See Notes for the measurement.
    combine : {"mean", "max"}, default="mean"
        How an occluded sample's answer is made from the models it consulted
        (its slice counts, both orientations): the mean of their probability
        vectors, or the vector of the most confident model. The temperature
        then scales the answer's vector. Other samples consult one model per
        view set and always take the most confident. See Notes for the
        measurement.
    slice_size : int, default=None
        For plain 2-D feature arrays only: features per slice (None: the whole
        row is one slice).
    pad_value : float, default=1.0
        For plain 2-D feature arrays only: the padding value, from which the
        observed slice count of a row is read.
    slice_components : int, default=16
        When set, every slice image is first projected on this many principal
        components, learned once from the observed (unpadded) slices of the
        training samples and shared by all models; a descriptor of ``K``
        slices then has ``K * slice_components`` features. None keeps the
        images as they are (the published method).
    max_pca_samples : int, default=20000
        At most this many slice images (evenly spaced) fit the slice PCA.
    calibration : {"temperature", "model-temperature", "sigmoid", "isotonic"} or None
        How probabilities are calibrated, on held-out training views
        (``calibration_fraction`` of the viewpoints of every object, whole
        groups, see :meth:`fit`; the models are fitted on the rest).
        "temperature": one temperature for the library's answers (the
        winning model's probability vector; ``temperature_``). Per model, each
        on its own: "model-temperature" (temperature scaling), "sigmoid" or
        "isotonic" (:class:`~sklearn.calibration.CalibratedClassifierCV` on
        the frozen model); the most confident calibrated model then wins.
        None: no calibration, the models fitted on all views. Default
        "temperature". With ``refit`` the models are then refitted on all
        views.
    calibration_fraction : float, default=0.2
        Share of each object's view groups held out for calibration (one
        split; not used with ``calibration_folds``).
    calibration_folds : int or None, default=None
        None: one calibration split (``calibration_fraction``). An integer
        ``K >= 2``: cross-fitting. Every object's view groups are dealt into
        ``K`` folds (:func:`skslice._library.crossfit_folds`: whole groups, a
        viewpoint never straddles two folds); the views of each fold are
        answered by models fitted on the other folds, and the answer's
        temperature and the automatic unknown thresholds are taken on these
        answers to every training view; the models shipped are fitted on
        every view. Each model is fitted ``K + 1`` times. It needs
        ``calibration="temperature"``, ``refit=True`` and an
        ``unknown_score`` of "probability" or "sized". See :doc:`/calibration`
        for the measurement against one split.
    size_check : float or None, default=0.01
        Level of the size check: a candidate class whose training views make
        the observed size less plausible than this (:class:`SizeModel`
        p-value) gets probability 0. None: no size check.
    size_tolerance : float, default=0.2
        Relative error allowed in the size check (kernel width in log units):
        real masks stop short of the table and shrink a thin object by more
        than 10 % (see Notes).
    unknown_threshold : float, "auto" or None, default=None
        When set, :meth:`predict` answers ``unknown_label`` for a sample whose
        best candidate's combined probability is below it, or whose every
        candidate the size check rejects. "auto": ``auto_threshold_``, chosen
        at fit on the held-out views (of every kind, see :meth:`fit`). None:
        always one of the classes.
    unknown_label : str, int or None, default=None
        The answer for unknown objects; None: ``"unknown"`` for string
        classes, ``-1`` for numeric ones.
    unknown_score : {"probability", "learned", "distance", "sized"}, default="probability"
        What ``unknown_threshold`` is compared with (:meth:`known_score`):
        the combined probability of the best candidate, or "learned": the
        probability that the object is one of the library's, from a logistic
        regression on what the answer looks like (its probability, the
        margin to the second class, the entropy, the size plausibility, the
        agreement of the model of one slice fewer), learned at fit by holding
        half the classes out at a time (``KNOWN_SCORE_FOLDS``): models fitted
        on the other classes answer the held-out views of all classes. It
        needs ``calibration`` (held-out views) and at least four classes (else,
        and for a library fitted with "probability", the combined probability
        is used), and fits the models once more per fold, each on about half
        the views of half the classes (1.5 times the fit time of 10 objects).
        Measured (see :doc:`/calibration`): it rejects more unknown objects
        on synthetic scenes (49 % against 23 % of 103 at ``"auto"``) but more
        known ones on the real dev frames (10 of 32 against 3), whose masks
        cut the boxes short. "distance": ``1 / (1 + d)``, ``d`` the distance
        of the sample to the nearest training view of its answer in the
        projected features, relative to the class's typical distance between
        viewpoints (``skslice._open_set.FeatureNovelty``); measured
        weaker than the combined probability (AUROC 0.70 against 0.88 on
        synthetic scenes). "sized": the combined probability times
        ``min(1, s / SIZED_SCALE)``, ``s`` the size plausibility of the answer
        (:class:`SizeModel`; ``SIZED_SCALE`` 0.2): an answer whose box its
        class's training views make unlikely, but not below ``size_check``,
        counts for less; it needs no fit of its own and can be switched to
        and from "probability" on any library. Set at fit; a library fitted with "learned" or
        "distance" can be switched to "probability" and back (and between
        the two when its ``novelty_`` is set).
    known_score_inputs : list of str or None, default=None
        The inputs of the learned score, names of
        ``skslice._open_set.FEATURES``; None: the answer's probability,
        margin, entropy, size plausibility (of the answer and of the most
        plausible class), agreement, occlusion and observed share. Adding
        ``"log_distance_answer"`` or ``"log_distance_any"`` (the distances of
        "distance" to the answer's and to the nearest class) keeps the
        training views' projected features in the library (``novelty_``);
        ``"log_size_upper_answer"`` and ``"log_size_upper_best"`` are the size
        plausibilities with every box an upper bound (only a box too large
        counts); ``"log_size_joint_answer"`` and ``"log_size_joint_best"``
        those of the three extents together (``SizeModel.joint_pvalues``);
        ``"log_vote_mean"``, ``"log_vote_min"`` and ``"vote_share"`` how the
        models of every slice count agree with the answer. Measured in
        :doc:`/calibration`: the joint sizes reject more unknown objects of
        synthetic scenes (56 against 47 of 103 at ``"auto"``, with the upper
        bounds too) and more known real instances (9 against 5 of 32); the
        votes add nothing.
    refit : bool, default=True
        After :meth:`fit` has taken the calibration (the answer's temperature,
        or each model's calibrator) and the automatic unknown thresholds on
        the held-out views with the models fitted on the other views, refit
        every model on all the training views, as
        ``CalibratedClassifierCV(ensemble=False)`` does: the temperature, the
        calibrators and the thresholds are kept, taken from the weaker
        models. A per-model calibration keeps its calibrator on the refitted
        model. The size model is fitted on all views either way; the
        distances' training views (``novelty_``) are refitted on all views
        too; the learned score (``known_score_``) is kept as learned. False:
        the models never see the held-out views (with the groups of
        :func:`~skslice.training.train_library`, a fifth of the viewpoints
        missing from the models), as before. Nothing changes without
        held-out views (``calibration=None``). Measured (:doc:`/calibration`,
        one run each): the 25 bundled objects' default library answers 1772
        of 1,800 other views right against 1723, wrong with probability at
        least 0.9 1 against 37, expected calibration error 0.061 against 0.049
        (underconfident: the temperature was taken on the weaker models);
        synthetic scenes of 10 objects 94.6 % against 93.8 % (97.8 % against
        97.0 % at 90 % coverage), ECE 0.038 against 0.029. Every model is
        fitted twice: ``skslice train`` of the 25 objects took 228 s against
        206 s. Measured again on the code of today: 1773 against 1768 of the
        1,800 views right, ECE 0.015 against 0.014 at a temperature of 0.942
        (no longer underconfident); ``calibration_folds`` takes the
        temperature and thresholds on out-of-fold answers instead.
    n_jobs : int, default=None
        Number of models fitted in parallel (joblib).

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    n_slices_ : int
        ``K``, the slice count of the descriptor.
    view_sets_ : tuple of str
        The view sets of the library (``("all",)`` for a single set).
    estimators_ : dict
        Fitted models keyed by ``(view_set, k)``.
    slice_pca_ : PCA or None
        The per-slice projection (``slice_components`` set), else None.
    n_features_in_ : int
        Features per sample.
    calibrated_ : bool
        Whether the probabilities were calibrated (False without
        ``calibration`` or when too few views could be held out); with
        "model-temperature" each model of ``estimators_`` then has a
        ``temperature_``.
    temperature_ : float
        The temperature of the answers (``calibration="temperature"``): the
        winning model's probabilities ``p`` become ``p ** (1 / T)``,
        renormalised; 1 otherwise. At least ``MIN_TEMPERATURE`` (0.8): a
        small held-out split answered all right would otherwise make every
        answer certain.
    auto_threshold_ : float
        The threshold of ``unknown_threshold="auto"``: the 5 %
        (``AUTO_FALSE_REJECTS``) quantile of the combined probabilities of the
        held-out views' answers (with the size check as fitted), so that 5 %
        of them would be answered unknown: the lowest of the quantiles of
        every kind of view (``skslice._library.threshold_kinds``: whole and occluded, of
        each of the ``view_kinds`` of fit), so that at most 5 % of the
        held-out views of every kind would be; :data:`UNKNOWN_THRESHOLD` when
        no view was held out.
    auto_thresholds_ : dict
        Each kind's 5 % quantile of the combined probabilities of its
        held-out views, by kind (``"whole"``, ``"occluded"``, or with
        ``view_kinds`` e.g. ``"table occluded"``); empty when no view was
        held out.
    size_model_ : SizeModel or None
        The size distributions of the classes' unoccluded training views.
    known_score_ : KnownScore or None
        The learned known-object score (``unknown_score="learned"`` at fit),
        else None.
    auto_known_threshold_ : float
        With ``known_score_``: the threshold of ``unknown_threshold="auto"``
        for the learned score, its 5 % quantile on the held-out views'
        answers (the lowest over the kinds, as ``auto_threshold_``).
    novelty_ : FeatureNovelty or None
        The projected features of the fitting views (float32, exact
        duplicates once per class: 7,800 of the 12,960 training views of 10
        objects, 3.5 MB) and each class's typical neighbour distance per slice
        count, kept with ``unknown_score="distance"`` or distance inputs of the
        learned score; else None.
    auto_distance_threshold_ : float
        The threshold of ``unknown_threshold="auto"`` for "distance" (its 5 %
        quantile on the held-out views, the lowest over the kinds),
        :data:`UNKNOWN_THRESHOLD` without ``novelty_``.
    auto_sized_threshold_ : float
        The threshold of ``unknown_threshold="auto"`` for "sized", taken as
        ``auto_threshold_`` (fitted with every library).

    Notes
    -----
    Measured on 6 bundled objects (cracker box, sugar box, soup can, mustard
    bottle, mug, foam brick), training views on a 15° grid ×4 mirrors, each
    with one copy occluded by :func:`skslice.datasets.occlude_views`; test
    views on a 30° grid offset by 7.5° (432 views), clean and with 30–50 % of
    each view hidden behind a straight edge (``benchmarks/bench_library.py``
    runs the default against the published classifier on 10 objects;
    ``benchmarks/bench_ablation.py`` repeats the ablation on a 20° grid):

    ==========================================  =====  ========  =========
    configuration                               clean  occluded  fit (2 cores, loaded)
    ==========================================  =====  ========  =========
    published SVM, no occluded training views   0.947  0.556     398 s
    published SVM + occluded training views     0.954  0.708     139 s
    16 slice components + boosted trees         0.993  0.921     75 s
    same, published view sets ("auto")          0.956  0.880     141 s
    same, K-slice model only (``"full"``)       0.993  0.912     63 s
    ==========================================  =====  ========  =========

    So the defaults are: :func:`default_estimator` on ``slice_components=16``,
    a single view set, and models of the observed slice count for occluded
    samples. The published view-set split did not help (it hurt by 4 points
    clean and occluded) and is kept as ``view_sets="auto"``; the
    observed-slice models help a little under occlusion (0.921 against
    0.912). Training on occluded copies of the
    training views is what lifts occluded accuracy most.

    Calibration, measured on 10 objects (default training views; 1,440
    held-out views whole and 20-60 % hidden; 257 clouds of known objects cut
    out of 60 synthetic cluttered scenes; the size check on; expected
    calibration error over 10 bins; :doc:`/calibration` has the runs of
    ``benchmarks/bench_calibration.py``, the other methods and the real
    frames):

    ===============================  ========  ==========  ==========
    calibration                      ECE held  ECE scenes  scenes at
                                     out       (Brier)     90 % cov.
    ===============================  ========  ==========  ==========
    none (models on 80 % of views)   0.023     0.042 .080  0.983
    one temperature per model        0.017     0.039 .081  0.983
    one for the answer (default)     0.014     0.032 .080  0.983
    ===============================  ========  ==========  ==========

    One temperature per model changes how answers of different slice-count
    models rank against each other; one temperature for the answer, fitted
    on the library's own answers to the held-out views, keeps the
    uncalibrated answers and (all but exactly) their ranking, and measured
    the lowest calibration error. Sigmoid and isotonic calibration per model
    measured worse. The size check raises the accuracy in every
    configuration. With a tolerance of 0.1 instead of 0.2 it rejected the true class of 4 of the 22
    real instances of the cuboid dev sequence (thin boxes, whose real masks
    stop short of the table); with 0.2, none.

    Slice counts for occluded objects of cluttered scenes, measured with the
    25 bundled objects (default training views) on the objects of 300
    synthetic scenes (``benchmarks/bench_training_views.py``'s, seed 11),
    by hidden fraction (:doc:`/method` has the whole table and the analysis
    of the errors):

    ===================  ============  ===========  ===========  ===========
    slice_rule           scenes        10-30 %      30-50 %      50-100 %
    ===================  ============  ===========  ===========  ===========
    "occlusion"          DepthNoise    96/176       19/39        13/38
    "upward" (default)   DepthNoise    108/176      22/39        15/38
    "occlusion"          SensorModel   79/176       17/39        5/31
    "upward" (default)   SensorModel   85/176       20/39        8/31
    "upward", both ends  DepthNoise    110/176      26/39        15/38
    "upward", both ends  SensorModel   86/176       21/39        8/31
    ===================  ============  ===========  ===========  ===========

    (The most confident model, ``combine="max"``, on the grid library of
    then. "Both ends": with ``ViewNormalizer(occluded_end="both")``, each
    occluded object also consulting the models on its view turned the other
    way round.)

    How an occluded object's answer is made from its models (``combine``),
    chosen on 600 other scenes (seed 21) and confirmed on these 300, with one
    library of the 25 objects trained on the grid and 108 modelled table
    views per mesh; right answers among the objects at least 10 % hidden, and
    the real dev frames with that one library ("as before": the view as
    normalised only; "both": also its turned view; :doc:`/method` has every
    rule compared):

    ==========================  =======  =======  =======  =======  ===========
    occluded object's answer    seed 21  seed 21  seed 11  seed 11  real C, A
    (objects >= 10 % hidden)    clean    model    clean    model
    ==========================  =======  =======  =======  =======  ===========
    most confident, as before   290/552  237/548  138/253  110/246  13/22, 7/10
    most confident, both        296/552  236/548  131/253  117/246  12/22, 7/10
    mean, both (default)        331/552  256/548  147/253  125/246  16/22, 8/10
    ==========================  =======  =======  =======  =======  ===========

    Whole objects are answered alike by every rule (the held-out views:
    1723/1800 with this library, whose models were then fitted without the
    calibration views: ``refit=False``).

    An occluded object's observed slices are fewer than a whole view's, but
    its principal axes, and with them the slicing direction, often change
    with the cut, so the model of its observed count is not always the one
    whose training slices it matches: among the models from that count to
    ``K`` the most confident is more often right. Whole objects are
    unaffected (they consult ``K`` either way): the held-out views (1772 of
    1800) and the 32 real dev instances (20/22 and 9/10 with a library per
    sequence, 16/22 and 7/10 with one library) are answered alike
    (``benchmarks/bench_occlusion.py`` runs the comparison).

    Models of a view set that holds a single class always answer that class.
    Samples whose view set the library does not hold, or with no view
    information, consult every view set.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skslice import DescriptorBatch, ObjectUnityLibrary
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1], 20)
    >>> feats = rng.normal(size=(40, 8)) + 4 * y[:, None]
    >>> batch = DescriptorBatch(feats, [2] * 40, image_shape=(2, 2))
    >>> lib = ObjectUnityLibrary(LogisticRegression()).fit(batch, y)
    >>> sorted(lib.estimators_)
    [('all', 1), ('all', 2)]
    >>> float(lib.score(batch, y))
    1.0
    """

    _parameter_constraints: dict = {
        "estimator": [HasMethods(["fit", "predict_proba"]), None],
        "view_sets": [StrOptions({"auto"}), None, list, tuple],
        "area_tolerance": [Interval(Real, 0, 1, closed="both")],
        "slice_rule": [StrOptions({"occlusion", "upward", "observed", "full"})],
        "combine": [StrOptions({"max", "mean"})],
        "slice_size": [None, Interval(Integral, 1, None, closed="left")],
        "pad_value": [Real],
        "slice_components": [None, Interval(Integral, 1, None, closed="left")],
        "max_pca_samples": [Interval(Integral, 1, None, closed="left")],
        "calibration": [
            StrOptions({"temperature", "model-temperature", "sigmoid", "isotonic"}),
            None,
        ],
        "calibration_fraction": [Interval(Real, 0, 1, closed="neither")],
        "calibration_folds": [None, Interval(Integral, 2, None, closed="left")],
        "size_check": [Interval(Real, 0, 1, closed="left"), None],
        "size_tolerance": [Interval(Real, 0, None, closed="neither")],
        "unknown_threshold": [Interval(Real, 0, 1, closed="both"), StrOptions({"auto"}), None],
        "unknown_label": [None, str, Integral],
        "unknown_score": [StrOptions({"probability", "learned", "distance", "sized"})],
        "known_score_inputs": [None, list, tuple],
        "refit": ["boolean"],
        "n_jobs": [None, Integral],
    }

    def __init__(
        self,
        estimator=None,
        view_sets=None,
        area_tolerance: float = 0.2,
        slice_rule: str = "upward",
        combine: str = "mean",
        slice_size: int | None = None,
        pad_value: float = 1.0,
        slice_components: int | None = 16,
        max_pca_samples: int = 20000,
        calibration: str | None = "temperature",
        calibration_fraction: float = 0.2,
        calibration_folds: int | None = None,
        size_check: float | None = 0.01,
        size_tolerance: float = 0.2,
        unknown_threshold: float | None = None,
        unknown_label=None,
        unknown_score: str = "probability",
        known_score_inputs=None,
        refit: bool = True,
        n_jobs: int | None = None,
    ):
        self.estimator = estimator
        self.view_sets = view_sets
        self.area_tolerance = area_tolerance
        self.slice_rule = slice_rule
        self.combine = combine
        self.slice_size = slice_size
        self.pad_value = pad_value
        self.slice_components = slice_components
        self.max_pca_samples = max_pca_samples
        self.calibration = calibration
        self.calibration_fraction = calibration_fraction
        self.calibration_folds = calibration_folds
        self.size_check = size_check
        self.size_tolerance = size_tolerance
        self.unknown_threshold = unknown_threshold
        self.unknown_label = unknown_label
        self.unknown_score = unknown_score
        self.known_score_inputs = known_score_inputs
        self.refit = refit
        self.n_jobs = n_jobs

    def __getstate__(self):
        # the fitted models as [view_set, k, model] rows: a file format such as
        # skops keeps dictionaries with string keys only; their trees stacked
        state = super().__getstate__()
        if isinstance(state.get("estimators_"), dict):
            state = dict(state)
            state["estimators_"] = [[s, k, est] for (s, k), est in state["estimators_"].items()]
        return stack_trees(state)

    def __setstate__(self, state):
        state = unstack_trees(state)
        if isinstance(state.get("estimators_"), list):
            state = dict(state)
            state["estimators_"] = {(s, int(k)): est for s, k, est in state["estimators_"]}
        if "combine" not in state:
            # written before ``combine`` existed: answer as then, by the most confident model
            state = {**state, "combine": "max"}
        if "refit" not in state:
            # written before ``refit`` existed: its models were fitted without the held-out views
            state = {**state, "refit": False}
        if "calibration_folds" not in state:
            # written before ``calibration_folds`` existed: one calibration split
            state = {**state, "calibration_folds": None}
        super().__setstate__(state)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = True
        return tags

    # -- input ----------------------------------------------------------------
    def _as_batch(self, X, y=None, *, reset: bool):
        """``X`` as a validated DescriptorBatch (and ``y`` validated when fitting)."""
        if isinstance(X, list) and X and hasattr(X[0], "points"):
            raise TypeError(
                "ObjectUnityLibrary takes descriptors, not clouds: put it after a "
                "PersistenceImager (see slicing_pipeline)"
            )
        batch = X if isinstance(X, DescriptorBatch) else None
        if isinstance(batch, DeferredDescriptorBatch) and reset:
            # images made when read: validate the labels and the width without them
            y = column_or_1d(y, warn=True)
            check_consistent_length(batch, y)
            self.n_features_in_ = batch.shape[1]
            return batch, y
        data = batch.features if batch is not None else X
        if reset:
            A, y = validate_data(self, data, y, dtype=np.float64)
        else:
            A = validate_data(self, data, dtype=np.float64, reset=False)
        if batch is None:
            size = A.shape[1] if self.slice_size is None else int(self.slice_size)
            if A.shape[1] % size:
                raise ValueError(
                    f"{A.shape[1]} features are not a whole number of slices of {size}"
                )
            k = A.shape[1] // size
            padded = (A.reshape(A.shape[0], k, size) == self.pad_value).all(axis=2)
            # observed slices: all but the run of padded slices that reaches the end
            tail = np.flip(np.cumprod(np.flip(padded, axis=1), axis=1), axis=1).sum(axis=1)
            batch = DescriptorBatch(A, np.maximum(k - tail, 1), image_shape=(size,))
        return batch, y

    def _view_sets_of(self, batch: DescriptorBatch) -> tuple:
        if self.view_sets is None:
            return (ALL_VIEWS,)
        if self.view_sets == "auto":
            names = sorted({s for vs in batch.view_sets for s in vs})
            return tuple(names) if names else (ALL_VIEWS,)
        names = tuple(self.view_sets)
        if not names or not all(isinstance(s, str) for s in names):
            raise ValueError(f"view_sets must be non-empty names, got {self.view_sets!r}")
        return names

    # -- fit --------------------------------------------------------------------
    @_fit_context(prefer_skip_nested_validation=False)
    def fit(self, X, y, groups=None, view_kinds=None):
        """Fit one model per view set and slice count, calibrate them, learn the sizes.

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors of the training views (from :class:`PersistenceImager`).
        y : array-like of shape (n_samples,)
            Object labels.
        groups : array-like of shape (n_samples,), default=None
            Views that are near-copies of each other (a viewpoint, its
            mirrorings, its occluded copies) share a group and stay on one
            side of the calibration split. None: samples of one label with
            the same measured box form a group (mirrorings share their box).
        view_kinds : array-like of shape (n_samples,), default=None
            The kind of each training view (e.g. ``"grid"`` for clean views of
            the viewpoint sphere, ``"table"`` for table-top frames through a
            sensor model: :func:`skslice.training.training_view_kinds`), each
            split into whole views and occluded ones (``threshold_kinds``).
            The automatic unknown thresholds reject at most
            ``AUTO_FALSE_REJECTS`` of the held-out views of every kind (the
            lowest of the kinds' quantiles; a kind of fewer than
            ``MIN_KIND_VIEWS`` held-out views does not count alone), so that
            the views answered least confidently set them. None: one kind,
            whole and occluded.

        Returns
        -------
        self : ObjectUnityLibrary
            The fitted library.
        """
        batch, y = self._as_batch(X, y, reset=True)
        check_classification_targets(y)
        estimator = default_estimator() if self.estimator is None else self.estimator
        self.classes_ = np.unique(y)
        if self.classes_.size < 2:
            raise ValueError(
                f"ObjectUnityLibrary needs at least two classes; got 1 class: {self.classes_!r}"
            )
        if groups is None:
            groups = default_groups(batch, y)
        groups = np.asarray(groups)
        if groups.shape != (len(batch),):
            raise ValueError(f"groups must have shape ({len(batch)},), got {groups.shape}")
        if view_kinds is not None and np.shape(view_kinds) != (len(batch),):
            raise ValueError(
                f"view_kinds must have shape ({len(batch)},), got {np.shape(view_kinds)}"
            )
        kinds = threshold_kinds(view_kinds, batch.occluded)
        folds = self._check_folds(y, groups)
        if self.calibration is None:
            held = np.zeros(len(batch), dtype=bool)
        elif folds is None:
            held = calibration_split(y, groups, float(self.calibration_fraction))
        else:
            held = folds >= 0
        self.n_slices_ = batch.n_slices
        self.slice_pca_ = self._fit_slice_pca(batch)
        features, width = self._reduce(batch)
        sets = self._view_sets_of(batch)
        # cross-fitted: the models shipped are fitted on every view at once
        fit_rows = ~held if folds is None else np.ones(len(batch), dtype=bool)
        jobs, fitted, members = self._fit_models(estimator, batch, features, width, y, fit_rows)
        if not jobs:
            raise ValueError(
                f"no training sample belongs to any of the view sets {sets!r}; "
                "set view_set on the training clouds or use view_sets=None"
            )
        self.estimators_ = {}
        self.calibrated_ = False
        per_model = PER_MODEL.get(self.calibration)
        for (key, mask), est in zip(jobs, fitted):
            cal = mask & held
            if per_model and cal.any() and np.unique(y[cal]).size >= 2:
                est = _calibrate_one(est, per_model, features[cal, : key[1] * width], y[cal])
                self.calibrated_ = True
            self.estimators_[key] = est
        self.view_sets_ = tuple(members)
        self.view_set_counts_ = members
        self.size_model_ = (
            None
            if self.size_check is None
            else SizeModel(self.size_tolerance).fit(
                batch.face_areas, batch.occluded, y, self.classes_
            )
        )
        oof = None
        if folds is not None and held.any():
            oof = self._crossfit_answers(estimator, batch, features, width, y, folds)
        consulted = self._calibrate_answers(batch, features, width, y, held, kinds, oof)
        self._fit_scores(estimator, batch, features, width, y, groups, held, kinds, consulted)
        return self

    def _check_folds(self, y, groups) -> np.ndarray | None:
        """Return the cross-fitting folds (:func:`crossfit_folds`), None for one split."""
        if self.calibration_folds is None or self.calibration is None:
            return None
        if self.calibration != "temperature":
            raise ValueError(
                "calibration_folds cross-fits the answer's temperature: it needs "
                f'calibration="temperature", got {self.calibration!r}'
            )
        if self.unknown_score in ("learned", "distance"):
            raise ValueError(
                "calibration_folds does not fit the learned or distance scores; use "
                f'unknown_score="probability" or "sized", got {self.unknown_score!r}'
            )
        if not self.refit:
            raise ValueError(
                "calibration_folds fits the models on every view (refit=True); got refit=False"
            )
        return crossfit_folds(y, groups, int(self.calibration_folds))

    def _crossfit_answers(self, estimator, batch, features, width, y, folds) -> dict:
        """Return the untempered answers to every held-out view from models blind to its fold.

        For each fold, models fitted on the views of the other folds (and on
        the views never held out) answer the fold's views, as
        :meth:`_consult_untempered` answers; the answers are returned in the
        order of the held-out views (``folds >= 0``).
        """
        rows = np.flatnonzero(folds >= 0)
        shipped = self.estimators_
        parts = {}
        try:
            for f in np.unique(folds[rows]).tolist():
                jobs, fitted, _ = self._fit_models(
                    estimator, batch, features, width, y, folds != f
                )
                self.estimators_ = {key: est for (key, _), est in zip(jobs, fitted)}
                if set(self.estimators_) != set(shipped):
                    raise ValueError(
                        f"fold {f} holds every view of a view set; use fewer calibration_folds"
                    )
                mine = rows[folds[rows] == f]
                parts[f] = (
                    mine,
                    self._consult_untempered(_Rows(batch, mine), features[mine], width),
                )
        finally:
            self.estimators_ = shipped
        return _merge_consultations(parts, rows)

    def _fit_scores(self, estimator, batch, features, width, y, groups, held, kinds, consulted):
        """Fit the other known-object scores and their thresholds, then refit (``refit``).

        ``consulted``: the held-out views' :meth:`_consult_untempered` (from
        :meth:`_calibrate_answers`), reused by every threshold.
        """
        self.known_score_ = None
        self.novelty_ = None
        inputs = self._known_score_columns()
        novelty = self.unknown_score == "distance" or (
            self.unknown_score == "learned" and _uses_distances(inputs)
        )
        if novelty:
            self.novelty_ = self._fit_novelty(features, width, y, groups, ~held, self.classes_)
        self.auto_distance_threshold_ = self._auto_threshold(
            batch, features, width, held, kinds, "distance", consulted
        )
        self.auto_sized_threshold_ = self._auto_threshold(
            batch, features, width, held, kinds, "sized", consulted
        )
        if self.unknown_score == "learned":
            self._fit_known_score(
                estimator, batch, features, width, y, groups, held, kinds, consulted
            )
        if self.refit and held.any() and self.calibration_folds is None:
            # every calibration and threshold is taken: the models now see every view
            self._refit_models(estimator, batch, features, width, y)
            if novelty:
                self.novelty_ = self._fit_novelty(
                    features, width, y, groups, np.ones(len(y), dtype=bool), self.classes_
                )

    def _refit_models(self, estimator, batch, features, width, y) -> None:
        """Refit every model of ``estimators_`` on all the training views (``refit``).

        A per-model calibration keeps its calibrator, fitted on the held-out
        views, and takes the model refitted underneath (:func:`_rewrap`).
        """
        every = np.ones(len(batch), dtype=bool)
        jobs, fitted, _ = self._fit_models(estimator, batch, features, width, y, every)
        for (key, _), est in zip(jobs, fitted):
            if key in self.estimators_:
                self.estimators_[key] = _rewrap(self.estimators_[key], est)

    def _known_score_columns(self) -> np.ndarray:
        """Return the columns of :func:`answer_features` the learned score uses."""
        names = DEFAULT_INPUTS if self.known_score_inputs is None else self.known_score_inputs
        unknown = [n for n in names if n not in FEATURES]
        if unknown or not len(names):
            raise ValueError(
                f"known_score_inputs must be a non-empty list of {list(FEATURES)}; "
                f"got {self.known_score_inputs!r}"
            )
        return np.array([FEATURES.index(n) for n in names])

    @staticmethod
    def _fit_novelty(features, width, y, groups, rows, classes) -> FeatureNovelty:
        """Return the training views ``rows`` (a mask) of ``classes``, as a FeatureNovelty."""
        rows = rows & np.isin(y, classes)
        index = np.searchsorted(classes, y[rows])
        return FeatureNovelty().fit(features[rows], index, groups[rows], classes.size, width)

    def _auto_threshold(
        self, batch, features, width, held, kinds, score: str, consulted=None
    ) -> float:
        """Return the threshold of a score on the held-out views (:func:`lowest_quantile`).

        ``consulted``: the held-out views' :meth:`_consult_untempered`, when already made.
        """
        rows = np.flatnonzero(held)
        if rows.size == 0 or (score == "distance" and self.novelty_ is None):
            return UNKNOWN_THRESHOLD
        d = self._decide_reduced(
            _Rows(batch, rows), features[rows], width, score=score, consulted=consulted
        )
        return lowest_quantile(d["score"], kinds[rows])

    def _fit_models(self, estimator, batch, features, width, y, rows):
        """Fit a model per view set and slice count on the samples ``rows`` (a mask).

        Returns the jobs (``(view_set, k)`` and the view set's mask), the
        fitted models in the same order, and the sample count per view set.
        """
        jobs, data, members = [], [], {}
        for s in self._view_sets_of(batch):
            if s == ALL_VIEWS:
                mask = np.ones(len(batch), dtype=bool)
            else:
                mask = np.array([s in vs for vs in batch.view_sets], dtype=bool)
            if not (mask & rows).any():
                continue
            members[s] = int(mask.sum())
            fit_rows = mask & rows
            for k in range(1, self.n_slices_ + 1):
                jobs.append(((s, k), mask))
                data.append((features[fit_rows, : k * width], y[fit_rows]))
        # largest models first: on several workers the small ones fill the gaps
        order = sorted(range(len(jobs)), key=lambda j: -data[j][0].size)
        done = Parallel(n_jobs=self.n_jobs)(delayed(_fit_one)(estimator, *data[j]) for j in order)
        fitted = [None] * len(jobs)
        for j, est in zip(order, done):
            fitted[j] = est
        return jobs, fitted, members

    def _fit_known_score(
        self, estimator, batch, features, width, y, groups, held, kinds, consulted=None
    ) -> None:
        """Learn the known-object score by holding classes out (``unknown_score="learned"``).

        The classes are dealt into ``KNOWN_SCORE_FOLDS`` folds; for each, models
        fitted on the fitting views of the other classes (with their own
        answer temperature and size model) answer the held-out views of every
        class, and :class:`~skslice._open_set.KnownScore` learns to tell the
        answers about their own classes from those about the fold's.
        ``auto_known_threshold_`` is the :func:`lowest_quantile` of the score
        of the library's own answers to its held-out views (``consulted``: their
        :meth:`_consult_untempered`, when already made).
        """
        import copy

        rows = np.flatnonzero(held)
        n_folds = min(KNOWN_SCORE_FOLDS, self.classes_.size // 2)
        self.auto_known_threshold_ = UNKNOWN_THRESHOLD
        if rows.size == 0 or n_folds < 2:
            return
        fold_of = np.random.default_rng(0).permutation(self.classes_.size) % n_folds
        known, unknown = [], []
        for f in range(n_folds):
            out = np.isin(y, self.classes_[fold_of == f])
            sub = copy.copy(self)
            sub.set_params(unknown_threshold=None, unknown_score="probability")
            sub.classes_ = self.classes_[fold_of != f]
            jobs, fitted, _ = sub._fit_models(estimator, batch, features, width, y, ~out & ~held)
            sub.estimators_ = {key: est for (key, _), est in zip(jobs, fitted)}
            if self.size_model_ is not None:
                sub.size_model_ = SizeModel(self.size_tolerance).fit(
                    batch.face_areas, batch.occluded, y, sub.classes_
                )
            sub._calibrate_answers(batch, features, width, y, held & ~out, kinds)
            if self.novelty_ is not None:
                sub.novelty_ = self._fit_novelty(
                    features, width, y, groups, ~out & ~held, sub.classes_
                )
            F = sub._answer_features(_Rows(batch, rows), features[rows], width)
            known.append(F[~out[rows]])
            unknown.append(F[out[rows]])
        self.known_score_ = KnownScore().fit(
            np.vstack(known), np.vstack(unknown), self._known_score_columns()
        )
        self.auto_known_threshold_ = self._auto_threshold(
            batch, features, width, held, kinds, "learned", consulted
        )

    def _answer_features(self, batch, features, width, d=None) -> np.ndarray:
        """Return the answer features of the learned score (:func:`answer_features`)."""
        if d is None:
            d = self._answer(batch, features, width)
        features = d["features"]  # the rows of the orientation that answered
        agreement = np.array([ps[b][t] for ps, b, t in zip(d["probs"], d["best"], d["top"])])
        keys = [plan[b] for plan, b in zip(d["plans"], d["best"])]
        lower = {}
        for i, (s, k) in enumerate(keys):
            if k > 1 and (s, k - 1) in self.estimators_:
                lower.setdefault((s, k - 1), []).append(i)
        index = {label: j for j, label in enumerate(self.classes_)}
        T = getattr(self, "temperature_", 1.0)
        for key, members in lower.items():
            members = np.array(members)
            est = self.estimators_[key]
            with _few_threads(members.size):
                p = est.predict_proba(features[members, : key[1] * width])
            full = np.zeros((members.size, self.classes_.size))
            full[:, [index[label] for label in est.classes_]] = p
            if T != 1.0:
                full = _temper(full, T)
            agreement[members] = full[np.arange(members.size), d["top"][members]]
        occluded = np.array([o is True for o in batch.occluded], dtype=float)
        observed = np.minimum(np.asarray(batch.n_observed_slices), self.n_slices_)
        upper = None
        if self.size_model_ is not None and self.size_check is not None:
            every = np.ones(len(occluded), dtype=bool).tolist()
            upper = self.size_model_.pvalues(batch.face_areas, every, self.size_tolerance)
        used = {FEATURES[j] for j in self._used_score_columns()}
        votes = joint = None
        if used & {"log_vote_mean", "log_vote_min", "vote_share"}:
            votes = self._slice_votes(features, width, d, occluded > 0, observed)
        if used & {"log_size_joint_answer", "log_size_joint_best"} and upper is not None:
            joint = self.size_model_.joint_pvalues(batch.face_areas, batch.occluded)
        # the entropy is that of the answer's vector (with combine="mean", the models' mean)
        answer = {**d, "probs": [[a] for a in d["answer"]], "best": [0] * len(d["answer"])}
        distances = self._distances(features, d)
        return answer_features(
            answer, agreement, occluded, observed / self.n_slices_, distances, upper, votes, joint
        )

    def _used_score_columns(self) -> np.ndarray:
        """Return the columns the fitted learned score reads (those to fit, before it is)."""
        score = getattr(self, "known_score_", None)
        if score is not None:
            return getattr(score, "columns_", np.arange(score.mean_.size))
        return self._known_score_columns()

    def _slice_votes(self, features, width, d, occluded, observed) -> np.ndarray:
        """Return :func:`~skslice._open_set.slice_votes` of the answers.

        The models of every slice count of the answering model's view set
        (tempered as the answer) give the answer's probability; an occluded
        sample counts those of its observed slices only.
        """
        n, K = len(d["top"]), self.n_slices_
        probability = np.zeros((n, K))
        hits = np.zeros((n, K), dtype=bool)
        index = {label: j for j, label in enumerate(self.classes_)}
        T = getattr(self, "temperature_", 1.0)
        sets = np.array([str(plan[b][0]) for plan, b in zip(d["plans"], d["best"])])
        for s in np.unique(sets):
            members = np.flatnonzero(sets == s)
            view_set = d["plans"][members[0]][d["best"][members[0]]][0]
            for k in range(1, K + 1):
                est = self.estimators_.get((view_set, k))
                if est is None:
                    continue
                with _few_threads(members.size):
                    p = est.predict_proba(features[members, : k * width])
                full = np.zeros((members.size, self.classes_.size))
                full[:, [index[label] for label in est.classes_]] = p
                full = _temper(full, T) if T != 1.0 else full
                probability[members, k - 1] = full[np.arange(members.size), d["top"][members]]
                hits[members, k - 1] = full.argmax(axis=1) == d["top"][members]
        last = np.where(occluded, np.maximum(observed, 1), K)
        return slice_votes(probability, hits, np.arange(K)[None, :] < last[:, None])

    def _distances(self, features, d) -> np.ndarray | None:
        """Return :meth:`FeatureNovelty.distances` of the answers, None without ``novelty_``."""
        novelty = getattr(self, "novelty_", None)
        if novelty is None:
            return None
        k = [plan[b][1] for plan, b in zip(d["plans"], d["best"])]
        return novelty.distances(features, k, d["top"])

    def _calibrate_answers(
        self, batch, features, width, y, held, kinds, consulted=None
    ) -> dict | None:
        """Fit the answer's temperature and the automatic unknown threshold on held-out views.

        The library answers the held-out views as at prediction (the most
        confident model, uncalibrated); with ``calibration="temperature"`` one
        temperature is fitted on the probability vectors of those answers.
        ``auto_threshold_`` is then the :func:`lowest_quantile` of their
        combined probabilities over the kinds of views (:data:`UNKNOWN_THRESHOLD`
        when no view is held out), ``auto_thresholds_`` each kind's quantile.
        ``consulted``: the held-out views' answers when already made (the
        cross-fitted ones of ``calibration_folds``). Returns the held-out views'
        :meth:`_consult_untempered` (None when no view is held out), for the
        other thresholds to reuse.
        """
        self.temperature_ = 1.0
        self.auto_threshold_ = UNKNOWN_THRESHOLD
        self.auto_thresholds_ = {}
        rows = np.flatnonzero(held)
        if rows.size == 0 or np.unique(y[rows]).size < 2:
            return None
        sub = _Rows(batch, rows)
        if consulted is None:
            consulted = self._consult_untempered(sub, features[rows], width)
        if self.calibration == "temperature":
            index = np.searchsorted(self.classes_, y[rows])
            bounds = (MIN_TEMPERATURE, 50.0)
            scaling = TemperatureScaling(bounds=bounds).fit(consulted["answer"], index)
            self.temperature_ = scaling.temperature_
            self.calibrated_ = True
        conf = self._answer(sub, features[rows], width, consulted)["confidence"]
        self.auto_threshold_ = lowest_quantile(conf, kinds[rows])
        self.auto_thresholds_ = {
            str(k): lowest_quantile(conf[kinds[rows] == k], None) for k in np.unique(kinds[rows])
        }
        return consulted

    def _fit_slice_pca(self, batch: DescriptorBatch):
        if self.slice_components is None:
            return None
        K, S = batch.n_slices, batch.slice_size
        obs = np.minimum(batch.n_observed_slices, K)
        rows = np.flatnonzero(np.arange(K)[None, :] < obs[:, None])  # (sample, slice) cells
        if rows.size > self.max_pca_samples:
            rows = rows[np.linspace(0, rows.size - 1, self.max_pca_samples).astype(np.int64)]
        n_comp = min(int(self.slice_components), S, rows.size)
        images = batch.slice_images(rows)
        return PCA(n_components=n_comp, svd_solver="auto", random_state=0).fit(images)

    def _reduce(self, batch: DescriptorBatch) -> tuple[np.ndarray, int]:
        """Return the features of every sample and the number of features per slice.

        The features are projected slice by slice when ``slice_pca_`` is set.
        """
        if self.slice_pca_ is None:
            return batch.features, batch.slice_size
        # chunk by chunk (a row's projection does not depend on the others): a
        # deferred batch never holds all its images
        S, width = batch.slice_size, self.slice_pca_.n_components_
        reduced = np.empty((len(batch), batch.n_slices * width))
        for a, b, rows in batch.row_chunks():
            reduced[a:b] = _project(self.slice_pca_, rows.reshape(-1, S)).reshape(b - a, -1)
        return reduced, width

    # -- predict ------------------------------------------------------------------
    def _plan(self, batch: DescriptorBatch) -> list[list[tuple]]:
        """For each sample, the (view_set, k) keys of the models to consult."""
        K = self.n_slices_
        plans = []
        for i in range(len(batch)):
            obs = int(min(max(batch.n_observed_slices[i], 1), K))
            if self.slice_rule == "full":
                ks = (K,)
            elif self.slice_rule == "observed":
                ks = (obs,)
            elif self.slice_rule == "upward" and batch.occluded[i]:
                ks = tuple(range(obs, K + 1))
            else:
                ks = (obs,) if batch.occluded[i] else (K,)
            if self.view_sets_ == (ALL_VIEWS,):
                sets = self.view_sets_
            else:
                sets = ()
                if batch.viewed_face[i] >= 0 and np.isfinite(batch.face_areas[i]).all():
                    wanted = candidate_view_sets(
                        batch.face_areas[i], int(batch.viewed_face[i]), self.area_tolerance
                    )
                    sets = tuple(s for s in wanted if s in self.view_sets_)
                if not sets:
                    sets = self.view_sets_
            plans.append([(s, k) for s in sets for k in ks])
        return plans

    def _consult(self, X):
        check_is_fitted(self)
        batch, _ = self._as_batch(X, reset=False)
        features, width = self._reduce(batch)
        return batch, features, width

    def _consult_raw(self, features, width, plans) -> list:
        """Return each sample's probabilities from every model in its plan (not tempered)."""
        c = self.classes_.size
        index = {label: j for j, label in enumerate(self.classes_)}
        results = {}
        keys = sorted({key for plan in plans for key in plan}, key=str)
        for key in keys:
            rows = np.array([i for i, plan in enumerate(plans) if key in plan])
            est = self.estimators_[key]
            with _few_threads(rows.size):
                p = est.predict_proba(features[rows, : key[1] * width])
            full = np.zeros((rows.size, c))
            full[:, [index[label] for label in est.classes_]] = p
            for r, i in enumerate(rows):
                results[(i, key)] = full[r]
        return [[results[(i, key)] for key in plan] for i, plan in enumerate(plans)]

    def _consult_orientations(self, batch, features, width) -> dict:
        """Consult the models for each sample, and for its turned view where the batch has one.

        A sample with a turned descriptor (``batch.turned``, from
        ``ViewNormalizer(occluded_end="both")``) consults its plan's models on
        both orientations, each with its own plan (its own observed slice
        count); the most confident answer wins (first in plan order, the view
        as normalised first, on a tie), judged on the models' own
        probabilities; the answer's temperature (``temperature_``) then scales
        every vector, which changes no model's answer. Returns the plans, the
        (tempered) probabilities, the winner, per consultation whether it was
        of the turned view, and the features (rows of the winning orientation).
        """
        return self._tempered(self._consult_untempered(batch, features, width))

    def _consult_untempered(self, batch, features, width) -> dict:
        """Return :meth:`_consult_orientations` before the answer's temperature."""
        plans = self._plan(batch)
        raw = self._consult_raw(features, width, plans)
        turned = [[False] * len(plan) for plan in plans]
        chosen = features
        other = getattr(batch, "turned", None)
        if other is not None:
            rows, tb = other
            t_features, _ = self._reduce(tb)
            t_plans = self._plan(tb)
            t_raw = self._consult_raw(t_features, width, t_plans)
            for j, i in enumerate(rows.tolist()):
                plans[i] = plans[i] + t_plans[j]
                raw[i] = raw[i] + t_raw[j]
                turned[i] = turned[i] + [True] * len(t_plans[j])
        best, answer = [], []
        for i, ps in enumerate(raw):
            if self.combine == "mean" and batch.occluded[i] is True:
                a = np.mean(ps, axis=0)
                # reported as chosen: the consulted model most confident in the answer
                best.append(int(np.argmax([p[int(np.argmax(a))] for p in ps])))
            else:
                best.append(int(np.argmax([p.max() for p in ps])))
                a = ps[best[-1]]
            answer.append(a)
        answer = np.array(answer)
        if other is not None:
            won = [(i, j) for j, i in enumerate(rows.tolist()) if turned[i][best[i]]]
            if won:
                chosen = features.copy()
                at = np.array(won)
                chosen[at[:, 0]] = t_features[at[:, 1]]
        return {
            "plans": plans,
            "probs": raw,
            "best": best,
            "answer": answer.reshape(len(raw), -1),
            "turned": turned,
            "features": chosen,
        }

    def _tempered(self, c: dict) -> dict:
        """Return the consultation ``c`` with every vector scaled by ``temperature_``."""
        T = getattr(self, "temperature_", 1.0)
        if T == 1.0:
            return c
        raw = [list(_temper(np.array(ps), T)) for ps in c["probs"]]
        answer = _temper(c["answer"], T).reshape(len(raw), -1)
        return {**c, "probs": raw, "answer": answer}

    def _decide(self, X) -> dict:
        """Consult the models, apply the size check, decide known or unknown."""
        batch, features, width = self._consult(X)
        return self._decide_reduced(batch, features, width)

    def _threshold_value(self, score: str) -> float | None:
        """Return the unknown threshold of ``score`` in use (``"auto"`` resolved), or None."""
        if isinstance(self.unknown_threshold, str):
            name = {
                "learned": "auto_known_threshold_",
                "distance": "auto_distance_threshold_",
                "sized": "auto_sized_threshold_",
            }
            return float(getattr(self, name.get(score, "auto_threshold_"), UNKNOWN_THRESHOLD))
        return self.unknown_threshold

    def _decide_reduced(
        self, batch, features, width, score: str | None = None, consulted: dict | None = None
    ) -> dict:
        """Decide every sample; ``score``: the known-object score (None: ``unknown_score``).

        ``consulted``: the batch's :meth:`_consult_untempered`, when already made.
        """
        score = self.unknown_score if score is None else score
        learned = score == "learned" and getattr(self, "known_score_", None) is not None
        distance = score == "distance" and getattr(self, "novelty_", None) is not None
        sized = score == "sized"
        d = self._answer(batch, features, width, consulted)
        features = d["features"]  # the rows of the orientation that answered
        d["score"] = d["confidence"]
        if learned:
            F = self._answer_features(batch, features, width, d)
            d["score"] = np.where(d["rejected_all"], 0.0, self.known_score_.score(F))
        elif distance:
            near = self._distances(features, d)[:, 0]
            d["score"] = np.where(d["rejected_all"], 0.0, 1.0 / (1.0 + near))
        elif sized:
            size = d["size_pvalues"][np.arange(len(d["top"])), d["top"]]
            d["score"] = d["confidence"] * np.minimum(1.0, size / SIZED_SCALE)
        d["learned"] = learned or distance or sized
        name = "learned" if learned else "distance" if distance else "sized" if sized else ""
        threshold = self._threshold_value(name)
        d["threshold"] = threshold
        d["unknown"] = np.zeros(len(d["top"]), dtype=bool)
        if threshold is not None:
            d["unknown"] = d["rejected_all"] | (d["score"] < threshold)
        return d

    def _answer(self, batch, features, width, consulted: dict | None = None) -> dict:
        """Return the most confident model's answer with the size check (not yet unknown).

        ``consulted``: the batch's :meth:`_consult_untempered`, when already made.
        """
        if consulted is None:
            consulted = self._consult_untempered(batch, features, width)
        c = self._tempered(consulted)
        plans, probs, best = c["plans"], c["probs"], c["best"]
        p = c["answer"]
        if self.size_model_ is not None and self.size_check is not None:
            size_p = self.size_model_.pvalues(
                batch.face_areas, batch.occluded, self.size_tolerance
            )
            combined = p * (size_p >= self.size_check)
        else:
            size_p = np.ones_like(p)
            combined = p
        total = combined.sum(axis=1, keepdims=True)
        rejected_all = total[:, 0] <= 0
        proba = np.where(rejected_all[:, None], p, combined / np.where(total > 0, total, 1.0))
        top = np.argmax(proba, axis=1)
        confidence = np.where(rejected_all, 0.0, combined.max(axis=1))
        return {
            "plans": plans,
            "probs": probs,
            "best": best,
            "proba": proba,
            "top": top,
            "confidence": confidence,
            "size_pvalues": size_p,
            "rejected_all": rejected_all,
            "answer": p,
            "turned": c["turned"],
            "features": c["features"],
        }

    @property
    def unknown_threshold_(self) -> float | None:
        """The threshold :meth:`predict` compares with: ``unknown_threshold``, "auto" resolved.

        For "auto", the fitted threshold of the score in use
        (``auto_threshold_``, or ``auto_known_threshold_`` /
        ``auto_distance_threshold_`` for a learned or distance score the
        library holds); None without ``unknown_threshold``.
        """
        check_is_fitted(self)
        score = self.unknown_score
        if score == "learned" and getattr(self, "known_score_", None) is None:
            score = "probability"
        if score == "distance" and getattr(self, "novelty_", None) is None:
            score = "probability"
        return self._threshold_value(score)

    @property
    def unknown_label_(self):
        """The answer for an unknown object: ``unknown_label``, or its default for the classes."""
        return self._unknown_label()

    def _unknown_label(self):
        if self.unknown_label is not None:
            label = self.unknown_label
        elif self.classes_.dtype.kind in "USO":
            label = "unknown"
        else:
            label = -1
        if label in self.classes_.tolist():
            raise ValueError(
                f"unknown_label {label!r} is one of the classes; set another unknown_label"
            )
        return label

    def predict_proba(self, X) -> np.ndarray:
        """Return the class probabilities: the most confident model's, with the size check.

        The probabilities of the classes the size check rejects are set to 0
        and the rest renormalised; when it rejects every class, the model's
        probabilities are returned unchanged (and :meth:`predict` answers
        unknown when ``unknown_threshold`` is set).

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Per sample, a probability per class of :attr:`classes_` (in that order),
            summing to 1.
        """
        return self._decide(X)["proba"]

    def predict_confidence(self, X) -> np.ndarray:
        """Return the combined probability of each sample's best candidate (before renormalising).

        The calibrated probability of the best class the size check keeps; 0
        when it keeps none. This is the value compared with
        ``unknown_threshold``, and the probability reported with an answer.

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors.

        Returns
        -------
        confidence : ndarray of shape (n_samples,)
            Probabilities in [0, 1].
        """
        return self._decide(X)["confidence"]

    def known_score(self, X) -> np.ndarray:
        """Return the score compared with ``unknown_threshold``: how likely the object is known.

        With ``unknown_score="probability"``, the combined probability
        (:meth:`predict_confidence`); with "learned" (and ``known_score_``
        fitted), the learned probability that the sample shows one of the
        library's objects (0 when the size check rejects every class).

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors.

        Returns
        -------
        score : ndarray of shape (n_samples,)
            Scores in [0, 1]; a sample scoring below ``unknown_threshold`` is
            answered unknown.

        Examples
        --------
        >>> import numpy as np
        >>> from sklearn.linear_model import LogisticRegression
        >>> from skslice import DescriptorBatch, ObjectUnityLibrary
        >>> rng = np.random.default_rng(0)
        >>> y = np.repeat([0, 1, 2, 3], 30)
        >>> feats = rng.normal(size=(120, 4)) + 3 * np.eye(4)[y]
        >>> batch = DescriptorBatch(feats, [1] * 120, image_shape=(4,))
        >>> lib = ObjectUnityLibrary(LogisticRegression(), unknown_score="learned",
        ...                          size_check=None).fit(batch, y, groups=np.arange(120))
        >>> score = lib.known_score(batch)
        >>> bool(score[:4].mean() > lib.known_score(-batch.features[:4]).mean())
        True
        """
        return self._decide(X)["score"]

    def predict(self, X) -> np.ndarray:
        """Return the class of each sample, or ``unknown_label`` where the library abstains.

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors.

        Returns
        -------
        y : ndarray of shape (n_samples,)
            A class of :attr:`classes_` per sample, or, with ``unknown_threshold`` set,
            ``unknown_label`` where the best candidate's probability is below it or the
            size check rejects every class.
        """
        d = self._decide(X)
        answers = self.classes_[d["top"]]
        if not d["unknown"].any():
            return answers
        label = self._unknown_label()
        return np.asarray([label if u else a for a, u in zip(answers.tolist(), d["unknown"])])

    def explain(self, X) -> list[list[dict]]:
        """Return which models each sample consulted, what they answered, and what was decided.

        Parameters
        ----------
        X : DescriptorBatch or array-like of shape (n_samples, n_features)
            Descriptors.

        Returns
        -------
        consultations : list of list of dict
            Per sample, one dict per model consulted, with keys ``view_set``,
            ``n_slices``, ``turned`` (True for a model consulted on the view
            turned the other way round, see ``ViewNormalizer(occluded_end="both")``),
            ``prediction``, ``probability`` (of that prediction),
            ``probabilities`` (dict class -> probability) and ``chosen`` (True
            for the model whose answer was taken). Every dict of a sample also
            holds the decision: ``answer`` (a class or ``unknown_label``),
            ``confidence`` (see :meth:`predict_confidence`), ``known_score``
            (see :meth:`known_score`), ``candidates``
            (every class with its combined probability, the model's
            probability or 0 where the size check rejects it, most probable
            first), ``size_pvalues``
            (dict class -> plausibility of the observed size, 1 without a
            size check), ``size_rejected`` (classes the size check rejects)
            and ``reason`` (why the answer is unknown, or why the size check
            changed it; "" otherwise).
        """
        d = self._decide(X)
        names = self.classes_.tolist()
        out = []
        for i, (plan, ps, b) in enumerate(zip(d["plans"], d["probs"], d["best"])):
            decision = self._decision(d, i, d["answer"][i], names)
            entries = []
            for j, (key, p) in enumerate(zip(plan, ps)):
                top = int(np.argmax(p))
                entries.append(
                    {
                        "view_set": key[0],
                        "n_slices": key[1],
                        "prediction": self.classes_[top],
                        "probability": float(p[top]),
                        "probabilities": dict(zip(names, p.tolist())),
                        "chosen": j == b,
                        "turned": d["turned"][i][j],
                        **decision,
                    }
                )
            out.append(entries)
        return out

    def _decision(self, d: dict, i: int, p: np.ndarray, names: list) -> dict:
        """Return the decision fields of :meth:`explain` for sample ``i``."""
        size_p = d["size_pvalues"][i]
        rejected = (
            [n for n, q in zip(names, size_p) if q < self.size_check]
            if self.size_model_ is not None and self.size_check is not None
            else []
        )
        top = names[int(d["top"][i])]
        conf = float(d["confidence"][i])
        if d["rejected_all"][i]:
            reason = "the size check rejects every class"
        elif d["unknown"][i] and d["learned"]:
            reason = (
                f"known-object score {float(d['score'][i]):.3f} (answer {top}, probability "
                f"{conf:.3f}) is below the unknown threshold {d['threshold']:.3g}"
            )
        elif d["unknown"][i]:
            reason = (
                f"probability {conf:.3f} of {top} is below the unknown threshold "
                f"{d['threshold']:.3g}"
            )
        elif names[int(np.argmax(p))] != top:
            reason = f"the size check rejects {names[int(np.argmax(p))]}"
        else:
            reason = ""
        combined = p * (size_p >= self.size_check) if rejected else p
        order = np.argsort(-combined, kind="stable")
        return {
            "answer": self._unknown_label() if d["unknown"][i] else self.classes_[d["top"][i]],
            "confidence": conf,
            "known_score": float(d["score"][i]),
            "candidates": [(names[j], float(combined[j])) for j in order],
            "size_pvalues": dict(zip(names, size_p.tolist())),
            "size_rejected": rejected,
            "reason": reason,
        }
