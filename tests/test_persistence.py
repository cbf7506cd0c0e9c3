"""The closed form of the slicing filtration equals the gudhi reference, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from _ycb import partial_view, sample_mesh, ycb_meshes
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skslice import ObjectCloud, SlicePersistence, Slicer, ViewNormalizer
from skslice._persistence import exact_diagrams, gudhi_diagram

SIGMA2 = 0.01

# A coarse grid: x in steps of a quarter column (one to a few columns), y in
# steps of 5 mm, so that duplicate points, one-point columns and columns whose
# points share one y are all common.
_x = st.integers(0, 15).map(lambda k: k * SIGMA2 / 4)
_y = st.integers(0, 6).map(lambda k: k * 0.005)
_point = st.tuples(_x, _y)


def _slice(points) -> np.ndarray:
    return np.array(points, dtype=np.float64).reshape(-1, 2)


small_slice = st.lists(_point, min_size=0, max_size=9).map(_slice)
big_slice = st.lists(_point, min_size=0, max_size=60).map(_slice)
one_column = st.lists(
    st.tuples(st.integers(0, 3).map(lambda k: 0.02 + k * SIGMA2 / 4), _y), min_size=1, max_size=12
).map(_slice)
cloud_slices = st.lists(st.one_of(big_slice, one_column, st.just(np.empty((0, 2)))), max_size=8)


def _assert_same(exact: np.ndarray, ref: np.ndarray) -> None:
    assert exact.shape == ref.shape
    # bit-equal (which implies the 1e-12 of the issue)
    assert np.array_equal(exact, ref), (exact, ref)


def _closed_form(s: np.ndarray, sigma2: float = SIGMA2) -> np.ndarray:
    """Return the closed form written out column by column, as the check of the facts."""
    if s.shape[0] == 0:
        return np.empty((0, 2))
    col = np.floor(s[:, 0] / sigma2).astype(np.int64)
    rows = []
    for j in np.unique(col):
        y = s[col == j, 1]
        if y.max() > y.min():
            b = (j + 1) * sigma2
            rows.append((b, b + (y.max() - y.min())))
    return np.array(rows).reshape(-1, 2)


@settings(max_examples=150, deadline=None)
@given(small_slice)
def test_exact_equals_gudhi_all_pairs(s):
    exact = exact_diagrams([[s]], SIGMA2)[0][0]
    _assert_same(exact, gudhi_diagram(s, SIGMA2, all_pairs=True))
    _assert_same(exact, gudhi_diagram(s, SIGMA2, all_pairs=False))


@settings(max_examples=150, deadline=None)
@given(st.one_of(big_slice, one_column))
def test_exact_equals_gudhi_chain(s):
    _assert_same(exact_diagrams([[s]], SIGMA2)[0][0], gudhi_diagram(s, SIGMA2))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(cloud_slices, min_size=1, max_size=5))
def test_exact_many_clouds_equals_gudhi_per_slice(clouds):
    """All slices of all clouds at once, empty slices and empty clouds included."""
    out = exact_diagrams(clouds, SIGMA2)
    assert [len(d) for d in out] == [len(c) for c in clouds]
    for slices, dgms in zip(clouds, out):
        for s, d in zip(slices, dgms):
            _assert_same(d, gudhi_diagram(s, SIGMA2))
            _assert_same(d, _closed_form(s))


@settings(max_examples=100, deadline=None)
@given(st.one_of(big_slice, one_column))
def test_closed_form_facts(s):
    d = exact_diagrams([[s]], SIGMA2)[0][0]
    col = np.floor(s[:, 0] / SIGMA2).astype(np.int64)
    cols = [j for j in np.unique(col) if np.ptp(s[col == j, 1]) > 0]
    # one point per non-empty column with distinct y values, sorted by birth
    assert d.shape == (len(cols), 2)
    assert np.array_equal(d[:, 0], (np.array(cols, dtype=np.int64) + 1) * SIGMA2)
    # no essential class, no zero-persistence points
    assert np.isfinite(d).all()
    assert (d[:, 1] > d[:, 0]).all()
    for (b, death), j in zip(d, cols):
        assert death - b == pytest.approx(np.ptp(s[col == j, 1]), abs=1e-15)


def test_hand_examples():
    # duplicates, a one-point column, an equal-y column, and a 5 cm column
    s = np.array(
        [[0.001, 0.0], [0.001, 0.0], [0.002, 0.05], [0.012, 0.03], [0.025, 0.01], [0.026, 0.01]]
    )
    d = exact_diagrams([[s]], SIGMA2)[0][0]
    assert np.array_equal(d, np.array([[0.01, 0.01 + 0.05]]))
    assert exact_diagrams([[np.empty((0, 2))]], SIGMA2)[0][0].shape == (0, 2)
    assert exact_diagrams([[]], SIGMA2) == [()]
    assert gudhi_diagram(np.empty((0, 2)), SIGMA2).shape == (0, 2)


def test_transformer_methods_agree_with_empty_bands():
    pts = np.array(
        [
            [0.0, 0.0, 0.0],
            [0.003, 0.02, 0.01],
            [0.03, 0.0, 0.02],
            [0.031, 0.01, 0.03],
            [0.01, 0.0, 0.2],
            [0.012, 0.04, 0.21],
        ]
    )
    sliced = Slicer(thickness=0.04).transform([pts])
    assert [s.shape[0] for s in sliced[0].slices] == [4, 0, 0, 0, 0, 2]
    ex = SlicePersistence(method="exact").transform(sliced)[0].diagrams
    gd = SlicePersistence(method="gudhi").transform(sliced)[0].diagrams
    assert len(ex) == len(gd) == 6
    for a, b in zip(ex, gd):
        _assert_same(a, b)
    assert [d.shape[0] for d in ex] == [2, 0, 0, 0, 0, 1]


def test_plain_slice_input_gives_slice_diagrams():
    s = np.array([[0.0, 0.0], [0.0, 0.03], [0.015, 0.01]])
    out = SlicePersistence(column_width=0.01).transform([[s, np.empty((0, 2))]])
    assert np.array_equal(out[0].diagrams[0], np.array([[0.01, 0.01 + 0.03]]))
    assert out[0].diagrams[1].shape == (0, 2)
    assert out[0].n_slices == 2


@pytest.mark.parametrize("seed", range(4))
def test_exact_equals_gudhi_on_ycb_partial_views(seed):
    meshes = ycb_meshes()
    if not meshes:
        pytest.skip("YCB meshes (../shared/data/ycb) not available")
    rng = np.random.default_rng(seed)
    path = meshes[int(rng.integers(len(meshes)))]
    pts, nrm = sample_mesh(path, 6000, seed)
    view, cam = partial_view(pts, nrm, rng)
    assert view.shape[0] > 500, path.name
    clouds = ViewNormalizer().transform([ObjectCloud(view, camera=cam)])
    for thickness, width in [(0.04, 0.01), (0.01, 0.0025)]:
        sliced = Slicer(thickness=thickness).transform(clouds)
        ex = SlicePersistence(column_width=width).transform(sliced)[0].diagrams
        gd = SlicePersistence(column_width=width, method="gudhi").transform(sliced)[0].diagrams
        assert len(ex) == len(gd) == sliced[0].n_slices
        assert sum(d.shape[0] for d in ex) > 0
        for a, b in zip(ex, gd):
            _assert_same(a, b)
