"""Calibration measures, temperature scaling, the size check and unknown objects."""

from __future__ import annotations

import itertools
import pickle

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import brier_score_loss
from sklearn.neighbors import KNeighborsClassifier

from skslice import (
    DescriptorBatch,
    ObjectUnityLibrary,
    accuracy_at_coverage,
    brier_score,
    calibration_summary,
    expected_calibration_error,
    reliability_bins,
)
from skslice._calibration import TemperatureScaling
from skslice._library import (
    AUTO_FALSE_REJECTS,
    MIN_KIND_VIEWS,
    MIN_TEMPERATURE,
    _temper,
    calibration_split,
    default_groups,
    lowest_quantile,
)
from skslice._size import SizeModel, sorted_extents


def _ece_reference(correct, conf, n_bins=10):
    """ECE by an explicit loop over bins (lower edge open, first bin closed)."""
    total = 0.0
    for b in range(n_bins):
        lo, hi = b / n_bins, (b + 1) / n_bins
        sel = [(c, p) for c, p in zip(correct, conf) if (lo < p <= hi) or (b == 0 and p == 0)]
        if sel:
            acc = np.mean([c for c, _ in sel])
            mean_p = np.mean([p for _, p in sel])
            total += len(sel) * abs(acc - mean_p)
    return total / len(conf)


def test_ece_matches_a_loop_reference():
    rng = np.random.default_rng(0)
    conf = rng.uniform(size=500)
    conf[:5] = [0.0, 0.1, 0.2, 1.0, 0.55]  # bin edges
    correct = rng.uniform(size=500) < conf**2
    assert expected_calibration_error(correct, conf) == pytest.approx(
        _ece_reference(correct, conf), abs=1e-12
    )
    b = reliability_bins(correct, conf)
    assert b["count"].sum() == 500
    assert b["edges"][-1] == 1.0
    # perfectly calibrated in expectation: small ECE
    conf = rng.uniform(size=20000)
    assert expected_calibration_error(rng.uniform(size=20000) < conf, conf) < 0.02


def test_brier_and_coverage():
    rng = np.random.default_rng(1)
    p1 = rng.uniform(size=200)
    y = (rng.uniform(size=200) < p1).astype(int)
    # two classes: the multi-class score is twice scikit-learn's binary one
    ours = brier_score(y, np.column_stack([1 - p1, p1]), [0, 1])
    assert ours == pytest.approx(2 * brier_score_loss(y, p1))
    # an unknown true label: the target vector is zero
    assert brier_score(["z"], [[0.6, 0.4]], ["a", "b"]) == pytest.approx(0.52)
    correct = [True, False, True, False, True]
    conf = [0.9, 0.8, 0.7, 0.6, 0.5]
    assert [accuracy_at_coverage(correct, conf, c) for c in (0.2, 0.4, 0.6, 1.0)] == [
        1.0,
        0.5,
        pytest.approx(2 / 3),
        0.6,
    ]
    s = calibration_summary(["a"] * 5, ["a", "b", "a", "b", "a"], conf)
    assert s["wrong_confident"] == 0
    assert s["accuracy"] == 0.6
    with pytest.raises(ValueError, match="same length"):
        expected_calibration_error([True], [0.5, 0.5])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        expected_calibration_error([True], [1.5])


def test_temperature_scaling_recovers_the_temperature():
    rng = np.random.default_rng(2)
    z = rng.normal(scale=3.0, size=(20000, 4))
    true_p = np.exp(z / 2.5)
    true_p /= true_p.sum(axis=1, keepdims=True)
    y = np.array([rng.choice(4, p=p) for p in true_p])
    P = np.exp(z) / np.exp(z).sum(axis=1, keepdims=True)  # overconfident by T = 2.5
    ts = TemperatureScaling().fit(P, y)
    assert ts.temperature_ == pytest.approx(2.5, rel=0.05)
    Q = ts.transform(P)
    np.testing.assert_allclose(Q.sum(axis=1), 1.0)
    assert (Q.argmax(axis=1) == P.argmax(axis=1)).all()
    np.testing.assert_allclose(Q, true_p, atol=0.05)


def test_calibration_split_keeps_groups_together():
    y = np.repeat(["a", "b", "c"], 40)
    groups = np.arange(120) // 4  # four mirrorings per view
    held = calibration_split(y, groups, 0.2)
    for g in np.unique(groups):
        assert len(set(held[groups == g])) == 1
    # 20 % of each class's 10 groups
    assert [int(held[y == c].sum()) for c in "abc"] == [8, 8, 8]
    # too few groups per class: nothing held out
    assert not calibration_split(y[:8], np.arange(8), 0.2).any()


def test_sorted_extents_and_size_model():
    ext = np.array([[0.1, 0.05, 0.02]])
    areas = np.array([[0.05 * 0.02, 0.1 * 0.02, 0.1 * 0.05]])
    np.testing.assert_allclose(sorted_extents(areas), ext)
    assert np.isnan(sorted_extents([[0.0, 1.0, 1.0]])).all()
    rng = np.random.default_rng(3)

    def areas_of(e):
        return np.column_stack([e[:, 1] * e[:, 2], e[:, 0] * e[:, 2], e[:, 0] * e[:, 1]])

    train = np.array([0.10, 0.05, 0.02]) * np.exp(rng.normal(scale=0.03, size=(200, 3)))
    model = SizeModel(0.1).fit(areas_of(train), [False] * 200, ["box"] * 200, ["box"])
    probe = np.array([[0.10, 0.05, 0.02], [0.20, 0.10, 0.04], [0.05, 0.025, 0.01]])
    p_whole = model.pvalues(areas_of(probe), [False] * 3)[:, 0]
    p_occl = model.pvalues(areas_of(probe), [True] * 3)[:, 0]
    assert p_whole[0] > 0.5
    assert p_whole[1] < 1e-4
    assert p_whole[2] < 1e-4
    # an occluded view is only an upper bound: smaller is fine, larger is not
    assert p_occl[2] == 1.0
    assert p_occl[1] < 1e-4
    # occluded training views do not enter the distribution
    m2 = SizeModel(0.1).fit(
        areas_of(np.vstack([train, probe[1:2]])), [False] * 200 + [True], ["box"] * 201, ["box"]
    )
    assert m2.log_extents_[0].shape == (200, 3)


