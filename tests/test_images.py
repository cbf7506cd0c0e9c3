"""Persistence images equal persim's, and the descriptor batch is laid out as documented."""

from __future__ import annotations

import numpy as np
import persim
import pytest

from skslice import DescriptorBatch, ObjectCloud, PersistenceImager
from skslice._images import pixel_edges

# A grid persim builds exactly: pixel 1/64 and ranges that are whole numbers of
# pixels (persim sizes its grid with int(width / pixel), which mis-sizes e.g.
# (0, 0.3) with pixel 0.01 since 0.3 / 0.01 = 29.999999999999996).
PIX = 1 / 64
BR = (0.0, 16 * PIX)
PR = (0.0, 12 * PIX)
BW = 0.0063


def _persim(weight="persistence", weight_params=None, br=BR, pr=PR, pix=PIX, bw=BW):
    return persim.PersistenceImager(
        birth_range=br,
        pers_range=pr,
        pixel_size=pix,
        weight=weight,
        weight_params={"n": 1.0} if weight_params is None else weight_params,
        kernel_params={"sigma": [[bw**2, 0.0], [0.0, bw**2]]},
    )


def _ours(**kw):
    params = dict(pixel_size=PIX, birth_range=BR, persistence_range=PR, bandwidth=BW)
    params.update(kw)
    return PersistenceImager(**params)


def _random_diagram(rng, n, lo=0.0, hi=0.25, pmax=0.18):
    b = rng.uniform(lo, hi, size=n)
    return np.column_stack([b, b + rng.uniform(0.0, pmax, size=n)])


def _assert_close(ours, ref):
    scale = max(float(np.abs(ref).max()), 1e-300)
    assert np.abs(ours - ref).max() <= 1e-10 * scale


def test_grid_equals_persim_grid():
    pim = _persim()
    ours = _ours().fit([[np.empty((0, 2))]])
    assert np.array_equal(pim._bpnts, pixel_edges(*BR, PIX))
    assert np.array_equal(pim._ppnts, pixel_edges(*PR, PIX))
    assert ours.image_shape_ == pim.resolution == (16, 12)


def test_pixel_edges_widen_a_partial_range_like_persim():
    # 2.5 pixels -> widened equally on both sides to 3
    np.testing.assert_allclose(
        pixel_edges(0.0, 0.25, 0.1), [-0.025, 0.075, 0.175, 0.275], atol=1e-15
    )
    # a whole number of pixels up to rounding is not widened
    e = pixel_edges(0.0, 0.3, 0.01)
    assert e.size == 31
    assert e[0] == 0.0
    assert abs(e[-1] - 0.3) < 1e-15
    # 1.5 pixels widened to 2 (persim's constructor instead keeps int(1.5) = 1 pixel and
    # stretches it to 1.25 pixel sizes, so no persim comparison here)
    np.testing.assert_allclose(
        pixel_edges(0.0, 1.5 * PIX, PIX), np.array([-0.25, 0.75, 1.75]) * PIX, rtol=0, atol=1e-16
    )


@pytest.mark.parametrize("seed", range(6))
def test_images_equal_persim_on_random_diagrams(seed):
    rng = np.random.default_rng(seed)
    clouds = [
        [_random_diagram(rng, int(rng.integers(0, 25))) for _ in range(int(rng.integers(1, 5)))]
        for _ in range(4)
    ]
    imager = _ours().fit(clouds)
    X = np.asarray(imager.transform(clouds))
    pim = _persim()
    npix = 16 * 12
    for i, dgms in enumerate(clouds):
        for j, d in enumerate(dgms):
            ref = pim.transform([d], skew=True)[0]
            _assert_close(X[i, j * npix : (j + 1) * npix].reshape(16, 12), ref)
            # flatten order: birth-major, i.e. persim's array in C order
            _assert_close(X[i, j * npix : (j + 1) * npix], ref.ravel())


def test_points_outside_ranges_contribute_their_on_grid_mass():
    rng = np.random.default_rng(1)
    b = rng.uniform(-0.05, 0.35, size=200)
    d = np.column_stack([b, b + rng.uniform(0.0, 0.3, size=200)])
    # points centred off the grid (birth < 0, birth > 0.25, persistence > 0.1875)
    assert ((d[:, 0] < BR[0]) | (d[:, 0] > BR[1]) | (d[:, 1] - d[:, 0] > PR[1])).sum() > 50
    ours = np.asarray(_ours().fit([[d]]).transform([[d]]))[0].reshape(16, 12)
    ref = _persim().transform([d], skew=True)[0]
    _assert_close(ours, ref)
    # and a point far outside contributes nothing, without an error
    far = np.array([[5.0, 9.0]])
    assert np.asarray(_ours().fit([[far]]).transform([[far]])).max() == 0.0
    # the on-grid mass of a point just outside is positive
    near = np.array([[BR[1] + 0.002, BR[1] + 0.05]])
    assert np.asarray(_ours().fit([[near]]).transform([[near]])).sum() > 0.0


def test_weight_options():
    rng = np.random.default_rng(2)
    d = _random_diagram(rng, 30)
    lin = np.asarray(_ours(weight="linear").fit([[d]]).transform([[d]]))[0].reshape(16, 12)
    _assert_close(lin, _persim().transform([d])[0])

    def one(birth, pers):
        return np.ones_like(pers)

    const = np.asarray(_ours(weight="constant").fit([[d]]).transform([[d]]))[0].reshape(16, 12)
    _assert_close(const, _persim(weight=one, weight_params={}).transform([d])[0])

    def custom(birth, pers):
        return pers**2 + birth

    cust = np.asarray(_ours(weight=custom).fit([[d]]).transform([[d]]))[0].reshape(16, 12)
    _assert_close(cust, _persim(weight=custom, weight_params={}).transform([d])[0])
    # a single point with constant weight: its image sums to its on-grid mass (<= 1)
    p = np.array([[0.1, 0.18]])
    total = np.asarray(_ours(weight="constant").fit([[p]]).transform([[p]])).sum()
    assert 0.99 < total <= 1.0 + 1e-12


