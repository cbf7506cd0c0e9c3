"""ObjectUnityLibrary(calibration_folds=K): the temperature and thresholds cross-fitted."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.linear_model import LogisticRegression
from test_refit import make_views, written_before

from skslice import ObjectUnityLibrary
from skslice._calibration import TemperatureScaling
from skslice._library import (
    MIN_TEMPERATURE,
    _Rows,
    crossfit_folds,
    lowest_quantile,
    threshold_kinds,
)


class Memory(ClassifierMixin, BaseEstimator):
    """Certain of the label of a row it was fitted on; uniform on any other row."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        self.seen_ = {row.tobytes(): label for row, label in zip(np.asarray(X), y)}
        return self

    def predict_proba(self, X):
        out = np.full((len(X), self.classes_.size), 1.0 / self.classes_.size)
        for i, row in enumerate(np.asarray(X)):
            label = self.seen_.get(row.tobytes())
            if label is not None:
                out[i] = (self.classes_ == label).astype(float)
        return out


def test_folds_keep_groups_together_balance_classes_and_are_deterministic():
    y = np.repeat(["a", "b", "c"], [40, 40, 6])
    groups = np.r_[np.arange(40) // 2, 100 + np.arange(40) // 4, 200 + np.arange(6) // 2]
    fold = crossfit_folds(y, groups, 5)
    np.testing.assert_array_equal(fold, crossfit_folds(y, groups, 5))
    for g in np.unique(groups):
        assert np.unique(fold[groups == g]).size == 1
    # "a": 20 groups of 2 views, 4 a fold; "b": 10 groups of 4 views, 2 a fold
    assert np.bincount(fold[y == "a"]).tolist() == [8] * 5
    assert np.bincount(fold[y == "b"]).tolist() == [8] * 5
    # "c" has 3 groups: never held out
    assert (fold[y == "c"] == -1).all()
    assert not np.array_equal(fold, crossfit_folds(y, groups, 5, random_state=1))
    # fewer than two classes with enough groups: nothing held out
    assert (crossfit_folds(y[y != "b"], groups[y != "b"], 5) == -1).all()


def test_out_of_fold_answers_never_come_from_a_model_that_saw_the_group():
    X, y, groups = make_views()
    lib = ObjectUnityLibrary(
        Memory(), slice_components=None, size_check=None, calibration_folds=4
    ).fit(X, y, groups=groups)
    folds = crossfit_folds(y, groups, 4)
    assert (folds >= 0).all()
    features, width = lib._reduce(X)
    oof = lib._crossfit_answers(Memory(), X, features, width, y, folds)
    # every held-out view answered by models that never saw it: uniform
    np.testing.assert_allclose(oof["answer"], 0.25)
    # the shipped models saw every view: certain and right on each
    np.testing.assert_array_equal(lib.predict(X), y)
    np.testing.assert_allclose(lib.predict_confidence(X), 1.0)
    # the threshold is taken on the out-of-fold answers, uniform, not on the shipped models'
    assert lib.auto_threshold_ == pytest.approx(0.25)


def test_temperature_and_threshold_are_those_of_the_out_of_fold_answers():
    X, y, groups = make_views(n_per_class=60, seed=2)
    base = LogisticRegression(max_iter=500)
    params = dict(estimator=base, slice_components=None, size_check=None)
    lib = ObjectUnityLibrary(calibration_folds=3, **params).fit(X, y, groups=groups)
    folds = crossfit_folds(y, groups, 3)
    order = np.flatnonzero(folds >= 0)
    answers = np.zeros((y.size, 4))
    for f in range(3):
        # a library of the other folds' views, uncalibrated, answers the fold
        part = ObjectUnityLibrary(calibration=None, **params)
        part.fit(X[np.flatnonzero(folds != f)], y[folds != f])
        mine = np.flatnonzero(folds == f)
        answers[mine] = part.predict_proba(X[mine])
    index = np.searchsorted(lib.classes_, y)
    scaling = TemperatureScaling(bounds=(MIN_TEMPERATURE, 50.0)).fit(answers[order], index[order])
    assert lib.temperature_ == pytest.approx(scaling.temperature_, rel=1e-9)
    conf = scaling.transform(answers).max(axis=1)
    kinds = threshold_kinds(None, X.occluded)
    assert lib.auto_threshold_ == pytest.approx(lowest_quantile(conf, kinds), rel=1e-9)
    # the shipped models: fitted on every view, as a library without calibration
    plain = ObjectUnityLibrary(calibration=None, **params).fit(X, y)
    raw = lib.predict_proba(X) ** lib.temperature_
    np.testing.assert_allclose(
        raw / raw.sum(axis=1, keepdims=True), plain.predict_proba(X), rtol=1e-6, atol=1e-9
    )


def test_the_default_is_one_split_unchanged():
    X, y, groups = make_views()
    lib = ObjectUnityLibrary(LogisticRegression(max_iter=500)).fit(X, y, groups=groups)
    assert lib.calibration_folds is None
    same = ObjectUnityLibrary(LogisticRegression(max_iter=500), calibration_folds=None)
    same.fit(X, y, groups=groups)
    assert same.temperature_ == lib.temperature_
    crossed = ObjectUnityLibrary(LogisticRegression(max_iter=500), calibration_folds=5)
    crossed.fit(X, y, groups=groups)
    assert crossed.temperature_ != lib.temperature_
    # the shipped models are the same: every view (refit) either way
    np.testing.assert_allclose(_untempered(crossed, X), _untempered(lib, X), rtol=1e-9, atol=1e-12)


def _untempered(lib, X):
    features, width = lib._reduce(X)
    return lib._consult_untempered(_Rows(X, np.arange(len(X))), features, width)["answer"]


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"calibration": "sigmoid"}, "temperature"),
        ({"unknown_score": "learned"}, "learned"),
        ({"unknown_score": "distance"}, "learned or distance"),
        ({"refit": False}, "refit"),
        ({"calibration_folds": 1}, "calibration_folds"),
    ],
)
def test_folds_refuse_what_they_do_not_fit(params, match):
    X, y, groups = make_views()
    lib = ObjectUnityLibrary(LogisticRegression(), **{"calibration_folds": 3, **params})
    with pytest.raises(ValueError, match=match):
        lib.fit(X, y, groups=groups)


def test_folds_without_calibration_change_nothing():
    X, y, groups = make_views()
    a = ObjectUnityLibrary(calibration=None, calibration_folds=3).fit(X, y, groups=groups)
    b = ObjectUnityLibrary(calibration=None).fit(X, y, groups=groups)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))


def test_folds_pickle_clone_and_old_states_load_with_one_split():
    X, y, groups = make_views()
    lib = ObjectUnityLibrary(calibration_folds=3, n_jobs=2).fit(X, y, groups=groups)
    assert clone(lib).get_params()["calibration_folds"] == 3
    again = pickle.loads(pickle.dumps(lib))
    np.testing.assert_array_equal(again.predict_proba(X), lib.predict_proba(X))
    single = ObjectUnityLibrary(calibration_folds=3).fit(X, y, groups=groups)
    assert single.temperature_ == lib.temperature_
    np.testing.assert_array_equal(single.predict_proba(X), lib.predict_proba(X))
    one = ObjectUnityLibrary().fit(X, y, groups=groups)
    old = written_before(one, "calibration_folds")
    assert old.get_params()["calibration_folds"] is None
    np.testing.assert_array_equal(old.predict_proba(X), one.predict_proba(X))
