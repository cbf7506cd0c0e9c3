"""Bad input gets a clear error naming the problem; odd but meaningful input a finite result."""

from __future__ import annotations

import numpy as np
import pytest

from skslice import ObjectCloud, PersistenceImager, SlicePersistence, Slicer, ViewNormalizer

GOOD_POINTS = np.array([[0.0, 0.0, 1.0], [0.05, 0.01, 1.02], [0.1, 0.03, 1.0], [0.02, 0.08, 1.1]])
GOOD_SLICE = np.array([[0.0, 0.0], [0.001, 0.02]])
GOOD_DGM = np.array([[0.01, 0.03]])

POINT_STAGES = [ViewNormalizer, Slicer]
ALL_STAGES = [ViewNormalizer, Slicer, SlicePersistence, PersistenceImager]


def _run(est, X):
    return est.fit(X).transform(X)


# -- every stage ----------------------------------------------------------------
@pytest.mark.parametrize("cls", ALL_STAGES)
def test_empty_batch(cls):
    with pytest.raises(ValueError, match="X is empty"):
        _run(cls(), [])


@pytest.mark.parametrize("cls", ALL_STAGES)
def test_none(cls):
    with pytest.raises(TypeError, match="None"):
        _run(cls(), None)


@pytest.mark.parametrize("cls", ALL_STAGES)
@pytest.mark.parametrize(
    "X", ["abc", b"abc", {"a": 1}, 3.0], ids=["str", "bytes", "dict", "float"]
)
def test_not_a_list(cls, X):
    with pytest.raises(TypeError, match="X must be a list"):
        _run(cls(), X)


@pytest.mark.parametrize("cls", ALL_STAGES)
def test_single_point_array_instead_of_list(cls):
    with pytest.raises(TypeError, match=r"one \(n, 3\) array"):
        _run(cls(), np.zeros((5, 3)))


@pytest.mark.parametrize("cls", [SlicePersistence, PersistenceImager])
def test_single_two_column_array_instead_of_list(cls):
    with pytest.raises(TypeError, match=r"\(m, 2\) arrays"):
        _run(cls(), np.zeros((5, 2)))


@pytest.mark.parametrize("cls", ALL_STAGES)
@pytest.mark.parametrize(
    "item", [None, "abc", np.array(["a", "b", "c"]), np.array([object()] * 3)]
)
def test_non_numeric_items(cls, item):
    X = [item] if cls in POINT_STAGES else [[item]]
    with pytest.raises(TypeError, match=r"X\[0\]"):
        _run(cls(), X)


@pytest.mark.parametrize("cls", ALL_STAGES)
def test_ragged_item(cls):
    ragged = [[0.0, 0.0, 1.0], [0.0, 1.0]]
    X = [ragged] if cls in POINT_STAGES else [[ragged]]
    with pytest.raises(ValueError, match=r"X\[0\]"):
        _run(cls(), X)


# -- clouds -----------------------------------------------------------------------
@pytest.mark.parametrize("cls", POINT_STAGES)
@pytest.mark.parametrize(
    ("pts", "match"),
    [
        (np.empty((0, 3)), "empty"),
        (np.zeros((4, 2)), r"shape \(n_points, 3\)"),
        (np.zeros(3), r"shape \(n_points, 3\)"),
        (np.zeros((2, 3, 1)), r"shape \(n_points, 3\)"),
        (np.array([[0.0, np.nan, 1.0], [0, 0, 1]]), "NaN or infinity in 1 of 2"),
        (np.array([[0.0, np.inf, 1.0], [0, 0, 1]]), "NaN or infinity"),
    ],
    ids=["empty", "2cols", "1d", "3d", "nan", "inf"],
)
def test_bad_clouds(cls, pts, match):
    with pytest.raises(ValueError, match=r"X\[1\].*" + match):
        _run(cls(), [GOOD_POINTS, pts])


@pytest.mark.parametrize("cls", POINT_STAGES)
def test_complex_points(cls):
    with pytest.raises(TypeError, match="real numbers"):
        _run(cls(), [GOOD_POINTS.astype(complex)])


def test_bad_record_fields():
    with pytest.raises(ValueError, match="camera"):
        ObjectCloud(GOOD_POINTS, camera=[0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="boundary"):
        ObjectCloud(GOOD_POINTS, boundary=[True])
    with pytest.raises(ValueError, match="mirror"):
        ObjectCloud(GOOD_POINTS, mirror=4)


def test_too_many_slices_raises():
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="more than 10000"):
        Slicer(thickness=1e-5).fit_transform([pts])
    # a cloud given in millimetres by mistake
    with pytest.raises(ValueError, match="in metres"):
        Slicer().fit_transform([GOOD_POINTS * 1e6])


# -- slices -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("s", "exc", "match"),
    [
        (np.array([[-0.01, 0.0], [0.0, 0.1]]), ValueError, "negative x"),
        (np.array([[0.01, np.nan]]), ValueError, "NaN or infinity"),
        (np.array([[np.inf, 0.0]]), ValueError, "NaN or infinity"),
        (np.zeros((3, 3)), ValueError, r"shape \(m, 2\)"),
        (np.zeros(4), ValueError, r"shape \(m, 2\)"),
    ],
    ids=["negative_x", "nan", "inf", "3cols", "1d"],
)
@pytest.mark.parametrize("method", ["exact", "gudhi"])
def test_bad_slices(s, exc, match, method):
    with pytest.raises(exc, match=r"X\[0\]\[1\].*" + match):
        SlicePersistence(method=method).fit_transform([[GOOD_SLICE, s]])