def _boxes(n_per_class=40, seed=0, scale=1.0, occluded=None, spread=0.8):
    """Two classes told apart by their features; boxes of sizes 0.1 and 0.2 m."""
    rng = np.random.default_rng(seed)
    y = np.repeat(np.array(["small", "large"]), n_per_class)
    code = (y == "large").astype(float)
    feats = rng.normal(scale=spread, size=(y.size, 8)) + 1.5 * code[:, None]
    size = (0.1 + 0.1 * code) * scale
    ext = (
        size[:, None]
        * np.array([1.0, 0.6, 0.3])
        * np.exp(rng.normal(scale=0.03, size=(y.size, 3)))
    )
    areas = np.column_stack([ext[:, 1] * ext[:, 2], ext[:, 0] * ext[:, 2], ext[:, 0] * ext[:, 1]])
    batch = DescriptorBatch(
        feats, [2] * y.size, (2, 2), occluded=occluded, face_areas=areas, viewed_face=[2] * y.size
    )
    return batch, y


def test_library_calibrates_and_abstains():
    X, y = _boxes(200)
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None).fit(X, y)
    assert lib.calibrated_
    assert lib.temperature_ > 0
    Xt, _yt = _boxes(50, seed=1)
    proba = lib.predict_proba(Xt)
    assert proba.shape == (100, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    # no threshold: always a class; with one: "unknown" below it, classes otherwise
    assert set(lib.predict(Xt)) <= {"small", "large"}
    conf = lib.predict_confidence(Xt)
    lib.set_params(unknown_threshold=0.9)
    pred = lib.predict(Xt)
    assert ((pred == "unknown") == (conf < 0.9)).all()
    assert (pred == "unknown").any()
    np.testing.assert_array_equal(lib.predict_proba(Xt), proba)
    why = lib.explain(Xt)
    i = int(np.flatnonzero(pred == "unknown")[0])
    assert why[i][0]["answer"] == "unknown"
    assert "below the unknown threshold" in why[i][0]["reason"]
    # integer classes: -1; an explicit label
    lib_int = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, unknown_threshold=0.9
    ).fit(X, (y == "large").astype(int))
    assert set(lib_int.predict(Xt)) <= {-1, 0, 1}
    assert -1 in lib_int.predict(Xt)
    lib.set_params(unknown_label="?")
    assert "?" in set(lib.predict(Xt))
    lib.set_params(unknown_label="small")
    with pytest.raises(ValueError, match="is one of the classes"):
        lib.predict(Xt)


def _held_out(X, y, lib):
    held = calibration_split(y, default_groups(X, y), lib.calibration_fraction)
    return X[np.flatnonzero(held)], y[held]


def test_answer_temperature_is_fitted_on_the_held_out_answers():
    X, y = _boxes(200, seed=2)
    # nearest neighbours are overconfident (probability 1 from 3 neighbours)
    # refit=False: the models that answered the held-out views (refit=True keeps the same
    # temperature, tests/test_refit.py)
    lib = ObjectUnityLibrary(
        KNeighborsClassifier(3), slice_components=None, size_check=None, refit=False
    )
    lib.fit(X, y)
    # the models stay uncalibrated; one temperature for the library's answers
    assert isinstance(lib.estimators_[("all", 2)], KNeighborsClassifier)
    Xh, yh = _held_out(X, y, lib)
    assert 0 < len(yh) < len(y)
    # unoccluded views consult the 2-slice model: the reference temperature
    raw = lib.estimators_[("all", 2)].predict_proba(Xh.features)
    ref = TemperatureScaling().fit(raw, np.searchsorted(lib.classes_, yh)).temperature_
    assert ref > 1.2
    assert lib.temperature_ == pytest.approx(ref, rel=1e-3)
    # the answers are the uncalibrated model's, ranked in the same order
    Xt, _ = _boxes(50, seed=8)
    p = lib.estimators_[("all", 2)].predict_proba(Xt.features)
    np.testing.assert_array_equal(lib.predict(Xt), lib.classes_[p.argmax(axis=1)])
    conf = lib.predict_confidence(Xt)
    q = p ** (1 / lib.temperature_)
    np.testing.assert_allclose(conf, q.max(axis=1) / q.sum(axis=1))
    order = np.argsort(p.max(axis=1), kind="stable")
    assert (np.diff(conf[order]) >= -1e-12).all()
    assert conf.min() < p.max(axis=1).min()
    # per model: each model has its own temperature, the library's is 1
    per = ObjectUnityLibrary(
        KNeighborsClassifier(3), slice_components=None, calibration="model-temperature"
    ).fit(X, y)
    assert per.temperature_ == 1.0
    assert all(per.estimators_[("all", k)].temperature_ > 0 for k in (1, 2))
    assert per.estimators_[("all", 2)].temperature_ == pytest.approx(ref, rel=1e-3)
    # logistic regression is underconfident here: the temperature sharpens, down to its
    # bound MIN_TEMPERATURE
    lr = ObjectUnityLibrary(LogisticRegression(), slice_components=None, refit=False).fit(X, y)
    raw = lr.estimators_[("all", 2)].predict_proba(Xh.features)
    free = TemperatureScaling().fit(raw, np.searchsorted(lr.classes_, yh)).temperature_
    assert free < MIN_TEMPERATURE
    assert lr.temperature_ == pytest.approx(MIN_TEMPERATURE, abs=1e-3)
    bounded = TemperatureScaling(bounds=(MIN_TEMPERATURE, 50.0))
    assert bounded.fit(raw, np.searchsorted(lr.classes_, yh)).temperature_ == pytest.approx(
        lr.temperature_, rel=1e-3
    )


