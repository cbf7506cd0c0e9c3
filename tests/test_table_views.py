"""make_table_views: resting poses, camera band, occluders, focal jitter, determinism, errors."""

import numpy as np
import open3d as o3d
import pytest

from skslice import DepthNoise, Intrinsics
from skslice.datasets import make_table_views
from skslice.datasets._scenes import _hull_centroid, resting_poses
from skslice.training import TrainingConfig, training_set


def box(x, y, z):
    return o3d.geometry.TriangleMesh.create_box(x, y, z)


MESHES = {
    "box": box(0.16, 0.09, 0.05),
    "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12, resolution=24),
    "tall": box(0.07, 0.07, 0.2),
}


def views(meshes=MESHES, n=4, **kw):
    kw.setdefault("random_state", 0)
    return make_table_views(meshes, n, mirror=False, progress=False, return_info=True, **kw)


def same(a, b):
    return len(a) == len(b) and all(
        np.array_equal(p.points, q.points)
        and np.array_equal(p.boundary, q.boundary)
        and p.occluded == q.occluded
        and p.view_set == q.view_set
        for p, q in zip(a, b)
    )


def to_table(points, camera_pose):
    return points @ camera_pose[:3, :3].T + camera_pose[:3, 3]


def test_counts_order_mirrors_and_view_sets():
    X, y = make_table_views(MESHES, 3, random_state=1, progress=False)
    assert len(X) == len(y) == 3 * 3 * 4
    assert list(y[:12]) == ["box"] * 12
    assert list(y[-12:]) == ["tall"] * 12
    assert [c.mirror for c in X[:8]] == [0, 1, 2, 3, 0, 1, 2, 3]
    assert all(X[4 * i + m].points is X[4 * i].points for i in range(9) for m in range(4))
    # a camera above the table sees a mesh from above: never the "side"-only set from below
    assert all(c.view_sets and set(c.view_sets) <= {"front", "side", "top"} for c in X)


def test_poses_rest_on_the_table_in_a_stable_pose():
    X, y, info = views(n=6, noise=DepthNoise())
    for cloud, name, i in zip(X, y, info):
        T = i["pose"]
        v = np.asarray(MESHES[name].vertices) @ T[:3, :3].T + T[:3, 3]
        assert abs(v[:, 2].min()) < 1e-9  # touching the table top, not sunk into it
        # the resting face is one of the stable faces of resting_poses
        down = T[:3, :3].T @ [0.0, 0.0, -1.0]
        faces = [R.T @ [0.0, 0.0, -1.0] for R, _ in resting_poses(MESHES[name])]
        assert max(float(down @ f) for f in faces) > 0.999
        # the centre of mass lies above the footprint
        com = T[:3, :3] @ _hull_centroid(_hull(MESHES[name])) + T[:3, 3]
        low = v[v[:, 2] < 2e-3]
        assert low[:, 0].min() < com[0] < low[:, 0].max()
        assert low[:, 1].min() < com[1] < low[:, 1].max()
        # the cloud lies on the object: above the table (depth noise: a few mm) and, for a box,
        # down to it (a lying can hides its lowest part from a camera above)
        p = to_table(cloud.points, i["camera_pose"])
        assert p[:, 2].min() > -0.012
        if name != "can":
            assert p[:, 2].min() < 0.012
        assert p[:, 2].max() < v[:, 2].max() + 0.012


def _hull(mesh):
    from scipy.spatial import ConvexHull

    return ConvexHull(np.asarray(mesh.vertices))


def test_label_band_leaves_the_foot_of_the_object_unlabelled():
    X, _y, info = views(
        meshes={"box": MESHES["box"], "tall": MESHES["tall"]}, n=4, label_band=0.015
    )
    for cloud, i in zip(X, info):
        p = to_table(cloud.points, i["camera_pose"])
        assert 0.015 - 1e-6 <= p[:, 2].min() < 0.02