def test_cloud_without_slices():
    with pytest.raises(ValueError, match="run a Slicer first"):
        SlicePersistence().fit_transform([ObjectCloud(GOOD_POINTS)])
    with pytest.raises(ValueError, match=r"X\[0\] has no slices"):
        SlicePersistence().fit_transform([[]])
    with pytest.raises(TypeError, match="slice it first"):
        SlicePersistence().fit_transform([GOOD_POINTS])


# -- diagrams ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("d", "match"),
    [
        (np.array([[0.0, np.inf]]), "essential class"),
        (np.array([[np.nan, 0.1]]), "NaN or infinity"),
        (np.array([[0.1, 0.05]]), "death < birth"),
        (np.zeros((2, 3)), r"shape \(m, 2\)"),
    ],
    ids=["essential", "nan", "death_lt_birth", "3cols"],
)
def test_bad_diagrams(d, match):
    with pytest.raises(ValueError, match=r"X\[0\]\[1\].*" + match):
        PersistenceImager().fit([[GOOD_DGM, d]])
    imager = PersistenceImager().fit([[GOOD_DGM]])
    with pytest.raises(ValueError, match=r"X\[0\]\[1\].*" + match):
        imager.transform([[GOOD_DGM, d]])


def test_records_without_diagrams():
    with pytest.raises(ValueError, match="run SlicePersistence"):
        PersistenceImager().fit([ObjectCloud(GOOD_POINTS)])
    sliced = Slicer().fit_transform([GOOD_POINTS])
    with pytest.raises(ValueError, match="run SlicePersistence"):
        PersistenceImager().fit(sliced)
    with pytest.raises(ValueError, match=r"X\[0\] has no diagrams"):
        PersistenceImager().fit([[]])


def test_bad_image_grid():
    with pytest.raises(ValueError, match="birth_range"):
        PersistenceImager(birth_range=(0.3, 0.0)).fit([[GOOD_DGM]])
    with pytest.raises(ValueError, match="persistence_range"):
        PersistenceImager(persistence_range=(0.0, np.inf)).fit([[GOOD_DGM]])
    with pytest.raises(ValueError, match="more than 4096"):
        PersistenceImager(pixel_size=1e-6).fit([[GOOD_DGM]])


# -- meaningful odd input: finite results -----------------------------------------
def _descriptor(clouds):
    norm = ViewNormalizer().fit_transform(clouds)
    dgms = SlicePersistence().fit_transform(Slicer().fit_transform(norm))
    batch = PersistenceImager(n_slices=8).fit(dgms).transform(dgms)
    return norm, dgms, np.asarray(batch), batch


@pytest.mark.parametrize("bounding_box", ["pca", "minimal"])
def test_odd_but_meaningful_clouds_give_finite_descriptors(bounding_box):
    rng = np.random.default_rng(0)
    t = np.linspace(0, 0.2, 40)
    clouds = [
        np.array([[0.1, 0.2, 0.9]]),  # a single point
        np.array([[0.1, 0.2, 0.9]] * 5),  # one point repeated
        np.column_stack([rng.uniform(0, 0.2, 300), rng.uniform(0, 0.1, 300), np.ones(300)]),
        np.column_stack([t, 2 * t, 1 + 0.5 * t]),  # collinear
        np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]]),  # two points
    ]
    norm = ViewNormalizer(bounding_box=bounding_box).fit_transform(clouds)
    dgms = SlicePersistence().fit_transform(Slicer().fit_transform(norm))
    batch = PersistenceImager(n_slices=8).fit(dgms).transform(dgms)
    X = np.asarray(batch)
    assert X.shape == (5, 8 * 900)
    assert np.isfinite(X).all()
    for c in norm:
        assert np.isfinite(c.points).all()
        assert np.isfinite(c.transform).all()
        assert np.isfinite(c.camera).all()
        assert c.viewed_face in (0, 1, 2)
    assert batch.n_observed_slices[0] == 1  # a single point: one slice, empty diagram
    assert dgms[0].diagrams[0].shape == (0, 2)
    # the flat plate has persistence in its single slice
    assert dgms[2].n_slices == 1 or dgms[2].diagrams[0].shape[0] > 0


def test_huge_cloud():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(300_000, 3)) * [0.08, 0.04, 0.02] + [0, 0, 1]
    norm, dgms, X, _batch = _descriptor([pts])
    assert np.isfinite(X).all()
    assert X.max() > 0
    assert norm[0].n_points == 300_000
    assert sum(d.shape[0] for d in dgms[0].diagrams) > 10


def test_points_far_from_the_origin():
    rng = np.random.default_rng(2)
    pts = rng.uniform(size=(500, 3)) * [0.2, 0.1, 0.05] + [1e4, -1e4, 1e4]
    _, _, X, _ = _descriptor([pts, pts - [1e4, -1e4, 1e4]])
    assert np.isfinite(X).all()
    np.testing.assert_allclose(X[0], X[1], rtol=0, atol=1e-6 * X.max())


def test_transform_in_chunks_bad_arguments():
    from sklearn.exceptions import NotFittedError

    from skslice import slicing_pipeline, transform_in_chunks

    X = [np.random.default_rng(i).normal(size=(50, 3)) for i in range(4)]
    with pytest.raises(TypeError, match="scikit-learn estimator or Pipeline"):
        transform_in_chunks(len, X)
    featurizer = slicing_pipeline()[:-1]
    with pytest.raises(NotFittedError):
        transform_in_chunks(featurizer, X)
    featurizer.fit(X)
    with pytest.raises(ValueError, match="has no method 'predict'"):
        transform_in_chunks(featurizer, X, method="predict")
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="min_chunk must be a positive integer"):
            transform_in_chunks(featurizer, X, min_chunk=bad)
    # fine arguments: exactly the transform
    D = transform_in_chunks(featurizer, X, n_jobs=1, min_chunk=1)
    np.testing.assert_array_equal(np.asarray(D), np.asarray(featurizer.transform(X)))