def test_auto_threshold_rejects_five_percent_of_the_held_out_views():
    X, y = _boxes(200, seed=2)
    lib = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, unknown_threshold="auto", refit=False
    ).fit(X, y)
    Xh, _ = _held_out(X, y, lib)
    conf = lib.predict_confidence(Xh)
    assert lib.auto_threshold_ == pytest.approx(np.quantile(conf, AUTO_FALSE_REJECTS))
    assert 0.5 < lib.auto_threshold_ < 1
    pred = lib.predict(Xh)
    assert np.mean(pred == "unknown") == pytest.approx(AUTO_FALSE_REJECTS, abs=0.02)
    Xt, _ = _boxes(100, seed=9)
    np.testing.assert_array_equal(
        lib.predict(Xt) == "unknown", lib.predict_confidence(Xt) < lib.auto_threshold_
    )
    assert f"{lib.auto_threshold_:.3g}" in next(
        e[0]["reason"] for e, u in zip(lib.explain(Xt), lib.predict(Xt)) if u == "unknown"
    )


def _clean_and_noisy(seed=2):
    """Clean views and views twice as spread (a sensor's), with their kinds."""
    Xc, yc = _boxes(200, seed=seed)
    Xn, yn = _boxes(200, seed=seed + 100, spread=1.6)
    X = DescriptorBatch.concatenate([Xc, Xn])
    return X, np.r_[yc, yn], np.repeat(["grid", "table"], [yc.size, yn.size])


def test_auto_threshold_is_taken_on_every_kind_of_held_out_view():
    X, y, kinds = _clean_and_noisy()
    groups = np.arange(y.size)
    # refit=False: the models that answered the held-out views
    kw = {"slice_components": None, "unknown_threshold": "auto", "refit": False}
    lib = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups, view_kinds=kinds)
    pooled = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups)
    clean = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X[:400], y[:400], groups[:400])
    # each kind's threshold is the quantile of its own held-out views (a direct reference)
    held = calibration_split(y, groups, lib.calibration_fraction)
    for kind in ("grid", "table"):
        rows = np.flatnonzero(held & (kinds == kind))
        conf = lib.predict_confidence(X[rows])
        assert lib.auto_thresholds_[f"{kind} whole"] == pytest.approx(
            np.quantile(conf, AUTO_FALSE_REJECTS)
        )
    assert lib.auto_threshold_ == min(lib.auto_thresholds_.values())
    assert lib.auto_threshold_ == lib.auto_thresholds_["table whole"]
    assert lib.auto_threshold_ < pooled.auto_threshold_ < clean.auto_threshold_
    assert list(pooled.auto_thresholds_) == ["whole"]
    # the same models and temperature: only the threshold differs
    np.testing.assert_array_equal(lib.predict_proba(X), pooled.predict_proba(X))
    # new noisy views of known objects: about 5 % rejected, fewer than by the clean threshold
    Xt, _ = _boxes(500, seed=31, spread=1.6)
    rejected = {
        name: float(np.mean(m.predict(Xt) == "unknown"))
        for name, m in (("kinds", lib), ("pooled", pooled), ("clean", clean))
    }
    assert rejected["kinds"] == pytest.approx(AUTO_FALSE_REJECTS, abs=0.03)
    assert rejected["kinds"] < rejected["pooled"] < rejected["clean"]
    assert rejected["clean"] > 0.15
    # determinism, and the thresholds kept through pickling
    again = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups, view_kinds=kinds)
    assert again.auto_thresholds_ == lib.auto_thresholds_
    back = pickle.loads(pickle.dumps(lib))
    assert back.auto_thresholds_ == lib.auto_thresholds_
    np.testing.assert_array_equal(back.predict(Xt), lib.predict(Xt))
    with pytest.raises(ValueError, match="view_kinds must have shape"):
        ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, view_kinds=kinds[:-1])


def test_occluded_views_are_a_kind_of_their_own():
    X, y = _boxes(200, seed=3)
    Xo, yo = _boxes(200, seed=4, spread=1.6, occluded=[True] * 400)  # harder, occluded
    X = DescriptorBatch.concatenate([X, Xo])
    y = np.r_[y, yo]
    groups = np.r_[np.arange(400), np.arange(400)]  # each occluded copy with its view
    kw = {"slice_components": None, "unknown_threshold": "auto", "refit": False}
    lib = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups)
    assert set(lib.auto_thresholds_) == {"whole", "occluded"}
    held = calibration_split(y, groups, lib.calibration_fraction)
    occluded = np.r_[np.zeros(400, bool), np.ones(400, bool)]
    conf = lib.predict_confidence(X[np.flatnonzero(held & occluded)])
    assert lib.auto_threshold_ == pytest.approx(np.quantile(conf, AUTO_FALSE_REJECTS))
    assert lib.auto_threshold_ == lib.auto_thresholds_["occluded"] < lib.auto_thresholds_["whole"]
    both = lib.predict_confidence(X[np.flatnonzero(held)])
    assert lib.auto_threshold_ < np.quantile(both, AUTO_FALSE_REJECTS)