def test_camera_band():
    _, _, info = views(n=8, camera_height=(1.0, 1.05), camera_tilt=(20.0, 30.0))
    for i in info:
        C = i["camera_pose"]
        assert 1.0 - 1e-9 <= C[2, 3] <= 1.05 + 1e-9
        tilt = np.degrees(np.arccos(-C[2, 2]))
        assert 20.0 - 1e-6 <= tilt <= 30.0 + 1e-6


def _alone_pixels(mesh, T, camera_pose, K):
    """Independent count: pixels of the posed mesh alone, raycast over the whole image."""
    scene = o3d.t.geometry.RaycastingScene()
    v = (np.asarray(mesh.vertices) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
    scene.add_triangles(
        o3d.core.Tensor(v), o3d.core.Tensor(np.asarray(mesh.triangles).astype(np.uint32))
    )
    d = K.pixel_rays().reshape(-1, 3) @ camera_pose[:3, :3].T
    rays = np.concatenate([np.broadcast_to(camera_pose[:3, 3], d.shape), d], axis=1)
    return int(
        np.isfinite(
            scene.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))["t_hit"].numpy()
        ).sum()
    )


def _footprint_centre(mesh, T):
    v = np.asarray(mesh.vertices) @ T[:3, :3].T + T[:3, 3]
    return (v[:, :2].min(axis=0) + v[:, :2].max(axis=0)) / 2


def test_occluder_in_front_hides_part_of_the_object():
    X, y, info = views(n=5, occluders=1.0, hidden=(0.15, 0.6))
    K = Intrinsics.ocid()
    n_occluded = 0
    for cloud, name, i in zip(X, y, info):
        assert i["occluder"] is not None
        assert i["occluder"] != name
        assert 0.15 <= i["hidden_fraction"] <= 0.6
        alone = _alone_pixels(MESHES[name], i["pose"], i["camera_pose"], K)
        assert cloud.n_points <= (1 - 0.15) * alone + 5
        # the occluder stands between the object and the camera
        cam = i["camera_pose"][:2, 3]
        d_obj = np.linalg.norm(_footprint_centre(MESHES[name], i["pose"]) - cam)
        d_occ = np.linalg.norm(_footprint_centre(MESHES[i["occluder"]], i["occluder_pose"]) - cam)
        assert d_occ < d_obj
        n_occluded += cloud.occluded
        assert cloud.boundary.any() == cloud.occluded or cloud.boundary.any()
    assert n_occluded >= 0.8 * len(X)
    # without occluders nothing is hidden and the flag is down
    X0, _, info0 = views(n=5)
    assert all(i["occluder"] is None and i["hidden_fraction"] == 0 for i in info0)
    assert sum(c.occluded for c in X0) <= 1


def test_focal_jitter_stretches_across_the_optical_axis():
    X0, _, i0 = views(n=6, meshes={"box": MESHES["box"]})
    X1, _, i1 = views(n=6, meshes={"box": MESHES["box"]}, focal_jitter=0.05)
    scales = np.array([i["focal_scale"] for i in i1])
    assert np.all((scales >= np.exp(-0.05)) & (scales <= np.exp(0.05)))
    assert np.ptp(scales) > 0.02
    assert all(i["focal_scale"] == 1.0 for i in i0)
    for a, b, s in zip(X0, X1, scales):
        # the same draw of pose and camera; the jittered cloud is wider by the focal scale
        za, zb = np.median(a.points[:, 2]), np.median(b.points[:, 2])
        assert abs(za - zb) < 0.01
        wa = np.ptp(a.points[:, :2] / a.points[:, 2:], axis=0)
        wb = np.ptp(b.points[:, :2] / b.points[:, 2:], axis=0)
        np.testing.assert_allclose(wb / wa, s, rtol=0.05)


