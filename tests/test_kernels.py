"""The compiled kernels give the numpy reference's results, bit for bit.

Every descriptor stage has a numpy implementation (the reference, used
without numba or with ``SKSLICE_COMPILED=0``) and compiled loops for its point
passes; a record or a feature made by one path must equal the other's to the
bit, for clouds of every size, mirrored, occluded, scaled, rotated by any
``alpha``, with either bounding box and either empty-slice rule.
"""

from __future__ import annotations

import numpy as np
import pytest
from _ycb import partial_view, sample_mesh, ycb_meshes
from test_batch_invariance import _clouds

from skslice import (
    ObjectCloud,
    PersistenceImager,
    SlicePersistence,
    Slicer,
    ViewNormalizer,
    _kernels,
    _normalize,
    exact_diagrams,
)

pytestmark = pytest.mark.skipif(not _kernels.enabled(), reason="numba is not installed")


def _ycb_views(n: int = 6) -> list[ObjectCloud]:
    meshes = ycb_meshes()
    out = []
    for i in range(min(n, len(meshes))):
        pts, nrm = sample_mesh(meshes[i], 6000, i)
        view, cam = partial_view(pts, nrm, np.random.default_rng(i))
        out.append(ObjectCloud(view, camera=cam, mirror=i % 4))
    return out


CLOUDS = _clouds(30, seed=11) + _ycb_views() + [ObjectCloud(np.ones((1, 3)))]


def _both(monkeypatch, func):
    """``func()`` on the numpy path and on the compiled path."""
    monkeypatch.setenv("SKSLICE_COMPILED", "0")
    ref = func()
    monkeypatch.setenv("SKSLICE_COMPILED", "1")
    return ref, func()


@pytest.mark.parametrize(
    "params",
    [{}, {"scale": 2.5, "alpha": 30.0}, {"alpha": -120.0, "occlusion_end": 0.4}],
)
def test_normalised_records_equal_the_numpy_path(monkeypatch, params):
    assert _normalize._compiled()
    ref, got = _both(monkeypatch, lambda: ViewNormalizer(**params).transform(CLOUDS))
    for a, b in zip(ref, got):
        for name in ("points", "transform", "camera", "box_extent"):
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
        assert a.viewed_face == b.viewed_face


def test_minimal_box_equals_the_numpy_path(monkeypatch):
    clouds = CLOUDS[::3]
    ref, got = _both(monkeypatch, lambda: ViewNormalizer(bounding_box="minimal").transform(clouds))
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(b.points, a.points)
        np.testing.assert_array_equal(b.transform, a.transform)


@pytest.mark.parametrize("empty", ["keep", "drop"])
def test_slices_and_diagrams_equal_the_numpy_path(monkeypatch, empty):
    norm = ViewNormalizer().transform(CLOUDS)

    def run():
        sliced = Slicer(thickness=0.013, empty=empty).transform(norm)
        return sliced, SlicePersistence(column_width=0.007).transform(sliced)

    (ref_s, ref_d), (got_s, got_d) = _both(monkeypatch, run)
    for a, b, da, db in zip(ref_s, got_s, ref_d, got_d):
        assert len(a.slices) == len(b.slices) == len(da.diagrams) == len(db.diagrams)
        for sa, sb in zip(a.slices, b.slices):
            np.testing.assert_array_equal(sb, sa)
        for xa, xb in zip(da.diagrams, db.diagrams):
            np.testing.assert_array_equal(xb, xa)


def test_features_equal_the_numpy_path(monkeypatch):
    def run():
        x = CLOUDS
        for step in (ViewNormalizer(scale=1.5), Slicer(), SlicePersistence(), PersistenceImager()):
            x = step.fit(x).transform(x)
        return np.asarray(x)

    ref, got = _both(monkeypatch, run)
    np.testing.assert_array_equal(got, ref)


def test_sparse_columns_fall_back_to_the_numpy_grouping(monkeypatch):
    far = np.array([[0.0, 0.0], [0.0, 0.1], [1e9, 0.0], [1e9, 0.3]])
    ref, got = _both(monkeypatch, lambda: exact_diagrams([[far]], 0.01))
    np.testing.assert_array_equal(got[0][0], ref[0][0])
    assert got[0][0].shape == (2, 2)


def test_projection_formula_matches_numpy():
    """The formula the kernels use reproduces numpy's 3x3 by 3xn product here."""
    mode = _kernels.projection_mode()
    if mode is None:
        pytest.skip("this BLAS rounds neither way: the numpy path is used")
    rng = np.random.default_rng(5)
    A, P = rng.normal(size=(3, 3)), rng.normal(size=(3, 777))
    np.testing.assert_array_equal(_kernels._project_columns(A, P, mode), A @ P)


def test_other_float_types_take_the_numpy_path(monkeypatch):
    rng = np.random.default_rng(2)
    s = np.column_stack([rng.uniform(0, 0.1, 50), rng.uniform(0, 0.1, 50)]).astype(np.float32)
    ref, got = _both(monkeypatch, lambda: exact_diagrams([[s]], 0.01))
    np.testing.assert_array_equal(got[0][0], ref[0][0])
    assert got[0][0].dtype == ref[0][0].dtype


@pytest.mark.parametrize("weight", ["linear", "constant", lambda b, p: p - 0.02])
def test_images_equal_the_numpy_path(monkeypatch, weight):
    rng = np.random.default_rng(8)
    clouds = []
    for _ in range(12):
        dgms = []
        for _ in range(int(rng.integers(1, 6))):
            b = rng.uniform(0.0, 0.32, int(rng.integers(0, 40)))
            dgms.append(np.column_stack([b, b + rng.uniform(0.0, 0.35, b.size)]))
        clouds.append(dgms)
    imager = PersistenceImager(weight=weight).fit(clouds)
    ref, got = _both(monkeypatch, lambda: np.asarray(imager.transform(clouds)))
    np.testing.assert_array_equal(got, ref)
    # pixel masses are never subnormal numbers: neither are the pixels
    tiny = (got != 0.0) & (np.abs(got) < np.finfo(np.float64).tiny)
    assert not tiny.any()
    assert (got != 0.0).mean() > 0.3