def test_unknown_threshold_resolves_auto_for_the_score_in_use():
    X, y, kinds = _clean_and_noisy()
    y = np.where(np.arange(y.size) % 4 < 2, y, np.char.add(y, "-b"))  # four classes
    lib = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, unknown_score="learned"
    ).fit(X, y, np.arange(y.size), view_kinds=kinds)
    assert lib.unknown_threshold_ is None
    lib.set_params(unknown_threshold=0.3)
    assert lib.unknown_threshold_ == 0.3
    lib.set_params(unknown_threshold="auto")
    assert lib.unknown_threshold_ == lib.auto_known_threshold_
    Xt, _ = _boxes(50, seed=12, spread=1.6)
    np.testing.assert_array_equal(
        lib.predict(Xt) == "unknown", lib.known_score(Xt) < lib.unknown_threshold_
    )
    lib.set_params(unknown_score="probability")
    assert lib.unknown_threshold_ == lib.auto_threshold_
    lib.set_params(unknown_score="distance")  # no distances kept: the combined probability
    assert lib.unknown_threshold_ == lib.auto_threshold_


def test_sized_score_is_the_probability_weighed_by_the_size_plausibility():
    X, y, kinds = _clean_and_noisy()
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None, size_tolerance=0.1)
    lib.fit(X, y, np.arange(y.size), view_kinds=kinds)
    # boxes 20 % larger than trained: plausible enough to keep (0.01), not to count whole (0.2)
    Xt, _ = _boxes(50, seed=12, scale=1.2)
    conf = lib.predict_confidence(Xt)
    top = np.argmax(lib.predict_proba(Xt), axis=1)
    size = lib.size_model_.pvalues(Xt.face_areas, Xt.occluded, 0.1)[np.arange(top.size), top]
    assert np.mean((size > 0.01) & (size < 0.2)) > 0.5
    lib.set_params(unknown_score="sized")
    np.testing.assert_allclose(lib.known_score(Xt), conf * np.minimum(1.0, size / 0.2))
    # views of the trained sizes score as their probability
    Xs, _ = _boxes(50, seed=13)
    assert np.mean(lib.known_score(Xs) == lib.predict_confidence(Xs)) > 0.9
    # its own automatic threshold, taken on the same held-out views: never above the probability's
    assert 0 < lib.auto_sized_threshold_ <= lib.auto_threshold_
    lib.set_params(unknown_threshold="auto")
    assert lib.unknown_threshold_ == lib.auto_sized_threshold_
    np.testing.assert_array_equal(
        lib.predict(Xt) == "unknown", lib.known_score(Xt) < lib.auto_sized_threshold_
    )
    lib.set_params(unknown_threshold=0.5)
    sized = np.mean(lib.predict(Xt) == "unknown")
    lib.set_params(unknown_score="probability")
    # at 0.5: 50 of 50 against 1 of 50 in this run
    assert sized > 0.9
    assert np.mean(lib.predict(Xt) == "unknown") < 0.1
    lib.set_params(unknown_score="sized")
    i = int(np.flatnonzero((lib.predict(Xt) == "unknown") & (conf >= 0.5))[0])
    assert lib.explain(Xt[i : i + 1])[0][0]["reason"].startswith("known-object score")


def test_a_kind_of_too_few_held_out_views_does_not_set_the_threshold_alone():
    scores = np.r_[np.linspace(0.5, 1.0, 200), np.full(MIN_KIND_VIEWS - 1, 0.1)]
    kinds = np.repeat(["grid", "few"], [200, MIN_KIND_VIEWS - 1])
    assert lowest_quantile(scores, kinds) == pytest.approx(np.quantile(scores[:200], 0.05))
    assert lowest_quantile(scores[200:], kinds[200:]) == pytest.approx(0.1)
    assert lowest_quantile(scores, None) == pytest.approx(np.quantile(scores, 0.05))


@pytest.mark.parametrize("unknown_score", ["learned", "distance"])
def test_the_other_scores_thresholds_are_taken_on_every_kind_too(unknown_score):
    X, y, kinds = _clean_and_noisy()
    y = np.where(np.arange(y.size) % 4 < 2, y, np.char.add(y, "-b"))  # four classes
    kw = {"slice_components": None, "size_check": None, "unknown_score": unknown_score}
    kw["refit"] = False  # the models that answered the held-out views
    groups = np.arange(y.size)
    lib = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups, view_kinds=kinds)
    pooled = ObjectUnityLibrary(LogisticRegression(), **kw).fit(X, y, groups)
    name = {"learned": "auto_known_threshold_", "distance": "auto_distance_threshold_"}
    assert getattr(lib, name[unknown_score]) < getattr(pooled, name[unknown_score])
    held = calibration_split(y, groups, lib.calibration_fraction)
    rows = np.flatnonzero(held & (kinds == "table"))
    score = lib.known_score(X[rows])
    assert getattr(lib, name[unknown_score]) == pytest.approx(
        np.quantile(score, AUTO_FALSE_REJECTS)
    )


