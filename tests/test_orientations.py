"""Occluded views seen both ways round: ``ViewNormalizer(occluded_end="both")`` and the library."""

from __future__ import annotations

import pickle

import joblib
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.utils._param_validation import InvalidParameterError

from skslice import (
    DescriptorBatch,
    ObjectCloud,
    ObjectUnityLibrary,
    PersistenceImager,
    SlicePersistence,
    Slicer,
    ViewNormalizer,
    transform_in_chunks,
)
from skslice._normalize import _rot_y


def _cloud(seed: int, n: int = 1500, occluded: bool = True) -> ObjectCloud:
    """Return a skewed, elongated cloud before a camera at the origin, one end flagged occluded."""
    rng = np.random.default_rng(seed)
    local = np.column_stack(
        [rng.gamma(2.0, 0.04, n), rng.normal(0, 0.03, n), rng.uniform(0, 0.02, n)]
    )
    pts = local @ Rotation.random(random_state=seed).as_matrix().T + [0.05, -0.02, 0.9]
    s = (pts - pts.mean(axis=0)) @ np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][0]
    boundary = s > np.quantile(s, 0.95)
    return ObjectCloud(pts, boundary=boundary, occluded=occluded)


def _featurizer(end: str, n_jobs=None):
    from sklearn.pipeline import make_pipeline

    return make_pipeline(
        ViewNormalizer(occluded_end=end, n_jobs=n_jobs),
        Slicer(n_jobs=n_jobs),
        SlicePersistence(n_jobs=n_jobs),
        PersistenceImager(n_slices=8, n_jobs=n_jobs),
    )


def _by_hand(cloud: ObjectCloud) -> np.ndarray:
    """Turn the view half a turn about its box z axis by hand, from the alpha=0 frame."""
    flat = ViewNormalizer(alpha=0.0).transform([cloud])[0].points * [-1.0, -1.0, 1.0]
    flat = flat - flat.min(axis=0)
    rot = flat @ _rot_y(45.0).T
    return rot - rot.min(axis=0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_turned_record_is_the_view_turned_by_hand(seed):
    cloud = _cloud(seed)
    out = ViewNormalizer(occluded_end="both").transform([cloud])[0]
    last = ViewNormalizer().transform([cloud])[0]
    assert np.array_equal(out.points, last.points)  # the view itself as before
    np.testing.assert_allclose(out.turned.points, _by_hand(cloud), rtol=0, atol=1e-12)
    # the occluded end first: the boundary points at the low x end before alpha
    flat = ViewNormalizer(alpha=0.0, occluded_end="both").transform([cloud])[0].turned.points
    assert flat[cloud.boundary, 0].max() < np.quantile(flat[:, 0], 0.2)
    assert out.turned.turned is None
    assert out.turned.occluded is True
    np.testing.assert_allclose(out.turned.box_extent, out.box_extent, rtol=1e-12)


def test_turned_descriptor_equals_the_descriptor_of_the_view_turned_by_hand():
    clouds = [_cloud(s) for s in (4, 5)]
    feat = _featurizer("both").fit(clouds)
    batch = feat.transform(clouds)
    rows, other = batch.turned
    assert rows.tolist() == [0, 1]
    hand = [ObjectCloud(_by_hand(c)) for c in clouds]
    dg = SlicePersistence().transform(Slicer().transform(hand))
    ref = np.asarray(feat[-1].transform(dg))
    np.testing.assert_allclose(other.features, ref, rtol=0, atol=1e-9)
    assert other.n_observed_slices.tolist() == [len(d.diagrams) for d in dg]
    assert not np.array_equal(other.features, batch.features)


def test_views_not_occluded_are_unchanged_bit_for_bit():
    clouds = [_cloud(6, occluded=False), _cloud(7), ObjectCloud(_cloud(8).points)]
    last = _featurizer("last").fit(clouds).transform(clouds)
    both = _featurizer("both").fit(clouds).transform(clouds)
    assert np.array_equal(both.features, last.features)
    assert last.turned is None
    assert both.turned[0].tolist() == [1]
    norm = ViewNormalizer(occluded_end="both").transform(clouds)
    assert norm[0].turned is None
    assert norm[2].turned is None
    # training (fit_transform) leaves the turned views out
    assert all(c.turned is None for c in ViewNormalizer(occluded_end="both").fit_transform(clouds))


def test_turned_descriptors_survive_chunks_workers_indexing_and_pickling():
    clouds = [_cloud(s, occluded=s % 3 != 0) for s in range(12)]
    feat = _featurizer("both").fit(clouds)
    ref = feat.transform(clouds)
    with joblib.parallel_config(backend="threading"):
        par = clone(feat).set_params(
            viewnormalizer__n_jobs=2, slicer__n_jobs=2, slicepersistence__n_jobs=2
        )
        par = par.fit(clouds).transform(clouds)
        chunked = transform_in_chunks(feat, clouds, n_jobs=2, min_chunk=2)
    for b in (par, chunked, pickle.loads(pickle.dumps(ref))):
        assert np.array_equal(b.turned[0], ref.turned[0])
        assert np.array_equal(b.turned[1].features, ref.turned[1].features)
    sub = ref[[5, 0, 3, 4]]  # samples 0 and 3 are not occluded
    assert sub.turned[0].tolist() == [0, 3]
    assert np.array_equal(sub.turned[1].features, ref.turned[1].features[[3, 2]])
    assert ref[[0, 3]].turned is None
    norm = ViewNormalizer(occluded_end="both")
    assert clone(norm).get_params()["occluded_end"] == "both"
    assert pickle.loads(pickle.dumps(norm)).occluded_end == "both"


def test_concatenated_batches_keep_their_turned_descriptors():
    clouds = [_cloud(s, occluded=s % 3 != 0) for s in range(7)]
    feat = _featurizer("both").fit(clouds)
    ref = feat.transform(clouds)
    joined = DescriptorBatch.concatenate([ref[:3], ref[3:4], ref[4:]])
    assert np.array_equal(joined.features, ref.features)
    assert np.array_equal(joined.occluded, ref.occluded)
    assert joined.turned[0].tolist() == ref.turned[0].tolist() == [1, 2, 4, 5]
    assert np.array_equal(joined.turned[1].features, ref.turned[1].features)
    assert DescriptorBatch.concatenate([ref[[0]], ref[[3]]]).turned is None


def _library_data():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2], 40)
    feats = rng.normal(size=(120, 6)) + 2.5 * np.eye(3).repeat(2, axis=1)[y]
    batch = DescriptorBatch(feats, [2] * 120, image_shape=(3,))
    lib = ObjectUnityLibrary(
        LogisticRegression(), slice_rule="full", combine="max", calibration=None, size_check=None
    )
    return lib.fit(batch, y, groups=np.arange(120)), rng


