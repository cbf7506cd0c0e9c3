"""ObjectUnityLibrary: the models it fits, the ones it consults, and what it answers."""

from __future__ import annotations

import pickle
import warnings

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.exceptions import NotFittedError
from sklearn.linear_model import LogisticRegression
from sklearn.utils.estimator_checks import check_estimator
from test_refit import written_before

from skslice import (
    DescriptorBatch,
    ObjectCloud,
    ObjectUnityLibrary,
    candidate_view_sets,
    default_estimator,
    published_estimator,
)

SHAPE = (2, 2)  # four features per slice
K = 3


def make_batch(n_per_class=30, seed=0, occluded=None, observed=None, view_sets=None):
    """Three classes; slice j of class c has mean c * (j + 1): every prefix separates them."""
    rng = np.random.default_rng(seed)
    y = np.repeat(np.array(["a", "b", "c"]), n_per_class)
    code = np.repeat(np.arange(3), n_per_class)
    feats = rng.normal(scale=0.3, size=(y.size, K, 4))
    feats += (code[:, None] * (np.arange(K) + 1))[:, :, None]
    obs = np.full(y.size, K) if observed is None else np.asarray(observed)
    for i, o in enumerate(obs):
        feats[i, o:] = 1.0  # padded slices
    return (
        DescriptorBatch(
            feats.reshape(y.size, -1),
            obs,
            SHAPE,
            occluded=occluded,
            view_sets=view_sets,
            face_areas=np.tile([0.01, 0.02, 0.04], (y.size, 1)),
            viewed_face=np.full(y.size, 2),
        ),
        y,
    )


def test_one_model_per_view_set_and_slice_count():
    X, y = make_batch()
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None).fit(X, y)
    assert sorted(lib.estimators_) == [("all", 1), ("all", 2), ("all", 3)]
    assert lib.n_slices_ == K
    assert lib.view_sets_ == ("all",)
    assert list(lib.classes_) == ["a", "b", "c"]
    # model k sees exactly the first k slices
    assert [lib.estimators_[("all", k)].n_features_in_ for k in (1, 2, 3)] == [4, 8, 12]
    proba = lib.predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert lib.score(X, y) == 1.0


def test_slice_count_rule_follows_occlusion():
    X, y = make_batch()
    lib = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, slice_rule="occlusion"
    ).fit(X, y)
    occ = [True, False, True, None]
    Xt, _ = make_batch(
        n_per_class=2, seed=1, occluded=occ + [False, False], observed=[1, 1, 5, 2, 3, 3]
    )
    used = [[(e["view_set"], e["n_slices"]) for e in ex] for ex in lib.explain(Xt)]
    # occluded with 1 observed slice -> model 1; unoccluded -> K; more than K -> K; unknown -> K
    assert used[:4] == [[("all", 1)], [("all", K)], [("all", K)], [("all", K)]]
    full = ObjectUnityLibrary(LogisticRegression(), slice_components=None, slice_rule="full")
    assert {e[0]["n_slices"] for e in full.fit(X, y).explain(Xt)} == {K}
    observed = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, slice_rule="observed"
    )
    assert [e[0]["n_slices"] for e in observed.fit(X, y).explain(Xt)] == [1, 1, 3, 2, 3, 3]
    # "upward" (the default): an occluded sample consults every model from its observed
    # count to K (with combine="max", the most confident answers); the others consult K alone
    upward = ObjectUnityLibrary(LogisticRegression(), slice_components=None, combine="max")
    upward.fit(X, y)
    assert upward.slice_rule == "upward"
    consulted = upward.explain(Xt)
    assert [[e["n_slices"] for e in ex] for ex in consulted[:4]] == [
        list(range(1, K + 1)),
        [K],
        [K],
        [K],
    ]
    first = consulted[0]
    best = max(range(K), key=lambda j: (first[j]["probability"], -j))
    assert [e["chosen"] for e in first] == [j == best for j in range(K)]
    np.testing.assert_allclose(
        upward.predict_proba(Xt)[0], list(first[best]["probabilities"].values())
    )