def test_size_check_rejects_objects_of_no_known_size():
    X, y = _boxes(200)
    lib = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, size_tolerance=0.1, unknown_threshold=0.5
    ).fit(X, y)
    huge, _ = _boxes(20, seed=4, scale=3.0)  # three times larger than anything trained
    assert (lib.predict(huge) == "unknown").all()
    why = lib.explain(huge)
    assert why[0][0]["reason"] == "the size check rejects every class"
    assert set(why[0][0]["size_rejected"]) == {"small", "large"}
    # predict_proba keeps the model's probabilities when every class is rejected
    lib.set_params(size_check=None)
    np.testing.assert_allclose(
        lib.predict_proba(huge), lib.set_params(size_check=0.01).predict_proba(huge)
    )
    # the same views occluded are only upper bounds: smaller ones pass
    tiny, _ = _boxes(20, seed=5, scale=0.3, occluded=[True] * 40)
    assert (lib.predict_confidence(tiny) > 0).all()
    tiny_whole, _ = _boxes(20, seed=5, scale=0.3)
    assert (lib.predict(tiny_whole) == "unknown").all()


def test_size_check_picks_the_class_of_the_right_size():
    X, y = _boxes(200)
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None, size_tolerance=0.1).fit(
        X, y
    )
    # features of "large", size of "small": the size check overrules the features
    Xl, _ = _boxes(20, seed=6)
    Xs, _ = _boxes(20, seed=6, scale=0.5)
    mixed = DescriptorBatch(
        Xl.features[20:], [2] * 20, (2, 2), face_areas=Xs.face_areas[20:], viewed_face=[2] * 20
    )
    assert (lib.predict(mixed) == "small").all()
    assert lib.explain(mixed)[0][0]["reason"] == "the size check rejects large"
    lib.set_params(size_check=None)
    assert (lib.predict(mixed) == "large").mean() > 0.8


def test_explain_lists_candidates_best_first():
    X, y = _boxes(100)
    lib = ObjectUnityLibrary(LogisticRegression(), slice_components=None).fit(X, y)
    Xt, _ = _boxes(10, seed=7)
    conf = lib.predict_confidence(Xt)
    for entries, c in zip(lib.explain(Xt), conf):
        cands = entries[0]["candidates"]
        assert [n for n, _ in cands]
        assert cands[0][1] == pytest.approx(c)
        assert all(a[1] >= b[1] for a, b in itertools.pairwise(cands))
        assert cands[0][0] == entries[0]["answer"]


def _clusters(n_per_class=60, seed=0, centres=None):
    """Classes as Gaussian clusters in 8 features (default: 6 classes, one axis each)."""
    rng = np.random.default_rng(seed)
    centres = 3.0 * np.eye(8)[:6] if centres is None else np.asarray(centres, dtype=float)
    y = np.repeat(np.array([f"c{c}" for c in range(len(centres))]), n_per_class)
    feats = rng.normal(size=(y.size, 8)) + np.repeat(centres, n_per_class, axis=0)
    return DescriptorBatch(feats, [2] * y.size, (2, 2)), y


def test_answer_features_against_a_direct_computation():
    from skslice._open_set import FEATURES, answer_features

    p = np.array([[0.7, 0.2, 0.1], [0.5, 0.5, 0.0]])
    d = {
        "proba": p,
        "top": np.array([0, 1]),
        "probs": [[p[0]], [np.array([0.9, 0.1, 0.0]), p[1]]],
        "best": [0, 1],
        "confidence": np.array([0.7, 0.0]),
        "size_pvalues": np.array([[0.5, 1.0, 1.0], [1.0, 0.2, 0.0]]),
    }
    F = answer_features(d, [0.6, 0.25], [False, True], [1.0, 0.5], [[1.0, 0.5], [3.0, 3.0]])
    assert F.shape == (2, len(FEATURES))
    ent0 = -(0.7 * np.log(0.7) + 0.2 * np.log(0.2) + 0.1 * np.log(0.1)) / np.log(3)
    ent1 = -2 * 0.5 * np.log(0.5) / np.log(3)
    expected = [
        [np.log(0.7), 0.5, ent0, np.log(0.5), 0.0, np.log(0.6), 0.0, 1.0],
        [np.log(1e-3), 0.0, ent1, np.log(0.2), 0.0, np.log(0.25), 1.0, 0.5],
    ]
    dist = np.log(np.array([[1.0, 0.5], [3.0, 3.0]]) + 0.05)
    size = np.array(expected)[:, 3:5]
    # without votes, their columns are 0; without joint sizes, the per-dimension ones
    np.testing.assert_allclose(F, np.hstack([expected, dist, size, np.zeros((2, 3)), size]))
    # without distances, their columns are 0; the sizes as upper bounds next
    upper = np.array([[0.9, 1.0, 1.0], [1.0, 0.5, 1.0]])
    np.testing.assert_allclose(
        answer_features(d, [0.6, 0.25], [False, True], [1.0, 0.5], size_upper=upper)[:, :12],
        np.hstack([expected, np.zeros((2, 2)), np.log([[0.9, 1.0], [0.5, 1.0]])]),
    )
    # the votes (mean, lowest, share: the first two as logs) and the joint sizes last
    votes = np.array([[0.8, 0.5, 1.0], [0.3, 0.0, 0.5]])
    joint = np.array([[0.05, 0.9, 0.2], [1.0, 0.02, 0.0]])
    F = answer_features(d, [0.6, 0.25], [False, True], [1.0, 0.5], votes=votes, size_joint=joint)
    np.testing.assert_allclose(
        F[:, 12:],
        [
            [np.log(0.8), np.log(0.5), 1.0, np.log(0.05), np.log(0.9)],
            [np.log(0.3), np.log(1e-3), 0.5, np.log(0.02), np.log(1.0)],
        ],
    )


