"""render_view, the viewpoint grid and view sets, DepthNoise."""

import numpy as np
import open3d as o3d
import pytest

from skslice import (
    DepthNoise,
    Intrinsics,
    ObjectCloud,
    render_view,
    viewpoint_grid,
    viewpoint_view_sets,
)
from skslice._camera import backproject
from skslice._render import camera_pose

K = Intrinsics.ocid()
EXTENT = np.array([0.1, 0.2, 0.3])


def make_box():
    return o3d.geometry.TriangleMesh.create_box(*EXTENT)  # corner at the origin


def to_mesh_frame(points, center, azimuth, elevation, distance):
    pos, R = camera_pose(center, azimuth, elevation, distance)
    return points @ R + pos


def pixel(z):
    return z / K.fx  # size of one pixel at depth z


@pytest.mark.parametrize(
    ("azimuth", "elevation", "axis"),
    [(0, 90, 0), (180, 90, 0), (90, 90, 1), (270, 90, 1), (0, 0, 2), (180, 180, 2)],
)
def test_nearest_face_depth_and_extent(azimuth, elevation, axis):
    cloud = render_view(make_box(), azimuth, elevation, distance=1.0)
    assert isinstance(cloud, ObjectCloud)
    z = cloud.points[:, 2]
    face = 1.0 - EXTENT[axis] / 2
    np.testing.assert_allclose(z, face, atol=1e-6)  # a face seen head-on is flat
    # the two other extents show up in the image plane, to within a pixel or two
    other = np.delete(EXTENT, axis)
    seen = np.sort(np.ptp(cloud.points[:, :2], axis=0))
    np.testing.assert_allclose(seen, np.sort(other), atol=2 * pixel(face))
    # every pixel of the face is there: count = area / pixel area
    n = np.prod(other) / pixel(face) ** 2
    assert abs(cloud.n_points - n) / n < 0.03
    assert not cloud.occluded
    assert not cloud.boundary.any()


def test_image_orientation_side_view():
    # side view from +x: image x (right) is mesh +y, image y (down) is mesh -z
    box = make_box()
    cloud = render_view(box, 0, 90, 1.0)
    world = to_mesh_frame(cloud.points, EXTENT / 2, 0, 90, 1.0)
    i_right, i_down = np.argmax(cloud.points[:, 0]), np.argmax(cloud.points[:, 1])
    assert world[i_right, 1] > 0.19
    assert world[i_down, 2] < 0.01


@pytest.mark.parametrize(("azimuth", "elevation"), [(45, 60), (200, 120), (310, 20), (10, 170)])
def test_points_lie_on_the_visible_faces(azimuth, elevation):
    cloud = render_view(make_box(), azimuth, elevation, 1.0)
    world = to_mesh_frame(cloud.points, EXTENT / 2, azimuth, elevation, 1.0)
    assert (world > -1e-5).all()
    assert (world < EXTENT + 1e-5).all()
    # each point lies on a face the camera is in front of
    pos, _ = camera_pose(EXTENT / 2, azimuth, elevation, 1.0)
    lo_face = np.abs(world) < 1e-5
    hi_face = np.abs(world - EXTENT) < 1e-5
    assert (lo_face | hi_face).any(axis=1).all()
    visible_lo = pos < 0
    visible_hi = pos > EXTENT
    on_visible = (lo_face & visible_lo) | (hi_face & visible_hi)
    assert on_visible.any(axis=1).all()


def test_sphere_depth_and_silhouette():
    r, d = 0.1, 1.5
    sphere = o3d.geometry.TriangleMesh.create_sphere(radius=r, resolution=80)
    cloud = render_view(sphere, 30, 70, d)
    # nearest point d - r (tessellation error below 0.1 mm); the silhouette (tangent
    # circle) at depth d - r^2/d, approached to within the last pixel's steep depth change
    assert abs(cloud.points[:, 2].min() - (d - r)) < 2e-4
    assert 0 < (d - r * r / d) - cloud.points[:, 2].max() < 1e-2
    # silhouette: radius r * sqrt(1 - r^2/d^2) at depth d - r^2/d
    width = np.ptp(cloud.points[:, 0])
    assert abs(width - 2 * r * np.sqrt(1 - r * r / d / d)) < 2 * pixel(d)
    dist = np.linalg.norm(cloud.points, axis=1)
    assert dist.min() > d - r - 2e-4