def test_combine_mean_averages_the_models_of_an_occluded_sample():
    X, y = make_batch()
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None, size_check=None)
    assert lib.combine == "mean"  # the default
    lib.fit(X, y)
    T = lib.temperature_
    Xt, _ = make_batch(
        n_per_class=2,
        seed=1,
        occluded=[True, False, True, None, True, False],
        observed=[1, 1, 2, 2, 3, 3],
    )
    consulted = lib.explain(Xt)
    proba = lib.predict_proba(Xt)
    raw = {
        k: lib.estimators_[("all", k)].predict_proba(Xt.features[:, : k * Xt.slice_size])
        for k in range(1, K + 1)
    }
    for i, (occ, obs) in enumerate(zip(Xt.occluded, Xt.n_observed_slices)):
        ks = list(range(obs, K + 1)) if occ is True else [K]
        assert [e["n_slices"] for e in consulted[i]] == ks
        # the mean of the models' own probabilities, then the answer's temperature
        mean = np.mean([raw[k][i] for k in ks], axis=0)
        want = mean ** (1 / T) / (mean ** (1 / T)).sum()
        np.testing.assert_allclose(proba[i], want, rtol=1e-10)
        # reported as chosen: the model most confident in the answer
        top = int(np.argmax(want))
        chosen = [e["chosen"] for e in consulted[i]]
        assert chosen == [
            j == int(np.argmax([raw[k][i][top] for k in ks])) for j in range(len(ks))
        ]
    # an unoccluded sample is answered as with combine="max", to the bit
    other = lib.set_params(combine="max").predict_proba(Xt)
    whole = np.array([o is not True for o in Xt.occluded])
    assert np.array_equal(other[whole], proba[whole])
    assert not np.allclose(other[~whole], proba[~whole])


def test_explain_matches_predict_proba():
    X, y = make_batch(view_sets=[("front",), ("side",), ("top",)] * 30)
    lib = ObjectUnityLibrary(LogisticRegression(), view_sets="auto", slice_components=None)
    lib.fit(X, y)
    assert lib.view_sets_ == ("front", "side", "top")
    assert len(lib.estimators_) == 3 * K
    proba = lib.predict_proba(X)
    for i, entries in enumerate(lib.explain(X)):
        # viewed face is the largest: front and side are consulted
        assert [e["view_set"] for e in entries] == ["front", "side"]
        chosen = [e for e in entries if e["chosen"]]
        assert len(chosen) == 1
        assert chosen[0]["probability"] == max(e["probability"] for e in entries)
        np.testing.assert_allclose(list(chosen[0]["probabilities"].values()), proba[i])


def test_candidate_view_sets_rule():
    assert candidate_view_sets([0.01, 0.02, 0.04], 2) == ("front", "side")
    assert candidate_view_sets([0.01, 0.02, 0.04], 1) == ("side",)
    assert candidate_view_sets([0.01, 0.02, 0.04], 0) == ("side", "top")
    assert candidate_view_sets([0.04, 0.04, 0.04], 0) == ("front",)
    # viewed face equal to the largest within 20 %: it may be largest or middle
    assert candidate_view_sets([0.01, 0.035, 0.04], 1) == ("front", "side")
    assert candidate_view_sets([0.01, 0.035, 0.04], 1, tolerance=0.05) == ("side",)
    with pytest.raises(ValueError, match="face_areas"):
        candidate_view_sets([0.01, np.nan, 0.04], 1)


def test_plain_arrays_read_slice_counts_from_padding():
    X, y = make_batch(observed=[3, 2, 1] * 30)
    lib = ObjectUnityLibrary(LogisticRegression(), slice_size=4, slice_components=None)
    lib.fit(np.asarray(X), y)
    assert lib.n_slices_ == K
    batch, _ = lib._as_batch(np.asarray(X)[:3], reset=False)
    assert batch.n_observed_slices.tolist() == [3, 2, 1]


@pytest.mark.parametrize(
    "estimator",
    [LogisticRegression(), HistGradientBoostingClassifier(max_iter=20), None],
    ids=["logistic", "hgb", "default"],
)
def test_any_classifier_with_predict_proba(estimator):
    X, y = make_batch()
    lib = ObjectUnityLibrary(estimator).fit(X, y)
    assert lib.score(X, y) >= 0.95
    assert lib.slice_pca_ is not None
    assert lib.slice_pca_.n_components_ == 4


def test_slice_pca_ignores_padded_slices():
    X, y = make_batch(observed=[1] * 90)
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=2).fit(X, y)
    # fitted on the 90 observed first slices only: their mean, not the padding's ones
    np.testing.assert_allclose(lib.slice_pca_.mean_, X.features[:, :4].mean(axis=0))