def test_feature_novelty_against_a_brute_force_reference():
    from skslice._open_set import FeatureNovelty

    rng = np.random.default_rng(1)
    y = np.repeat([0, 1, 2], 30)
    groups = np.arange(90) // 3
    X = rng.normal(size=(90, 6)) + 4.0 * np.eye(6)[y * 2]
    X[1] = X[0]  # a near-copy (a mirroring) of the same group: kept once
    nov = FeatureNovelty().fit(X, y, groups, 3, width=3)
    assert len(nov.features_) == 89
    # the scale: median distance to the nearest view of the class in another group
    rows = np.flatnonzero(y == 1)
    for k in (1, 2):
        cols = slice(0, 3 * k)
        d = [
            min(np.linalg.norm(X[i, cols] - X[j, cols]) for j in rows if groups[j] != groups[i])
            for i in rows
        ]
        assert nov.scales_[1, k - 1] == pytest.approx(np.median(d))
    Q = rng.normal(size=(5, 6)) + 4.0 * np.eye(6)[2]
    k = np.array([1, 2, 2, 1, 2])
    answer = np.array([0, 1, 2, 1, 0])
    out = nov.distances(Q, k, answer)
    for i in range(5):
        cols = slice(0, 3 * k[i])
        per = [
            min(np.linalg.norm(Q[i, cols] - X[j, cols]) for j in np.flatnonzero(y == c))
            / nov.scales_[c, k[i] - 1]
            for c in range(3)
        ]
        np.testing.assert_allclose(out[i], [per[answer[i]], min(per)], rtol=1e-6)
    # one sample's distances do not depend on the batch it is in
    np.testing.assert_array_equal(nov.distances(Q[2:3], k[2:3], answer[2:3]), out[2:3])


@pytest.mark.parametrize("unknown_score", ["distance", "learned"])
def test_a_query_far_from_every_training_view_scores_lower_than_a_training_view(unknown_score):
    X, y = _clusters()
    lib = ObjectUnityLibrary(
        LogisticRegression(),
        slice_components=None,
        size_check=None,
        unknown_score=unknown_score,
        unknown_threshold="auto",
        known_score_inputs=["log_probability", "log_distance_answer", "log_distance_any"],
    ).fit(X, y, groups=np.arange(y.size))
    assert lib.novelty_ is not None
    # far along the axis of class c0: the classifier answers c0 surely, yet no view is there
    far = DescriptorBatch(X.features[:20] + 12.0 * np.eye(8)[0], [2] * 20, (2, 2))
    assert (lib.predict_proba(far)[:, 0] > 0.99).all()
    score_far, score_train = lib.known_score(far), lib.known_score(X)
    assert score_far.max() < np.median(score_train)
    assert (lib.predict(far) == "unknown").mean() > 0.9
    assert np.mean(lib.predict(X) == "unknown") < 0.1
    if unknown_score == "distance":
        d = lib.novelty_.distances(far.features, [2] * 20, [0] * 20)[:, 0]
        np.testing.assert_allclose(score_far, 1 / (1 + d))
        assert lib.auto_distance_threshold_ < 1


def test_known_score_inputs_choose_the_columns_and_bad_names_are_refused():
    from skslice._open_set import FEATURES

    X, y = _clusters()
    kw = dict(slice_components=None, size_check=None, unknown_score="learned")
    inputs = ["log_probability", "margin"]
    lib = ObjectUnityLibrary(LogisticRegression(), known_score_inputs=inputs, **kw)
    lib.fit(X, y, groups=np.arange(y.size))
    assert [FEATURES[j] for j in lib.known_score_.columns_] == inputs
    assert lib.known_score_.coef_.shape == (2,)
    assert lib.novelty_ is None  # no distance among the inputs: no training views kept
    for bad in (["log_probability", "size"], []):
        with pytest.raises(ValueError, match="known_score_inputs must be"):
            ObjectUnityLibrary(LogisticRegression(), known_score_inputs=bad, **kw).fit(X, y)
    with pytest.raises(ValueError, match="unknown_score"):
        ObjectUnityLibrary(LogisticRegression(), unknown_score="far").fit(X, y)


def test_known_score_is_a_logistic_regression_on_standardised_features():
    from skslice._open_set import KnownScore

    rng = np.random.default_rng(0)
    Fk = rng.normal(size=(80, 3)) + [1.0, 0.0, 5.0]
    Fu = rng.normal(size=(40, 3)) * [1.0, 2.0, 1.0]
    ks = KnownScore(C=0.5).fit(Fk, Fu)
    F = np.vstack([Fk, Fu])
    Z = (F - F.mean(axis=0)) / F.std(axis=0)
    t = np.r_[np.ones(80), np.zeros(40)]
    ref = LogisticRegression(C=0.5, class_weight="balanced", max_iter=1000).fit(Z, t)
    np.testing.assert_allclose(ks.score(F), ref.predict_proba(Z)[:, 1], rtol=1e-6)


