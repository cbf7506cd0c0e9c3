"""make_training_views: counts, order, labels, view sets, mirrors, determinism, errors."""

import numpy as np
import open3d as o3d
import pytest

from skslice import DepthNoise, geometric_view_set, render_view, viewpoint_grid
from skslice import viewpoint_view_sets as view_sets_of
from skslice._normalize import normalize_cloud
from skslice.datasets import load_meshes, make_training_views


def box(x=0.1, y=0.15, z=0.25):
    return o3d.geometry.TriangleMesh.create_box(x, y, z)


MESHES = {"tall": box(), "flat": box(0.2, 0.12, 0.04)}


def same_clouds(a, b):
    return len(a) == len(b) and all(
        np.array_equal(p.points, q.points) and p.view_set == q.view_set and p.mirror == q.mirror
        for p, q in zip(a, b)
    )


def test_counts_order_labels_and_mirrors():
    X, y = make_training_views(MESHES, azimuth_step=90, elevation_step=40, progress=False)
    grid = viewpoint_grid(90, 40)
    assert len(grid) == 4 * 5
    assert len(X) == len(y) == 2 * len(grid) * 4
    assert list(y[: 4 * len(grid)]) == ["tall"] * 4 * len(grid)
    assert list(y[4 * len(grid) :]) == ["flat"] * 4 * len(grid)
    assert [c.mirror for c in X[:8]] == [0, 1, 2, 3, 0, 1, 2, 3]
    for i, (az, el) in enumerate(grid):
        for m in range(4):
            c = X[4 * i + m]
            assert c.view_sets == view_sets_of(az, el)
            assert c.points is X[4 * i].points  # mirrors share the points
        ref = render_view(MESHES["tall"], az, el, 1.0)
        np.testing.assert_array_equal(X[4 * i].points, ref.points)
    one = [c for c in X if len(c.view_sets) == 1]
    assert one
    assert all(isinstance(c.view_set, str) for c in one)
    assert all(isinstance(c.view_set, tuple) for c in X if len(c.view_sets) > 1)


def test_authors_grid_size():
    X, y = make_training_views(
        {"golf": load_meshes("058_golf_ball")["058_golf_ball"]}, mirror=False, progress=False
    )
    assert len(X) == 2376
    assert set(y) == {"golf"}
    assert all(c.n_points > 100 and not c.occluded for c in X)


def test_no_mirror_no_view_sets_distance():
    X, _y = make_training_views(
        MESHES,
        azimuth_step=120,
        elevation_step=80,
        mirror=False,
        view_sets=None,
        distance=1.5,
        progress=False,
    )
    assert len(X) == 2 * 3 * 3
    assert all(c.view_set is None and c.mirror == 0 for c in X)
    # at 1.5 m the nearest face of the tall box seen from the side is 1.5 - 0.05 away
    side = X[1]  # azimuth 0, elevation 90
    assert abs(side.points[:, 2].min() - 1.45) < 1e-6


def test_geometric_view_sets():
    X, _ = make_training_views(
        {"tall": MESHES["tall"]},
        azimuth_step=90,
        elevation_step=40,
        view_sets="geometric",
        mirror=False,
        progress=False,
    )
    for c in X:
        n = normalize_cloud(c)
        assert c.view_set == geometric_view_set(n.face_areas, n.viewed_face)
        assert c.transform is None  # the views stay in the camera frame
    by_view = dict(zip(map(tuple, viewpoint_grid(90, 40)), X))
    # head-on the view is one flat face, the largest face of its own box
    assert by_view[(0.0, 90.0)].view_set == "front"
    assert {"front", "side"} <= {c.view_set for c in X}


def test_list_of_names_loads_bundled_meshes():
    X, y = make_training_views(
        ["025_mug"], azimuth_step=180, elevation_step=160, mirror=False, progress=False
    )
    assert len(X) == 4
    assert set(y) == {"025_mug"}


def test_deterministic_with_noise_and_jobs():
    kw = dict(
        azimuth_step=60,
        elevation_step=40,
        noise=DepthNoise(edge_dropout=0.3),
        progress=False,
        mirror=False,
    )
    a, ya = make_training_views(MESHES, random_state=3, **kw)
    b, yb = make_training_views(MESHES, random_state=3, n_jobs=2, **kw)
    c, _ = make_training_views(MESHES, random_state=4, **kw)
    assert same_clouds(a, b)
    assert list(ya) == list(yb)
    assert not same_clouds(a, c)
    clean, _ = make_training_views(MESHES, **{**kw, "noise": None})
    assert all(p.n_points < q.n_points for p, q in zip(a, clean))  # edges dropped


def test_progress_bar(capsys):
    make_training_views(MESHES, azimuth_step=180, elevation_step=160, progress=True)
    assert "rendering views" in capsys.readouterr().err
    make_training_views(MESHES, azimuth_step=180, elevation_step=160, progress=False)
    assert capsys.readouterr().err == ""