def test_single_class_view_set_and_errors():
    X, y = make_batch(view_sets=[("front",)] * 89 + [("top",)])
    lib = ObjectUnityLibrary(LogisticRegression(), view_sets="auto", slice_components=None)
    lib.fit(X, y)
    top = lib.estimators_[("top", 1)]
    assert list(top.classes_) == ["c"]
    with pytest.raises(ValueError, match="at least two classes"):
        ObjectUnityLibrary().fit(X[:10], y[:10])
    with pytest.raises(NotFittedError):
        ObjectUnityLibrary().predict(X)
    with pytest.raises(ValueError, match="features"):
        lib.predict(np.zeros((2, 5)))
    with pytest.raises(TypeError, match="descriptors, not clouds"):
        lib.predict([ObjectCloud(np.zeros((2, 3)))])
    with pytest.raises(ValueError, match="no training sample"):
        ObjectUnityLibrary(view_sets=["side"]).fit(X, y)


def test_clone_pickle_joblib(tmp_path):
    X, y = make_batch()
    lib = ObjectUnityLibrary(LogisticRegression(), n_jobs=2).fit(X, y)
    assert clone(lib).get_params()["n_jobs"] == 2
    again = pickle.loads(pickle.dumps(lib))
    np.testing.assert_array_equal(again.predict_proba(X), lib.predict_proba(X))
    joblib.dump(lib, tmp_path / "lib.joblib")
    np.testing.assert_array_equal(joblib.load(tmp_path / "lib.joblib").predict(X), lib.predict(X))


def test_a_library_written_before_combine_answers_as_then():
    X, y = make_batch()
    lib = ObjectUnityLibrary(LogisticRegression()).fit(X, y)
    old = written_before(lib, "combine")
    assert old.combine == "max"
    Xt, _ = make_batch(n_per_class=2, seed=1, occluded=[True, False] * 3, observed=[1] * 6)
    np.testing.assert_array_equal(
        old.predict_proba(Xt), lib.set_params(combine="max").predict_proba(Xt)
    )


def test_n_jobs_gives_identical_models():
    X, y = make_batch()
    a = ObjectUnityLibrary(n_jobs=None).fit(X, y).predict_proba(X)
    b = ObjectUnityLibrary(n_jobs=2).fit(X, y).predict_proba(X)
    np.testing.assert_array_equal(a, b)


def test_default_and_published_estimators():
    est = default_estimator()
    assert isinstance(est, HistGradientBoostingClassifier)
    assert (est.max_iter, est.max_bins, est.learning_rate, est.random_state) == (60, 63, 0.1, 0)
    steps = [name for name, _ in published_estimator().steps]
    assert steps == ["standardscaler", "calibratedclassifiercv"]
    cal = published_estimator().steps[-1][1]
    assert cal.method == "sigmoid"
    assert cal.cv == 3
    assert cal.estimator.gamma == "auto"


@pytest.mark.parametrize(
    "params",
    [
        {"unknown_score": "probability"},
        {"unknown_score": "learned"},
        {"unknown_score": "distance"},
        {"unknown_score": "probability", "refit": False},
        {"unknown_score": "probability", "calibration_folds": 3},
    ],
)
def test_scikit_learn_estimator_checks_on_plain_arrays(params):
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None, **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = check_estimator(lib, on_fail=None)
    failed = [r["check_name"] for r in results if r["status"] == "failed"]
    assert len(results) > 40
    assert failed == []


def test_occlusion_flags_as_numpy_booleans_count_as_occluded():
    X, y = make_batch()
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None).fit(X, y)
    flags = [True, False] * 3
    plain, _ = make_batch(n_per_class=2, seed=1, occluded=flags, observed=[1] * 6)
    numpy, _ = make_batch(n_per_class=2, seed=1, occluded=np.array(flags), observed=[1] * 6)
    assert list(numpy.occluded) == flags
    assert all(type(o) is bool for o in numpy.occluded)
    np.testing.assert_array_equal(lib.predict_proba(numpy), lib.predict_proba(plain))
    # an occluded cloud seen through one slice is answered as occluded, not as a whole view
    whole, _ = make_batch(n_per_class=2, seed=1, occluded=[False] * 6, observed=[1] * 6)
    assert not np.array_equal(lib.predict_proba(numpy), lib.predict_proba(whole))
    with pytest.raises(TypeError, match="occluded must hold True, False or None"):
        make_batch(n_per_class=2, occluded=[1, 0, 1, 0, 1, 0])
