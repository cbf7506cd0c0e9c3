"""scikit-learn conventions for the four record transformers."""

from __future__ import annotations

import io
import pickle

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils import estimator_checks as ec
from sklearn.utils import get_tags
from sklearn.utils._param_validation import InvalidParameterError
from sklearn.utils.validation import check_is_fitted

from skslice import (
    ObjectCloud,
    ObjectUnityLibrary,
    PersistenceImager,
    SlicePersistence,
    Slicer,
    ViewNormalizer,
)

ESTIMATORS = [ViewNormalizer, Slicer, SlicePersistence, PersistenceImager]

# The checks of sklearn.utils.estimator_checks that need no (2-D array) data.
DATA_FREE_CHECKS = [
    ec.check_estimator_cloneable,
    ec.check_estimator_repr,
    ec.check_no_attributes_set_in_init,
    ec.check_get_params_invariance,
    ec.check_set_params,
    ec.check_parameters_default_constructible,
    ec.check_do_not_raise_errors_in_init_or_set_params,
    ec.check_valid_tag_types,
    ec.check_estimator_tags_renamed,
    ec.check_mixin_order,
]


@pytest.mark.parametrize("check", DATA_FREE_CHECKS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("cls", ESTIMATORS, ids=lambda c: c.__name__)
def test_sklearn_data_free_checks(cls, check):
    check(cls.__name__, cls())


def _clouds(n=6, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        pts = rng.normal(size=(400, 3)) * [0.08, 0.04, 0.015] + [0, 0, 1]
        out.append(ObjectCloud(pts, boundary=pts[:, 0] > 0.1 if i % 2 else None))
    return out


def _stage_inputs():
    clouds = _clouds()
    norm = ViewNormalizer().transform(clouds)
    sliced = Slicer().transform(norm)
    dgms = SlicePersistence().transform(sliced)
    return {
        ViewNormalizer: clouds,
        Slicer: norm,
        SlicePersistence: sliced,
        PersistenceImager: dgms,
    }


INPUTS = _stage_inputs()


def _same_output(a, b):
    if isinstance(a, list):
        assert len(a) == len(b)
        for ra, rb in zip(a, b):
            for field in ("points", "camera", "transform", "box_extent"):
                assert np.array_equal(getattr(ra, field), getattr(rb, field))
            assert ra.viewed_face == rb.viewed_face
            assert ra.occluded == rb.occluded
            for field in ("slices", "diagrams"):
                fa, fb = getattr(ra, field), getattr(rb, field)
                assert (fa is None) == (fb is None)
                if fa is not None:
                    assert len(fa) == len(fb)
                    assert all(np.array_equal(x, y) for x, y in zip(fa, fb))
    else:
        assert np.array_equal(np.asarray(a), np.asarray(b))
        assert np.array_equal(a.n_observed_slices, b.n_observed_slices)


@pytest.mark.parametrize("cls", ESTIMATORS, ids=lambda c: c.__name__)
def test_tags_declare_non_array_input(cls):
    tags = get_tags(cls())
    assert tags.input_tags.two_d_array is False
    assert tags.requires_fit is (cls is PersistenceImager)


@pytest.mark.parametrize("cls", ESTIMATORS, ids=lambda c: c.__name__)
def test_clone_and_params(cls):
    est = cls(n_jobs=2)
    c = clone(est)
    assert c is not est
    assert c.get_params() == est.get_params()
    assert c.set_params(n_jobs=None) is c
    assert c.n_jobs is None
    assert est.n_jobs == 2
    with pytest.raises(ValueError, match="Invalid parameter"):
        est.set_params(not_a_parameter=1)


@pytest.mark.parametrize("cls", ESTIMATORS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("how", ["pickle", "joblib"])
def test_round_trip_of_fitted_estimator(cls, how):
    X = INPUTS[cls]
    est = cls().fit(X)
    before = est.transform(X)
    if how == "pickle":
        est2 = pickle.loads(pickle.dumps(est))
    else:
        buf = io.BytesIO()
        joblib.dump(est, buf)
        buf.seek(0)
        est2 = joblib.load(buf)
    assert est2.get_params() == est.get_params()
    _same_output(before, est2.transform(X))
    # the records themselves round-trip too
    out2 = pickle.loads(pickle.dumps(before))
    _same_output(before, out2)


BAD_PARAMS = {
    ViewNormalizer: [
        {"alpha": 400.0},
        {"alpha": "45"},
        {"bounding_box": "obb"},
        {"scale": 0.0},
        {"scale": -1.0},
        {"occlusion_end": 0.0},
        {"occlusion_end": 0.7},
        {"n_jobs": 1.5},
    ],
    Slicer: [{"thickness": 0.0}, {"thickness": -0.01}, {"thickness": "a"}, {"empty": "x"}],
    SlicePersistence: [{"column_width": 0}, {"method": "ripser"}, {"n_jobs": "2"}],
    PersistenceImager: [
        {"pixel_size": 0.0},
        {"bandwidth": -1.0},
        {"weight": "quadratic"},
        {"n_slices": 0},
        {"n_slices": 2.5},
        {"pad_value": "one"},
        {"birth_range": 0.3},
    ],
}


@pytest.mark.parametrize(
    ("cls", "params"),
    [(cls, p) for cls, ps in BAD_PARAMS.items() for p in ps],
    ids=lambda v: v.__name__ if isinstance(v, type) else repr(v),
)
def test_bad_parameters_raise_at_fit(cls, params):
    est = cls(**params)  # no validation in __init__
    X = INPUTS[cls]
    with pytest.raises(InvalidParameterError, match=next(iter(params))):
        est.fit(X)
    if cls is not PersistenceImager:  # stateless: transform validates too
        with pytest.raises(InvalidParameterError):
            est.transform(X)


def test_persistence_imager_must_be_fitted():
    imager = PersistenceImager()
    with pytest.raises(NotFittedError):
        check_is_fitted(imager)
    with pytest.raises(NotFittedError):
        imager.transform(INPUTS[PersistenceImager])
    imager.fit(INPUTS[PersistenceImager])
    check_is_fitted(imager)
    assert imager.n_slices_ == max(r.n_slices for r in INPUTS[PersistenceImager])
    assert imager.image_shape_ == (30, 30)
    # fit_transform == fit then transform
    _same_output(
        PersistenceImager().fit_transform(INPUTS[PersistenceImager]),
        imager.transform(INPUTS[PersistenceImager]),
    )


@pytest.mark.parametrize("cls", ESTIMATORS[:3], ids=lambda c: c.__name__)
def test_stateless_transformers_need_no_fit(cls):
    X = INPUTS[cls]
    _same_output(cls().transform(X), cls().fit_transform(X))


@pytest.mark.parametrize("cls", ESTIMATORS, ids=lambda c: c.__name__)
def test_n_jobs_gives_identical_results(cls):
    # enough clouds for chunked_map to split the batch across two workers
    X = INPUTS[cls] * 8
    ref = cls().fit(X).transform(X)
    par = cls(n_jobs=2).fit(X).transform(X)
    _same_output(ref, par)


@pytest.mark.parametrize("cls", [*ESTIMATORS, ObjectUnityLibrary], ids=lambda c: c.__name__)
def test_n_jobs_accepts_numpy_integers(cls):
    cls(n_jobs=np.int64(2))._validate_params()
    with pytest.raises(InvalidParameterError, match="n_jobs"):
        cls(n_jobs=2.5)._validate_params()


def test_gudhi_method_in_parallel_matches_exact():
    X = INPUTS[SlicePersistence] * 6
    ex = SlicePersistence().transform(X)
    gd = SlicePersistence(method="gudhi", n_jobs=2).transform(X)
    _same_output(ex, gd)


def test_pipeline_of_the_four():
    from sklearn.pipeline import make_pipeline

    pipe = make_pipeline(ViewNormalizer(), Slicer(), SlicePersistence(), PersistenceImager())
    X = _clouds()
    batch = pipe.fit(X).transform(X)
    assert np.asarray(batch).shape == (6, batch.n_slices * 900)
    _same_output(batch, PersistenceImager().fit_transform(INPUTS[PersistenceImager]))
    assert clone(pipe).get_params()["persistenceimager__pad_value"] == 1.0