def test_depth_image_and_mask_match_the_cloud():
    cloud, depth, mask = render_view(make_box(), 30, 50, 1.0, return_depth=True)
    assert depth.shape == (480, 640)
    assert mask.dtype == bool
    assert mask.sum() == cloud.n_points
    assert (depth[~mask] == 0).all()
    assert (depth[mask] > 0).all()
    np.testing.assert_allclose(backproject(depth, mask, K), cloud.points, atol=1e-12)


def test_tensor_mesh_and_custom_intrinsics():
    box = make_box()
    small = Intrinsics(fx=300.0, fy=300.0, cx=159.5, cy=119.5, width=320, height=240)
    a = render_view(box, 40, 80, 1.2, intrinsics=small)
    b = render_view(o3d.t.geometry.TriangleMesh.from_legacy(box), 40, 80, 1.2, intrinsics=small)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.n_points < render_view(box, 40, 80, 1.2).n_points / 3


def test_view_larger_than_the_image_is_marked_occluded():
    cloud = render_view(make_box(), 0, 90, 0.25)
    assert cloud.occluded
    assert cloud.boundary.any()
    assert not cloud.boundary.all()


def test_errors_name_mesh_and_viewpoint():
    box = make_box()
    with pytest.raises(ValueError, match=r"'box'.*azimuth 10, elevation 90.*inside"):
        render_view(box, 10, 90, 0.05, name="box")
    off = Intrinsics(cx=-5000.0)
    with pytest.raises(ValueError, match=r"'box'.*sees nothing"):
        render_view(box, 0, 90, 1.0, intrinsics=off, name="box")
    with pytest.raises(ValueError, match=r"'box'.*elevation"):
        render_view(box, 0, 200, 1.0, name="box")
    with pytest.raises(ValueError, match="distance"):
        render_view(box, 0, 90, -1.0)
    with pytest.raises(TypeError, match="azimuth"):
        render_view(box, "0", 90)
    with pytest.raises(TypeError, match="TriangleMesh"):
        render_view(np.zeros((3, 3)), 0, 90)
    with pytest.raises(ValueError, match=r"'empty' has no triangles"):
        render_view(o3d.geometry.TriangleMesh(), 0, 90, name="empty")
    big = o3d.geometry.TriangleMesh.create_box(100, 200, 300)
    with pytest.raises(ValueError, match=r"'big'.*millimetres"):
        render_view(big, 0, 90, name="big")


def test_viewpoint_grid():
    grid = viewpoint_grid()
    assert grid.shape == (2376, 2)
    assert len(np.unique(grid, axis=0)) == 2376
    np.testing.assert_array_equal(np.unique(grid[:, 0]), np.arange(0, 360, 5))
    np.testing.assert_array_equal(np.unique(grid[:, 1]), np.arange(10, 171, 5))
    held_out = viewpoint_grid(offset=(2.5, 2.5))
    assert held_out.shape == (72 * 32, 2)
    np.testing.assert_array_equal(np.unique(held_out[:, 0]), np.arange(2.5, 360, 5))
    np.testing.assert_array_equal(np.unique(held_out[:, 1]), np.arange(12.5, 170, 5))
    assert viewpoint_grid(15, 20).shape == (24 * 9, 2)
    with pytest.raises(ValueError, match="azimuth_step"):
        viewpoint_grid(0)
    with pytest.raises(ValueError, match="elevation_range"):
        viewpoint_grid(elevation_range=(100, 10))


@pytest.mark.parametrize(
    ("azimuth", "elevation", "expected"),
    [
        (0, 90, ("front",)),
        (180, 90, ("front",)),
        (355, 90, ("front",)),
        (357.5, 90, ("front",)),
        (90, 90, ("side",)),
        (270, 90, ("side",)),
        (45, 90, ("front", "side")),
        (135, 140, ("front", "side", "top")),
        (0, 10, ("top",)),
        (90, 170, ("top",)),
        (0, 45, ("front", "top")),
        (100, 130, ("side", "top")),
        (-90, 90, ("side",)),
    ],
)
def test_viewpoint_view_sets(azimuth, elevation, expected):
    assert viewpoint_view_sets(azimuth, elevation) == expected


def test_every_grid_view_is_in_some_view_set():
    for az, el in viewpoint_grid(5, 5):
        assert viewpoint_view_sets(az, el)


