"""ObjectUnityLibrary(refit=True): the models refitted on every view after calibration."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression

from skslice import DescriptorBatch, ObjectUnityLibrary, default_estimator
from skslice._library import calibration_split, lowest_quantile, threshold_kinds

K = 3


def written_before(lib, name):
    """Return ``lib`` as loaded from a file written before parameter ``name`` existed."""
    state = lib.__getstate__()
    del state[name]
    old = ObjectUnityLibrary.__new__(ObjectUnityLibrary)
    old.__setstate__(state)
    return old


def make_views(n_per_class=40, seed=0, n_classes=4):
    """Classes told apart by every slice prefix (noisy); every other view occluded."""
    rng = np.random.default_rng(seed)
    names = np.array([f"c{j}" for j in range(n_classes)])
    code = np.repeat(np.arange(n_classes), n_per_class)
    y = names[code]
    feats = rng.normal(scale=1.2, size=(y.size, K, 4))
    feats += (0.6 * code[:, None] * (np.arange(K) + 1))[:, :, None]
    occluded = np.arange(y.size) % 2 == 1
    observed = np.where(occluded, rng.integers(1, K + 1, y.size), K)
    for i, o in enumerate(observed):
        feats[i, o:] = 1.0
    size = 0.1 + 0.02 * code
    ext = (
        size[:, None]
        * np.array([1.0, 0.6, 0.3])
        * np.exp(rng.normal(scale=0.03, size=(y.size, 3)))
    )
    areas = np.column_stack([ext[:, 1] * ext[:, 2], ext[:, 0] * ext[:, 2], ext[:, 0] * ext[:, 1]])
    batch = DescriptorBatch(
        feats.reshape(y.size, -1),
        observed,
        (2, 2),
        occluded=occluded.tolist(),
        face_areas=areas,
        viewed_face=np.full(y.size, 2),
    )
    groups = np.arange(y.size) // 2  # a view and its occluded copy
    return batch, y, groups


def _fit(X, y, groups, **params):
    return ObjectUnityLibrary(**params).fit(X, y, groups=groups)


@pytest.mark.parametrize("estimator", [None, LogisticRegression(max_iter=500)])
def test_refitted_models_equal_a_plain_fit_on_every_view(estimator):
    X, y, groups = make_views()
    lib = _fit(X, y, groups, estimator=estimator, refit=True)
    held = calibration_split(y, groups, lib.calibration_fraction)
    assert 0 < held.sum() < held.size
    features, width = lib._reduce(X)
    base = default_estimator() if estimator is None else estimator
    for (_, k), est in lib.estimators_.items():
        cols = features[:, : k * width]
        ref = clone(base).fit(cols, y)
        np.testing.assert_array_equal(est.predict_proba(cols), ref.predict_proba(cols))
    # without refit: the models of the views not held out
    old = _fit(X, y, groups, estimator=estimator, refit=False)
    for (_, k), est in old.estimators_.items():
        cols = features[:, : k * width]
        ref = clone(base).fit(cols[~held], y[~held])
        np.testing.assert_array_equal(est.predict_proba(cols), ref.predict_proba(cols))


@pytest.mark.parametrize("unknown_score", ["probability", "learned", "distance"])
def test_calibration_and_thresholds_are_taken_before_the_refit(unknown_score):
    X, y, groups = make_views()
    params = dict(estimator=LogisticRegression(max_iter=500), unknown_score=unknown_score)
    off = _fit(X, y, groups, refit=False, **params)
    on = _fit(X, y, groups, refit=True, **params)
    assert off.temperature_ > 1.0
    for name in (
        "temperature_",
        "auto_threshold_",
        "auto_thresholds_",
        "auto_distance_threshold_",
        "calibrated_",
        "view_sets_",
        "view_set_counts_",
    ):
        assert getattr(on, name) == getattr(off, name), name
    if unknown_score == "learned":
        np.testing.assert_array_equal(on.known_score_.coef_, off.known_score_.coef_)
        assert on.auto_known_threshold_ == off.auto_known_threshold_
    # the answers change: the models saw the held-out views
    assert not np.array_equal(on.predict_proba(X), off.predict_proba(X))
    if unknown_score == "distance":
        # the distances' training views: every view after the refit
        features, width = on._reduce(X)
        every = ObjectUnityLibrary._fit_novelty(
            features, width, y, groups, np.ones(len(y), dtype=bool), on.classes_
        )
        assert len(off.novelty_.features_) < len(on.novelty_.features_)
        np.testing.assert_array_equal(on.novelty_.features_, every.features_)


@pytest.mark.parametrize("unknown_score", ["probability", "learned", "distance"])
def test_thresholds_from_the_answers_reused_equal_the_public_scores(unknown_score):
    """At fit the held-out views are consulted once; every threshold is as from predict."""
    X, y, groups = make_views(seed=3)
    lib = _fit(
        X,
        y,
        groups,
        estimator=LogisticRegression(max_iter=500),
        unknown_score=unknown_score,
        refit=False,
    )
    held = calibration_split(y, groups, lib.calibration_fraction)
    Xh = X[np.flatnonzero(held)]
    kinds = threshold_kinds(None, Xh.occluded)
    conf = lib.predict_confidence(Xh)
    assert lib.auto_threshold_ == lowest_quantile(conf, kinds)
    if unknown_score != "probability":
        name = {"learned": "auto_known_threshold_", "distance": "auto_distance_threshold_"}
        assert getattr(lib, name[unknown_score]) == lowest_quantile(lib.known_score(Xh), kinds)


@pytest.mark.parametrize("calibration", ["model-temperature", "sigmoid", "isotonic"])
def test_per_model_calibrators_are_kept_on_the_refitted_models(calibration):
    X, y, groups = make_views(seed=1)
    base = LogisticRegression(max_iter=500)
    off = _fit(X, y, groups, estimator=base, calibration=calibration, refit=False)
    on = _fit(X, y, groups, estimator=base, calibration=calibration, refit=True)
    features, width = on._reduce(X)
    for key, est in on.estimators_.items():
        cols = features[:, : key[1] * width]
        full = clone(base).fit(cols, y)
        old = off.estimators_[key]
        if calibration == "model-temperature":
            assert est.temperature_ == old.temperature_
            ref = old.scaling.transform(full.predict_proba(cols))
        else:
            # the old calibrators on the full model's decision values, one vs rest
            (pair,) = old.calibrated_classifiers_
            dec = full.decision_function(cols)
            p = np.column_stack([c.predict(dec[:, j]) for j, c in enumerate(pair.calibrators)])
            total = p.sum(axis=1, keepdims=True)
            # every calibrator at 0: uniform, as scikit-learn answers
            ref = np.where(total > 0, p / np.where(total > 0, total, 1), 1 / p.shape[1])
        np.testing.assert_allclose(est.predict_proba(cols), ref, rtol=0, atol=1e-12)


def test_refit_pickles_clones_and_old_states_load_without_it():
    X, y, groups = make_views()
    lib = _fit(X, y, groups, refit=True, n_jobs=2)
    assert clone(lib).get_params()["refit"] is True
    again = pickle.loads(pickle.dumps(lib))
    np.testing.assert_array_equal(again.predict_proba(X), lib.predict_proba(X))
    # n_jobs does not change the refitted models
    single = _fit(X, y, groups, refit=True, n_jobs=None)
    np.testing.assert_array_equal(single.predict_proba(X), lib.predict_proba(X))
    # a library written before the parameter existed: fitted without the held-out views
    off = _fit(X, y, groups, refit=False)
    old = written_before(off, "refit")
    assert old.get_params()["refit"] is False
    np.testing.assert_array_equal(old.predict_proba(X), off.predict_proba(X))


def test_refit_changes_nothing_without_held_out_views():
    X, y, groups = make_views()
    a = _fit(X, y, groups, calibration=None, refit=True)
    b = _fit(X, y, groups, calibration=None, refit=False)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    with pytest.raises(ValueError, match="refit"):
        ObjectUnityLibrary(refit="yes").fit(X, y)