def test_deterministic_for_a_seed_and_any_n_jobs():
    kw = dict(
        occluders=0.5, noise=DepthNoise(grazing_angle=70, edge_dropout=0.5), focal_jitter=0.03
    )
    a, ya, _ = views(n=5, **kw)
    b, yb, _ = views(n=5, n_jobs=2, **kw)
    assert same(a, b)
    assert list(ya) == list(yb)
    c, _, _ = views(n=5, random_state=1, **kw)
    assert not same(a, c)
    # a mesh's views do not depend on the other meshes given (without occluders)
    d, _, _ = views(n=3)
    e, _, _ = views(meshes={"can": MESHES["can"]}, n=3)
    assert same(d[3:6], e)


def test_training_config_selects_the_views():
    cfg = TrainingConfig(views="table", n_views=2, occluded_copies=1)
    X, _y = training_set({"box": MESHES["box"], "can": MESHES["can"]}, cfg)
    assert len(X) == 2 * 2 * 4 * 2
    assert sum(c.occluded is True for c in X) >= 2 * 2 * 4
    with pytest.raises(ValueError, match="views must be one of"):
        TrainingConfig(views="sphere")
    with pytest.raises(ValueError, match="not available for table views"):
        TrainingConfig(views="table", view_sets="geometric")
    with pytest.raises(ValueError, match="n_views must be a positive integer"):
        TrainingConfig(n_views=0)
    with pytest.raises(ValueError, match=r"focal_jitter must be a number in \[0, 0.5\]"):
        TrainingConfig(focal_jitter=0.7)
    # table options reach make_table_views: occluders only for "table+occluders"
    assert TrainingConfig(views="table").table_options()["occluders"] == 0.0
    assert TrainingConfig(views="table+occluders").table_options()["occluders"] == 0.5
    # as many table views as the grid has viewpoints, unless given
    assert TrainingConfig(views="table").table_options()["n_views"] == 162
    coarse = TrainingConfig(views="table", azimuth_step=90, elevation_step=80)
    assert coarse.table_options()["n_views"] == 12
    # besides the grid (the default union), two thirds as many
    assert TrainingConfig().table_options()["n_views"] == 108
    assert coarse.replace(views="grid+table").table_options()["n_views"] == 8
    # table views are all through the noise: a share of them is not available
    assert TrainingConfig(views="table", noise_fraction=0).parts()[0].noise_fraction == 0
    with pytest.raises(ValueError, match="only available with grid views"):
        TrainingConfig(views="table", noise_fraction=0.5)


@pytest.mark.parametrize(
    ("kw", "err", "match"),
    [
        ({"n_views": 0}, ValueError, "n_views must be a positive integer"),
        ({"n_views": 2.5}, ValueError, "n_views must be a positive integer"),
        ({"occluders": 1.5}, ValueError, r"occluders must be a number in \[0, 1\]"),
        ({"focal_jitter": -0.1}, ValueError, "focal_jitter"),
        ({"camera_tilt": (30, 80)}, ValueError, "camera_tilt must satisfy"),
        ({"hidden": (0.5, 0.2)}, ValueError, "hidden must satisfy"),
        ({"camera_height": "high"}, TypeError, "camera_height must be a number or a"),
        ({"noise": "kinect"}, TypeError, "noise must be a DepthNoise, a SensorModel"),
        ({"view_sets": "geometric"}, ValueError, "view_sets must be"),
        ({"intrinsics": (570, 570)}, TypeError, "intrinsics must be"),
        ({"meshes": {}}, ValueError, "meshes is empty"),
        ({"meshes": [1, 2]}, TypeError, "meshes must be a dict"),
        ({"meshes": {"mm": box(100, 60, 40)}}, ValueError, "'mm'.*millimetres"),
        ({"meshes": {"dot": box(0.004, 0.004, 0.004)}}, ValueError, "'dot': no table view"),
    ],
)
def test_bad_input(kw, err, match):
    meshes = kw.pop("meshes", MESHES)
    n = kw.pop("n_views", 1)
    with pytest.raises(err, match=match):
        make_table_views(meshes, n, progress=False, **kw)