def test_default_grid_is_authors_configuration():
    imager = PersistenceImager().fit([[np.empty((0, 2))]])
    assert imager.image_shape_ == (30, 30)
    assert imager.bandwidth == pytest.approx(np.sqrt(0.00025) / 2.5, rel=1e-2)


def test_padding_truncation_and_observed_slices():
    d1 = np.array([[0.05, 0.1]])
    clouds = [[d1], [d1, d1, d1], [d1, np.empty((0, 2))]]
    imager = _ours(pad_value=7.5).fit(clouds)
    assert imager.n_slices_ == 3
    batch = imager.transform(clouds)
    X = np.asarray(batch)
    npix = 16 * 12
    assert X.shape == (3, 3 * npix)
    assert batch.n_observed_slices.tolist() == [1, 3, 2]
    assert (X[0, npix:] == 7.5).all()  # two missing slices padded
    assert (X[2, 2 * npix :] == 7.5).all()
    assert (X[2, npix : 2 * npix] == 0.0).all()  # an observed empty diagram is all zero
    np.testing.assert_array_equal(X[0, :npix], X[1, :npix])
    # truncation to n_slices keeps the first slices, reports the observed count
    short = _ours(n_slices=2).fit(clouds)
    b2 = short.transform(clouds)
    assert np.asarray(b2).shape == (3, 2 * npix)
    np.testing.assert_array_equal(np.asarray(b2)[1], X[1, : 2 * npix])
    assert b2.n_observed_slices.tolist() == [1, 3, 2]
    # n_slices_ learned in fit is kept at transform time
    more = [[d1] * 5]
    assert np.asarray(imager.transform(more)).shape == (1, 3 * npix)
    assert imager.transform(more).n_observed_slices.tolist() == [5]


def test_records_with_diagrams_carry_view_information():
    d1 = np.array([[0.05, 0.1]])
    rec = ObjectCloud(
        np.zeros((2, 3)),
        boundary=[True, False],
        view_set=("front", "side"),
        box_extent=[0.2, 0.1, 0.05],
        viewed_face=2,
        diagrams=[d1],
    )
    batch = _ours().fit([rec]).transform([rec, [d1, d1]])
    assert batch.occluded.tolist() == [True, None]
    assert batch.view_sets.tolist() == [("front", "side"), ()]
    np.testing.assert_allclose(batch.face_areas[0], [0.005, 0.01, 0.02])
    assert np.isnan(batch.face_areas[1]).all()
    assert batch.viewed_face.tolist() == [2, -1]


def _batch():
    X = np.arange(5 * 8, dtype=float).reshape(5, 8)
    return DescriptorBatch(
        X,
        [1, 2, 2, 1, 0],
        image_shape=(2, 2),
        occluded=[True, False, None, True, False],
        view_sets=[("front",), (), ("top",), ("side",), ()],
        viewed_face=[0, 1, 2, 0, 1],
    )


def test_descriptor_batch_indexing_and_asarray():
    batch = _batch()
    X = np.asarray(batch)
    assert X.dtype == np.float64
    assert X.shape == (5, 8)
    assert batch.n_slices == 2
    for key in (
        np.array([4, 0, 0]),
        np.array([True, False, True, False, False]),
        slice(1, 4),
        [3, 1],
    ):
        sub = batch[key]
        assert isinstance(sub, DescriptorBatch)
        idx = np.arange(5)[key]
        np.testing.assert_array_equal(np.asarray(sub), X[idx])
        assert sub.n_observed_slices.tolist() == batch.n_observed_slices[idx].tolist()
        assert sub.occluded.tolist() == batch.occluded[idx].tolist()
        assert sub.view_sets.tolist() == batch.view_sets[idx].tolist()
        assert sub.viewed_face.tolist() == batch.viewed_face[idx].tolist()
    sub = batch[np.array([2, 3]), ...]
    np.testing.assert_array_equal(np.asarray(sub), X[[2, 3]])
    assert len(batch[3]) == 1
    assert np.asarray(batch[3]).shape == (1, 8)
    np.testing.assert_array_equal(batch.first_slices(1), X[:, :4])
    with pytest.raises(IndexError):
        batch[0, 1]
    # asarray with a dtype and a copy
    assert np.asarray(batch, dtype=np.float32).dtype == np.float32
    c = np.array(batch, copy=True)
    c[0, 0] = -1
    assert np.asarray(batch)[0, 0] == 0.0


def test_batch_feeds_a_scikit_learn_estimator():
    from sklearn.model_selection import cross_val_score
    from sklearn.neighbors import KNeighborsClassifier

    rng = np.random.default_rng(0)
    clouds = [[_random_diagram(rng, 5, hi=0.1 + 0.1 * (i % 2))] for i in range(20)]
    batch = _ours().fit(clouds).transform(clouds)
    y = np.arange(20) % 2
    scores = cross_val_score(KNeighborsClassifier(1), batch, y, cv=2)
    assert scores.shape == (2,)
    assert np.isfinite(scores).all()
