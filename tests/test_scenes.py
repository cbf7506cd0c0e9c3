"""Synthetic cluttered scenes: conventions, ground truth, determinism, extraction targets."""

import numpy as np
import pytest
from _shared import YCB

from skslice import Intrinsics
from skslice.datasets import Scene, make_cluttered_scenes
from skslice.datasets._scenes import resting_poses
from skslice.evaluation import extraction_scores
from skslice.scene import extract_objects, fit_table_plane

K = Intrinsics(fx=285.15, fy=285.15, cx=159.5, cy=119.5, width=320, height=240)  # OCID / 2


def simple_meshes():
    import open3d as o3d

    can = o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12, resolution=32)
    return {
        "box": o3d.geometry.TriangleMesh.create_box(0.16, 0.09, 0.04),
        "cube": o3d.geometry.TriangleMesh.create_box(0.06, 0.06, 0.06),
        "can": can,
        "bar": o3d.geometry.TriangleMesh.create_box(0.2, 0.03, 0.03),
    }


@pytest.fixture(scope="module")
def scenes():
    return make_cluttered_scenes(
        simple_meshes(), 6, n_objects=(3, 4), random_state=7, intrinsics=K
    )


def test_label_convention_and_types(scenes):
    for s in scenes:
        assert isinstance(s, Scene)
        assert s.depth.dtype == np.uint16
        assert s.labels.dtype == np.uint16
        assert s.depth.shape == s.labels.shape == (240, 320)
        ids = set(np.unique(s.labels).tolist())
        assert 2 in ids  # the table
        assert ids <= {0, 1, 2} | {o.label_id for o in s.objects}
        assert [o.label_id for o in s.objects] == list(range(3, 3 + len(s.objects)))
        assert np.all((s.depth == 0) == (s.labels == 0))
        for o in s.objects:
            assert 0.0 <= o.hidden_fraction <= 1.0
            assert o.visible_pixels == int((s.labels == o.label_id).sum())
            assert o.visible_pixels <= o.full_pixels
        assert s.rgb is None
        assert s.ignore == (0, 1, 2)


def test_deterministic_for_a_seed(scenes):
    again = make_cluttered_scenes(
        simple_meshes(), 6, n_objects=(3, 4), random_state=7, intrinsics=K
    )
    other = make_cluttered_scenes(
        simple_meshes(), 6, n_objects=(3, 4), random_state=8, intrinsics=K
    )
    for a, b in zip(scenes, again):
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.labels, b.labels)
        assert [o.name for o in a.objects] == [o.name for o in b.objects]
        np.testing.assert_array_equal(a.objects[0].pose, b.objects[0].pose)
    assert any(not np.array_equal(a.depth, b.depth) for a, b in zip(scenes, other))


def test_camera_like_ocids(scenes):
    for s in scenes:
        assert 0.95 <= s.camera_height <= 1.10
        assert 25.0 <= s.camera_tilt <= 35.0
        plane = fit_table_plane(s.depth, s.labels, s.intrinsics)
        assert plane.height == pytest.approx(s.camera_height, abs=0.003)
        assert plane.tilt == pytest.approx(s.camera_tilt, abs=0.3)


def test_poses_rest_on_the_table_and_match_the_depth(scenes):
    import open3d as o3d

    meshes = simple_meshes()
    upright = 0
    n = 0
    for s in scenes:
        clouds = {
            c.instance_id: c
            for c in extract_objects(s.depth, s.labels, s.intrinsics, min_points=20)
        }
        for o in s.objects:
            v = np.asarray(meshes[o.name].vertices)
            cam = v @ o.pose[:3, :3].T + o.pose[:3, 3]
            world = cam @ s.camera_pose[:3, :3].T + s.camera_pose[:3, 3]
            assert world[:, 2].min() == pytest.approx(0.0, abs=1e-6)  # resting on the table
            n += 1
            # the mesh's own z axis still vertical (upright or upside down)?
            upright += abs((s.camera_pose[:3, :3] @ o.pose[:3, :3])[2, 2]) > 0.99
            if o.label_id in clouds:
                # the extracted points lie on the posed mesh's surface (within mm rounding)
                m = o3d.t.geometry.TriangleMesh.from_legacy(meshes[o.name])
                m = m.transform(o3d.core.Tensor(o.pose))
                rc = o3d.t.geometry.RaycastingScene()
                rc.add_triangles(m)
                pts = o3d.core.Tensor(clouds[o.label_id].points.astype(np.float32))
                d = rc.compute_distance(pts).numpy()
                assert np.median(d) < 0.002
    # not only upright: boxes and cans also lie on their sides
    assert upright < n