def test_the_answer_is_the_more_confident_orientation():
    lib, rng = _library_data()
    main = rng.normal(size=(30, 6)) * 2.0
    other = rng.normal(size=(10, 6)) * 2.0
    rows = np.arange(0, 30, 3)
    occluded = np.isin(np.arange(30), rows)
    batch = DescriptorBatch(main, [2] * 30, (3,), occluded=occluded.tolist())
    p_main = lib.predict_proba(batch)
    tb = DescriptorBatch(other, [2] * 10, (3,), occluded=[True] * 10)
    p_other = lib.predict_proba(tb)
    both = DescriptorBatch(main, [2] * 30, (3,), occluded=occluded.tolist(), turned=(rows, tb))
    got = lib.predict_proba(both)
    assert got.shape == p_main.shape
    expect = p_main.copy()
    wins = p_other.max(axis=1) > p_main[rows].max(axis=1)
    assert 0 < wins.sum() < wins.size  # both orientations win somewhere
    expect[rows[wins]] = p_other[wins]
    np.testing.assert_array_equal(got, expect)
    assert np.array_equal(lib.predict(both), lib.classes_[np.argmax(expect, axis=1)])
    ex = lib.explain(both)
    assert [len(e) for e in ex] == [2 if o else 1 for o in occluded]
    chosen = [next(c["turned"] for c in e if c["chosen"]) for e in ex]
    assert np.flatnonzero(chosen).tolist() == rows[wins].tolist()


def test_combine_mean_averages_both_orientations():
    lib, rng = _library_data()
    lib.set_params(combine="mean")
    main = rng.normal(size=(12, 6)) * 2.0
    rows = np.arange(0, 12, 3)
    occluded = np.isin(np.arange(12), rows)
    tb = DescriptorBatch(rng.normal(size=(4, 6)) * 2.0, [2] * 4, (3,), occluded=[True] * 4)
    alone = DescriptorBatch(main, [2] * 12, (3,), occluded=occluded.tolist())
    both = DescriptorBatch(main, [2] * 12, (3,), occluded=occluded.tolist(), turned=(rows, tb))
    expect = lib.predict_proba(alone)
    expect[rows] = (expect[rows] + lib.predict_proba(tb)) / 2
    np.testing.assert_allclose(lib.predict_proba(both), expect, rtol=1e-12)


def test_a_tie_keeps_the_view_as_normalised():
    lib, rng = _library_data()
    main = rng.normal(size=(4, 6))
    tb = DescriptorBatch(main[[1]], [2], (3,), occluded=[True])
    both = DescriptorBatch(
        main, [2] * 4, (3,), occluded=[False, True, False, False], turned=([1], tb)
    )
    ex = lib.explain(both)[1]
    assert [c["turned"] for c in ex] == [False, True]
    assert ex[0]["chosen"]
    assert not ex[1]["chosen"]


def test_bad_values_give_clear_errors():
    with pytest.raises(InvalidParameterError, match="occluded_end"):
        ViewNormalizer(occluded_end="first").transform([_cloud(1)])
    with pytest.raises(TypeError, match="turned must be an ObjectCloud"):
        ObjectCloud(np.zeros((2, 3)), turned=np.zeros((2, 3)))
    tb = DescriptorBatch(np.zeros((1, 6)), [2], (3,))
    with pytest.raises(ValueError, match="one sample per row"):
        DescriptorBatch(np.zeros((3, 6)), [2] * 3, (3,), turned=([0, 1], tb))
    with pytest.raises(ValueError, match="increasing sample positions"):
        DescriptorBatch(np.zeros((3, 6)), [2] * 3, (3,), turned=([3], tb))
    with pytest.raises(ValueError, match="features"):
        DescriptorBatch(np.zeros((3, 9)), [3] * 3, (3,), turned=([0], tb))