def test_bad_input_names_mesh_and_viewpoint():
    with pytest.raises(ValueError, match=r"'tall' at azimuth 0, elevation 10.*inside"):
        make_training_views(MESHES, distance=0.05, progress=False)
    big = o3d.geometry.TriangleMesh.create_box(100, 100, 100)
    with pytest.raises(ValueError, match=r"'big'.*millimetres"):
        make_training_views({"ok": box(), "big": big}, progress=False)
    with pytest.raises(ValueError, match=r"'empty' has no triangles"):
        make_training_views({"empty": o3d.geometry.TriangleMesh()}, progress=False)
    with pytest.raises(ValueError, match="meshes is empty"):
        make_training_views({}, progress=False)
    with pytest.raises(TypeError, match="dict"):
        make_training_views(box(), progress=False)
    with pytest.raises(ValueError, match="view_sets"):
        make_training_views(MESHES, view_sets="random", progress=False)
    with pytest.raises(ValueError, match="distance"):
        make_training_views(MESHES, distance=0, progress=False)


# ---------------------------------------------------------------------------
# focal_jitter: rendered with a scaled focal length, back-projected with the nominal one
# ---------------------------------------------------------------------------
def _scaled(K, s):
    from skslice import Intrinsics

    return Intrinsics(K.fx * s, K.fy * s, K.cx, K.cy, K.width, K.height)


@pytest.mark.parametrize("noise", [None, DepthNoise(edge_dropout=0.3)])
def test_focal_jitter_view_is_the_render_at_the_scaled_focal_length(noise):
    from skslice import Intrinsics
    from skslice.datasets._training import _focal_scales

    kw = dict(azimuth_step=90, elevation_step=40, mirror=False, progress=False, noise=noise)
    X, _ = make_training_views(MESHES, focal_jitter=0.05, random_state=3, **kw)
    plain, _ = make_training_views(MESHES, random_state=3, **kw)
    K = Intrinsics.ocid()
    grid = viewpoint_grid(90, 40)
    all_scales = []
    for m, mesh in enumerate(MESHES.values()):
        scales = _focal_scales(len(grid), 0.05, 3, m)
        all_scales.append(scales)
        for i, ((az, el), s) in enumerate(zip(grid, scales)):
            view = X[m * len(grid) + i]
            rng = np.random.default_rng(np.random.SeedSequence([3, m, i]))  # the view's noise
            ref = render_view(
                mesh, az, el, intrinsics=_scaled(K, s), noise=noise, random_state=rng
            )
            # the same pixels and depths as the render at the scaled focal length; x and y
            # back-projected with the nominal one: stretched by the scale, z not
            assert view.n_points == ref.n_points
            assert np.array_equal(view.points[:, 2], ref.points[:, 2])
            np.testing.assert_allclose(view.points[:, :2], s * ref.points[:, :2], rtol=1e-9)
            assert np.array_equal(view.boundary, ref.boundary)
            # the cloud's extent across the optical axis follows the scale (to two pixels)
            p = plain[m * len(grid) + i]
            width = np.ptp(view.points[:, 0]) / np.ptp(p.points[:, 0])
            pixels = K.fx * np.ptp(p.points[:, 0]) / p.points[:, 2].mean()
            assert abs(width - s) < 2.0 / pixels
    scales = np.concatenate(all_scales)
    assert scales.min() >= np.exp(-0.05)
    assert scales.max() <= np.exp(0.05)
    assert scales.max() - scales.min() > 0.06  # 40 draws spread over [0.951, 1.051]
    assert not np.allclose(all_scales[0], all_scales[1])  # each mesh its own draws


def test_focal_jitter_zero_is_the_default_and_jobs_do_not_matter():
    kw = dict(azimuth_step=90, elevation_step=40, progress=False, random_state=2)
    default, y = make_training_views(MESHES, **kw)
    zero, y0 = make_training_views(MESHES, focal_jitter=0.0, **kw)
    assert same_clouds(default, zero)
    assert list(y) == list(y0)
    assert all(np.array_equal(a.boundary, b.boundary) for a, b in zip(default, zero))
    a, _ = make_training_views(MESHES, focal_jitter=0.03, **kw)
    b, _ = make_training_views(MESHES, focal_jitter=0.03, n_jobs=2, **kw)
    c, _ = make_training_views(MESHES, focal_jitter=0.03, **{**kw, "random_state": 5})
    assert same_clouds(a, b)
    assert not same_clouds(a, c)
    assert not same_clouds(a, default)


@pytest.mark.parametrize("bad", [-0.01, 0.6, True, "0.1", np.nan])
def test_focal_jitter_rejects_bad_values(bad):
    with pytest.raises(ValueError, match="focal_jitter"):
        make_training_views(MESHES, azimuth_step=180, elevation_step=160, focal_jitter=bad)