def test_learned_known_score_rejects_unseen_classes():
    X, y = _clusters()
    groups = np.arange(y.size)
    lib = ObjectUnityLibrary(
        LogisticRegression(),
        slice_components=None,
        size_check=None,
        unknown_score="learned",
        unknown_threshold="auto",
        refit=False,  # the models that answered the held-out views
    ).fit(X, y, groups=groups)
    assert lib.known_score_ is not None
    # the threshold: 5 % of the library's own held-out views rejected
    held = calibration_split(y, groups, lib.calibration_fraction)
    Xh = DescriptorBatch(X.features[held], [2] * int(held.sum()), (2, 2))
    score_h = lib.known_score(Xh)
    assert lib.auto_known_threshold_ == pytest.approx(np.quantile(score_h, AUTO_FALSE_REJECTS))
    assert np.mean(lib.predict(Xh) == "unknown") == pytest.approx(AUTO_FALSE_REJECTS, abs=0.02)
    # objects of two classes the library never saw: on axes of their own, and between two
    Xu, _ = _clusters(
        40, seed=3, centres=[3.0 * np.eye(8)[6], 1.5 * (np.eye(8)[0] + np.eye(8)[1])]
    )
    Xk, yk = _clusters(40, seed=4)
    from sklearn.metrics import roc_auc_score

    known = np.r_[np.ones(len(yk)), np.zeros(80)]
    both = DescriptorBatch(np.vstack([Xk.features, Xu.features]), [2] * (len(yk) + 80), (2, 2))
    learned = lib.known_score(both)
    # (measured: AUROC 0.77, 40 % of the unseen ones rejected at 10 % false rejects)
    assert roc_auc_score(known, learned) > 0.7
    pred = lib.predict(both)
    np.testing.assert_array_equal(pred == "unknown", learned < lib.auto_known_threshold_)
    assert np.mean(pred[len(yk) :] == "unknown") > 0.3
    assert np.mean(pred[: len(yk)] == "unknown") < 0.15
    why = lib.explain(both)
    i = int(np.flatnonzero(pred == "unknown")[0])
    assert "known-object score" in why[i][0]["reason"]
    assert why[i][0]["known_score"] == pytest.approx(learned[i])
    # the probabilities do not change; "probability" on the same library is the old rule
    lib.set_params(unknown_score="probability")
    np.testing.assert_array_equal(lib.known_score(both), lib.predict_confidence(both))
    np.testing.assert_array_equal(
        lib.predict(both) == "unknown", lib.predict_confidence(both) < lib.auto_threshold_
    )
    plain = ObjectUnityLibrary(
        LogisticRegression(), slice_components=None, size_check=None, refit=False
    )
    plain.fit(X, y, groups=groups)
    np.testing.assert_allclose(plain.predict_proba(both), lib.predict_proba(both))
    assert plain.known_score_ is None
    # a library that could not learn it uses the combined probability
    plain.set_params(unknown_score="learned")
    np.testing.assert_array_equal(plain.known_score(both), plain.predict_confidence(both))
    two, y2 = _boxes(60)
    few = ObjectUnityLibrary(LogisticRegression(), slice_components=None, unknown_score="learned")
    assert few.fit(two, y2).known_score_ is None


def test_a_library_with_a_learned_score_round_trips_through_a_library_file(tmp_path):
    from sklearn.pipeline import make_pipeline

    from skslice.training import load_library, save_library

    X, y = _clusters(40)
    lib = ObjectUnityLibrary(
        LogisticRegression(),
        slice_components=None,
        size_check=None,
        unknown_score="learned",
        known_score_inputs=["log_probability", "margin", "log_distance_answer"],
    ).fit(X, y, groups=np.arange(y.size), view_kinds=np.arange(y.size) % 2)
    assert set(lib.auto_thresholds_) == {"0 whole", "1 whole"}
    path = save_library(make_pipeline(lib), tmp_path / "lib.skops")
    back = load_library(path).pipeline[-1]  # no trusted=True needed
    np.testing.assert_array_equal(back.known_score(X), lib.known_score(X))
    assert back.auto_known_threshold_ == lib.auto_known_threshold_
    assert back.auto_thresholds_ == lib.auto_thresholds_
    np.testing.assert_array_equal(back.novelty_.features_, lib.novelty_.features_)
    np.testing.assert_array_equal(back.novelty_.scales_, lib.novelty_.scales_)
    back.set_params(unknown_score="distance")
    lib.set_params(unknown_score="distance")
    np.testing.assert_array_equal(back.known_score(X), lib.known_score(X))
    np.testing.assert_array_equal(
        pickle.loads(pickle.dumps(lib)).known_score(X), lib.known_score(X)
    )


def _box_views(extent_quantile, strays=0.0, seed=0):
    """Return the face areas of rendered views of a 12 x 8 x 3 cm box, normalised.

    ``strays``: that share of each view's points moved 3-10 cm along the
    viewing ray (a neighbour's rim labelled as the object).
    """
    import open3d as o3d

    from skslice import ObjectCloud, ViewNormalizer, render_view, viewpoint_grid

    mesh = o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.03)
    rng = np.random.default_rng(seed)
    clouds = []
    for az, el in viewpoint_grid(60, 40, offset=(seed * 15, seed * 10)):
        c = render_view(mesh, az, el)
        pts = np.array(c.points)
        moved = rng.random(len(pts)) < strays
        ray = pts[moved] - c.camera
        ray /= np.linalg.norm(ray, axis=1, keepdims=True)
        pts[moved] += ray * rng.uniform(0.03, 0.1, (moved.sum(), 1))
        clouds.append(ObjectCloud(pts, camera=c.camera))
    out = ViewNormalizer(extent_quantile=extent_quantile).transform(clouds)
    return np.stack([o.face_areas for o in out])


