"""Training in chunks: the same pipeline as ``fit``, in memory that does not grow with views."""

from __future__ import annotations

import tracemalloc

import joblib
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sklearn.linear_model import LogisticRegression
from sklearn.utils._param_validation import InvalidParameterError

from skslice import (
    ObjectCloud,
    PersistenceImager,
    _base,
    _descriptor,
    fit_in_chunks,
    slicing_pipeline,
)
from skslice._descriptor import DeferredDescriptorBatch
from skslice.datasets import load_meshes, make_training_views, occlude_views

OBJECTS = ["004_sugar_box", "005_tomato_soup_can", "025_mug"]


@pytest.fixture(scope="module")
def views():
    X, y = make_training_views(
        load_meshes(OBJECTS), azimuth_step=60, elevation_step=40, random_state=0, progress=False
    )
    X = X + occlude_views(X, random_state=1)
    return X, np.concatenate([y, y])


@pytest.fixture(scope="module")
def reference(views):
    X, y = views
    return slicing_pipeline().fit(X, y)


def _same_fit(a, b, X):
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    la, lb = a.named_steps["library"], b.named_steps["library"]
    assert a.named_steps["image"].n_slices_ == b.named_steps["image"].n_slices_
    np.testing.assert_array_equal(la.slice_pca_.components_, lb.slice_pca_.components_)


@pytest.mark.parametrize("chunk_size", [1, 7, 10_000])
def test_equals_fit(views, reference, chunk_size):
    X, y = views
    got = fit_in_chunks(slicing_pipeline(), iter(X), y, chunk_size=chunk_size)
    _same_fit(got, reference, X[::5])


def test_equals_fit_on_workers(views, reference):
    X, y = views
    ref = reference
    with joblib.parallel_config(backend="threading"):
        got = fit_in_chunks(slicing_pipeline(), X, y, n_jobs=2, chunk_size=16)
    _same_fit(got, ref, X[::5])


def count_fits(monkeypatch) -> list:
    """Record the diagram steps' ``fit`` calls (every one is RecordTransformer.fit)."""
    calls, fit = [], _base.RecordTransformer.fit

    def counted(self, X, y=None):
        calls.append(self)
        return fit(self, X, y)

    monkeypatch.setattr(_base.RecordTransformer, "fit", counted)
    return calls


def test_the_diagram_steps_are_fitted_once_as_by_fit(views, reference, monkeypatch):
    X, y = views
    calls = count_fits(monkeypatch)
    got = fit_in_chunks(slicing_pipeline(), X, y, chunk_size=64)
    steps = [step for _, step in got.steps[:3]]
    assert [id(c) for c in calls] == [id(s) for s in steps]  # each once, none other
    for step, ref in zip(steps, [step for _, step in reference.steps[:3]]):
        assert vars(step) == vars(ref)


def test_a_bad_diagram_parameter_fails_before_any_view_is_read(views):
    def unread():
        raise AssertionError("a view was read")
        yield

    with pytest.raises(InvalidParameterError, match="thickness"):
        fit_in_chunks(slicing_pipeline(slice__thickness=-1.0), unread(), views[1])


def test_deferred_batch_is_the_dense_batch(views):
    X, _ = views
    dgms = slicing_pipeline()[:3].fit_transform(X[:40])
    imager = PersistenceImager().fit(dgms)
    dense, lazy = imager.transform(dgms), imager.transform_deferred(dgms)
    assert isinstance(lazy, DeferredDescriptorBatch)
    assert lazy.shape == dense.shape
    chunks = list(lazy.row_chunks(size=7))
    assert [a for a, _, _ in chunks] == list(range(0, 40, 7))
    np.testing.assert_array_equal(np.vstack([r for _, _, r in chunks]), np.asarray(dense))
    cells = np.array([0, 5, 17, 3 * lazy.n_slices + 1, 39 * lazy.n_slices])
    np.testing.assert_array_equal(lazy.slice_images(cells), dense.slice_images(cells))
    np.testing.assert_array_equal(np.asarray(lazy[[3, 1]]), np.asarray(dense)[[3, 1]])
    for name in ("n_observed_slices", "face_areas", "viewed_face"):
        np.testing.assert_array_equal(getattr(lazy, name), getattr(dense, name))
    assert list(lazy.view_sets) == list(dense.view_sets)
    np.testing.assert_array_equal(np.asarray(lazy), np.asarray(dense))


def _synthetic_views(n: int, seed: int = 0):
    """``n`` views of two skewed boxes (3,000 points each), made one at a time."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        size = np.array([0.12, 0.06, 0.03]) if i % 2 else np.array([0.08, 0.08, 0.05])
        local = rng.gamma(2.0, 1.0, size=(3000, 3)) * size / 4
        R = Rotation.random(random_state=seed + i).as_matrix()
        yield ObjectCloud(local @ R.T + [0.0, 0.0, 1.0])


def _peak_bytes(func) -> int:
    tracemalloc.start()
    try:
        func()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_does_not_grow_with_the_views_beyond_their_descriptors(monkeypatch):
    monkeypatch.setattr(_descriptor, "ROW_CHUNK", 32)  # images made 32 views at a time

    def pipe():
        return slicing_pipeline(
            library__estimator=LogisticRegression(max_iter=500), library__max_pca_samples=100
        )

    def train(n):
        y = np.arange(n) % 2
        return fit_in_chunks(pipe(), _synthetic_views(n), y, chunk_size=32)

    n = 100
    fitted = train(n)
    k = fitted.named_steps["image"].n_slices_
    descriptor = k * 900 * 8  # bytes of one view's images
    cloud = 3000 * 3 * 8
    growth = (_peak_bytes(lambda: train(3 * n)) - _peak_bytes(lambda: train(n))) / (2 * n)
    # what a view adds: its diagrams and reduced features, not its images or its cloud
    assert growth < 0.25 * descriptor, (growth, descriptor)
    assert growth < 0.1 * cloud
    # the plain fit holds every cloud, its copies and its images
    views = list(_synthetic_views(n))
    dense = _peak_bytes(lambda: pipe().fit(views, np.arange(n) % 2))
    assert dense > n * (descriptor + cloud)


def test_bad_arguments(views):
    X, y = views
    with pytest.raises(ValueError, match="chunk_size must be a positive integer"):
        fit_in_chunks(slicing_pipeline(), X, y, chunk_size=0)
    with pytest.raises(ValueError, match="needs a slicing_pipeline"):
        fit_in_chunks(slicing_pipeline()[:-1], X, y)
    with pytest.raises(ValueError, match="X is empty"):
        fit_in_chunks(slicing_pipeline(), iter([]), [])