def test_objects_hide_each_other(scenes):
    hidden = [o.hidden_fraction for s in scenes for o in s.objects]
    assert np.mean(np.array(hidden) > 0.1) > 0.1
    assert max(hidden) > 0.3


def test_resting_poses_of_a_box():
    import open3d as o3d

    box = o3d.geometry.TriangleMesh.create_box(0.2, 0.1, 0.05)
    poses = resting_poses(box)
    assert len(poses) == 6
    # the two big faces first, each with a weight of its area share
    w = [wt for _, wt in poses]
    total = 2 * (0.2 * 0.1 + 0.2 * 0.05 + 0.1 * 0.05)
    assert w[0] == pytest.approx(0.02 / total)
    assert w[1] == pytest.approx(0.02 / total)
    for R, _ in poses:
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    # a prism over an obtuse triangle cannot rest on its short face AB (normal -y)
    from scipy.spatial import ConvexHull

    tri = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.05]])
    v = np.array([[x, y, z] for z in (0.0, 0.04) for x, y in tri])
    prism = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(ConvexHull(v).simplices)
    )
    poses = resting_poses(prism)
    assert len(poses) == 4  # two caps and the two long faces
    down = [R.T @ np.array([0.0, 0.0, -1.0]) for R, _ in poses]  # the face normal put down
    assert not any(d @ np.array([0.0, -1.0, 0.0]) > 0.99 for d in down)


def test_rgb_and_errors():
    meshes = simple_meshes()
    (s,) = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=0, intrinsics=K, rgb=True)
    assert s.rgb.shape == (240, 320, 3)
    assert s.rgb.dtype == np.uint8
    assert s.rgb[s.labels == 0].max(initial=0) == 0
    assert s.rgb[s.labels == 2].max() > 0
    with pytest.raises(TypeError, match="DepthNoise"):
        make_cluttered_scenes(meshes, 1, noise=0.01)
    with pytest.raises(TypeError, match="mesh 'x'"):
        make_cluttered_scenes({"x": np.zeros((4, 3))}, 1)
    with pytest.raises(TypeError, match="dict"):
        make_cluttered_scenes([meshes["box"]], 1)
    with pytest.raises(ValueError, match="n_objects"):
        make_cluttered_scenes(meshes, 1, n_objects=(5, 2))
    assert make_cluttered_scenes(meshes, 0) == []


def test_noise():
    from skslice import DepthNoise

    meshes = simple_meshes()
    clean = make_cluttered_scenes(meshes, 2, n_objects=3, random_state=4, intrinsics=K)
    noisy = make_cluttered_scenes(
        meshes,
        2,
        n_objects=3,
        random_state=4,
        intrinsics=K,
        noise=DepthNoise(grazing_angle=80.0, edge_dropout=0.5),
    )
    again = make_cluttered_scenes(
        meshes,
        2,
        n_objects=3,
        random_state=4,
        intrinsics=K,
        noise=DepthNoise(grazing_angle=80.0, edge_dropout=0.5),
    )
    for c, n, a in zip(clean, noisy, again):
        np.testing.assert_array_equal(n.depth, a.depth)
        both = (c.depth > 0) & (n.depth > 0)
        diff = n.depth[both].astype(float) - c.depth[both]
        assert 0 < np.abs(diff).mean() < 10  # millimetres
        assert (n.depth == 0).sum() > (c.depth == 0).sum()
        assert np.all((n.depth == 0) == (n.labels == 0))
        assert [o.hidden_fraction for o in c.objects] == [o.hidden_fraction for o in n.objects]


@pytest.mark.slow
def test_extraction_targets_on_synthetic_scenes():
    """Issue 5's measure on 20 scenes of YCB meshes (benchmarks/bench_scenes.py does 200)."""
    import open3d as o3d

    names = [
        "003_cracker_box",
        "004_sugar_box",
        "005_tomato_soup_can",
        "006_mustard_bottle",
        "025_mug",
        "036_wood_block",
        "077_rubiks_cube",
        "061_foam_brick",
    ]
    paths = [YCB / f"{n}.ply" for n in names]
    if not all(p.is_file() for p in paths):
        pytest.skip(f"the YCB meshes are not available under {YCB}")
    meshes = {n: o3d.io.read_triangle_mesh(str(p)) for n, p in zip(names, paths)}
    scenes = make_cluttered_scenes(meshes, 20, random_state=3)
    s = extraction_scores(scenes)
    assert s["n_visible"] > 80
    assert s["found"] == 1.0
    assert s["flag_agreement"] >= 0.9