@pytest.mark.parametrize("q", [0.0, 0.02])
def test_the_quantile_box_keeps_the_size_of_views_with_stray_points(q):
    # trained on clean renders; tested on other viewpoints with 1 % of the points
    # thrown behind the object: the extreme box's thin side grows from about 3 cm
    # to several, and the size check drops the true class; the quantile box does not
    train = _box_views(q)
    model = SizeModel(0.2).fit(train, [False] * len(train), ["box"] * len(train), ["box"])
    test = _box_views(q, seed=1)
    clean = model.pvalues(test, [False] * len(test))[:, 0]
    stray = _box_views(q, strays=0.01, seed=1)
    p = model.pvalues(stray, [False] * len(stray))[:, 0]
    assert (clean >= 0.01).all()
    if q == 0.0:
        assert np.mean(p < 0.01) > 0.7  # 20 of 24
        assert np.median(sorted_extents(stray)[:, 2]) > 0.05
    else:
        assert (p >= 0.01).all()
        np.testing.assert_allclose(np.median(sorted_extents(stray)[:, 2]), 0.03, rtol=0.25)


def _areas(ext):
    ext = np.asarray(ext, dtype=float)
    return np.column_stack([ext[:, 1] * ext[:, 2], ext[:, 0] * ext[:, 2], ext[:, 0] * ext[:, 1]])


def test_joint_size_check_refuses_a_box_between_two_typical_ones():
    # one class of two shapes: long and thin (20 x 5 x 4 cm), short and thick (10 x 9 x 8 cm)
    rng = np.random.default_rng(0)
    shapes = np.repeat([[0.20, 0.05, 0.04], [0.10, 0.09, 0.08]], 60, axis=0)
    ext = shapes * np.exp(rng.normal(scale=0.03, size=shapes.shape))
    sm = SizeModel(0.1).fit(_areas(ext), [False] * 120, ["a"] * 120, ["a"])
    # long and thick: every extent is one the class has, the three together are not
    query = _areas([[0.20, 0.09, 0.08], [0.20, 0.05, 0.04], [0.10, 0.09, 0.08]])
    per_dimension = sm.pvalues(query, [False] * 3)[:, 0]
    joint = sm.joint_pvalues(query, [False] * 3)[:, 0]
    assert per_dimension[0] > 0.3
    assert joint[0] < 0.01
    assert (joint[1:] > 0.2).all()
    # the p-value is the share of the class's views of lower leave-one-out density
    V = np.unique(np.log(sorted_extents(_areas(ext))), axis=0)
    K = np.exp(-((V[:, None] - V[None]) ** 2).sum(axis=2) / (2 * 0.1**2))
    np.fill_diagonal(K, 0.0)
    loo = K.sum(axis=1) / (len(V) - 1)
    q = np.log(sorted_extents(query[1:2]))
    dens = np.exp(-((q - V) ** 2).sum(axis=1) / (2 * 0.1**2)).mean()
    assert joint[1] == pytest.approx(np.mean(loo <= dens))
    # an occluded box is an upper bound, as in pvalues; a model saved before the check still works
    occluded = [True, False, False]
    np.testing.assert_array_equal(
        sm.joint_pvalues(query, occluded)[0], sm.pvalues(query[:1], [True])[0]
    )
    del sm.joint_reference_
    np.testing.assert_allclose(sm.joint_pvalues(query, [False] * 3)[:, 0], joint)


def test_slice_votes_are_those_of_every_slice_count_model():
    from skslice._open_set import FEATURES

    X, y = _clusters()
    inputs = ["log_probability", "log_vote_mean", "log_vote_min", "vote_share"]
    lib = ObjectUnityLibrary(
        LogisticRegression(),
        slice_components=None,
        size_check=None,
        unknown_score="learned",
        known_score_inputs=inputs,
    ).fit(X, y, groups=np.arange(y.size))
    assert [FEATURES[j] for j in lib.known_score_.columns_] == inputs
    Xt, _ = _clusters(10, seed=5)
    Xt = DescriptorBatch(
        Xt.features, [2] * 30 + [1] * 30, (2, 2), occluded=[False] * 30 + [True] * 30
    )
    batch, features, width = lib._consult(Xt)
    d = lib._answer(batch, features, width)
    F = lib._answer_features(batch, features, width, d)
    top = d["top"]
    probs = []
    for k in (1, 2):
        P = lib.estimators_[("all", k)].predict_proba(d["features"][:, : k * width])
        probs.append(_temper(P, lib.temperature_))
    P = np.column_stack([q[np.arange(len(top)), top] for q in probs])
    hits = np.column_stack([q.argmax(axis=1) == top for q in probs])
    whole = np.arange(60) < 30  # whole views: both slice counts; occluded ones observe one
    mean = np.where(whole, P.mean(axis=1), P[:, 0])
    share = np.where(whole, hits.mean(axis=1), hits[:, 0])
    low = np.where(whole, P.min(axis=1), P[:, 0])
    np.testing.assert_allclose(
        F[:, FEATURES.index("log_vote_mean")], np.log(np.maximum(mean, 1e-3))
    )
    np.testing.assert_allclose(F[:, FEATURES.index("log_vote_min")], np.log(np.maximum(low, 1e-3)))
    np.testing.assert_allclose(F[:, FEATURES.index("vote_share")], share)