def test_noise_std_grows_with_z_squared():
    noise = DepthNoise(disparity_step=0, depth_unit=0)
    for z in (0.5, 1.0, 2.0, 4.0):
        noisy, mask = noise(np.full((200, 200), z), random_state=1)
        assert mask.all()
        std = (noisy - z).std()
        assert abs(std / (1.6e-3 * z * z) - 1) < 0.03
        assert abs((noisy - z).mean()) < 3 * std / 200


def test_noise_quantisation_step_grows_with_z_squared():
    noise = DepthNoise(sigma_coef=0, depth_unit=0)
    for z in (0.6, 1.0, 2.0):
        ramp = np.linspace(z - 0.005, z + 0.005, 5000)[None]
        levels = np.unique(noise(ramp)[0])
        step = np.median(np.diff(levels))
        assert abs(step / (0.125 * z * z / (570.3 * 0.075)) - 1) < 0.03
        assert np.abs(noise(ramp)[0] - ramp).max() <= 0.52 * step  # rounding: half a step
    # with whole millimetres on top, every value is a whole millimetre
    out = DepthNoise()(np.full((10, 10), 1.2345), random_state=0)[0]
    np.testing.assert_allclose(out * 1000, np.round(out * 1000), atol=1e-9)


def test_noise_is_reproducible_with_a_seed():
    depth = np.full((50, 60), 1.3)
    a = DepthNoise()(depth, random_state=7)[0]
    b = DepthNoise()(depth, random_state=7)[0]
    c = DepthNoise()(depth, random_state=8)[0]
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    rng = np.random.default_rng(3)
    first = DepthNoise()(depth, random_state=rng)[0]
    assert (DepthNoise()(depth, random_state=rng)[0] != first).any()


def test_noise_drops_grazing_and_edge_pixels():
    depth = np.zeros((20, 20))
    depth[5:15, 5:15] = 1.0
    normals = np.zeros((20, 20, 3))
    normals[..., 2] = -1.0
    tilt = np.radians(80)
    normals[5:15, 5:8] = [np.sin(tilt), 0, -np.cos(tilt)]
    K20 = Intrinsics(fx=5000.0, fy=5000.0, cx=9.5, cy=9.5, width=20, height=20)
    _, mask = DepthNoise(grazing_angle=75)(depth, normals=normals, intrinsics=K20)
    assert not mask[5:15, 5:8].any()
    assert mask[5:15, 8:15].all()
    _, mask = DepthNoise(edge_dropout=1.0)(depth, random_state=0)
    assert not mask[5, 5:15].any()
    assert not mask[5:15, 14].any()
    assert mask[6:14, 6:14].all()
    assert mask.sum() == 64
    # a step inside the object is an edge on both sides of it
    depth[5:15, 10:15] = 1.1
    _, mask = DepthNoise(edge_dropout=1.0)(depth, random_state=0)
    assert not mask[6:14, 9:11].any()


def test_render_view_with_noise():
    box = make_box()
    clean = render_view(box, 0, 90, 1.0)
    noise = DepthNoise(disparity_step=0, depth_unit=0)
    a = render_view(box, 0, 90, 1.0, noise=noise, random_state=5)
    b = render_view(box, 0, 90, 1.0, noise=noise, random_state=5)
    np.testing.assert_array_equal(a.points, b.points)
    dz = a.points[:, 2] - clean.points[:, 2]
    assert abs(dz.std() / (1.6e-3 * 0.95**2) - 1) < 0.05
    # points stay on their pixel's ray
    np.testing.assert_allclose(a.points[:, :2] / a.points[:, 2:], clean.points[:, :2] / 0.95)
    dropped = render_view(box, 30, 60, 1.0, noise=DepthNoise(grazing_angle=45), random_state=0)
    assert 0 < dropped.n_points < render_view(box, 30, 60, 1.0).n_points


def test_noise_parameters_are_checked():
    with pytest.raises(ValueError, match="sigma_coef"):
        DepthNoise(sigma_coef=-1)
    with pytest.raises(ValueError, match="grazing_angle"):
        DepthNoise(grazing_angle=120)
    with pytest.raises(ValueError, match="edge_dropout"):
        DepthNoise(edge_dropout=2)
    with pytest.raises(TypeError, match="noise"):
        render_view(make_box(), 0, 90, noise=0.01)
