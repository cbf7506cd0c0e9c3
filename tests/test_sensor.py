"""SensorModel: its effects on a frame, its fit (recovering known parameters), determinism."""

from dataclasses import dataclass

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.utils._param_validation import InvalidParameterError

from skslice import DepthNoise, Intrinsics, SensorModel
from skslice.datasets import make_cluttered_scenes
from skslice.scene import TablePlane, extract_objects, match_mesh

K = Intrinsics.ocid()


def meshes():
    import open3d as o3d

    ball = o3d.geometry.TriangleMesh.create_sphere(0.045, resolution=40)
    ball.translate([0, 0, 0.045])
    return {
        "box": o3d.geometry.TriangleMesh.create_box(0.14, 0.09, 0.07),
        "ball": ball,
        "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.11, resolution=48),
    }


@dataclass
class Frame:
    depth: np.ndarray
    labels: np.ndarray
    objects: dict
    ignore: tuple = (0, 1, 2)


def scene_normals(scene, mesh_dict):
    """Camera-frame normals of the objects of a synthetic scene, by raycasting their poses."""
    import open3d as o3d

    rc = o3d.t.geometry.RaycastingScene()
    for obj in scene.objects:
        m = mesh_dict[obj.name]
        v = np.asarray(m.vertices) @ obj.pose[:3, :3].T + obj.pose[:3, 3]
        rc.add_triangles(
            o3d.core.Tensor(v.astype(np.float32)),
            o3d.core.Tensor(np.asarray(m.triangles).astype(np.uint32)),
        )
    rays = scene.intrinsics.pixel_rays().reshape(-1, 3)
    r = np.concatenate([np.zeros_like(rays), rays], axis=1).astype(np.float32)
    n = rc.cast_rays(o3d.core.Tensor(r))["primitive_normals"].numpy()
    return n.reshape(scene.depth.shape + (3,)).astype(np.float64)


def scene_plane(scene):
    pose = scene.camera_pose  # camera -> table
    n = pose[2, :3]  # the table's z axis, in the camera frame
    return TablePlane(n, float(pose[2, 3]), 0, float(pose[2, 3]), scene.camera_tilt, 0.0)


def sensor_frames(model, n_scenes=3, seed=3):
    mesh_dict = meshes()
    scenes = make_cluttered_scenes(
        mesh_dict, n_scenes, n_objects=3, random_state=seed, intrinsics=K
    )
    frames = []
    for i, s in enumerate(scenes):
        depth = s.depth.astype(np.float64) / 1000.0
        z, lab = model.apply_frame(
            depth,
            s.labels,
            normals=scene_normals(s, mesh_dict),
            plane=scene_plane(s),
            intrinsics=K,
            random_state=i,
        )
        frames.append(
            Frame(
                np.round(z * 1000).astype(np.uint16),
                lab.astype(np.uint16),
                {o.label_id: o.name for o in s.objects if o.hidden_fraction < 0.3},
            )
        )
    return frames, mesh_dict


TRUE = dict(
    table_band=0.015,
    table_band_spread=0.0,
    incidence_angle=75.0,
    incidence_width=4.0,
    dropout=0.05,
    erosion=2.0,
    top_erosion=1.0,
    sigma_coef=3e-3,
)


@pytest.mark.slow
def test_fit_recovers_known_parameters():
    frames, mesh_dict = sensor_frames(SensorModel(**TRUE))
    fitted = SensorModel().fit(frames, mesh_dict, n_yaw=8, max_poses=3)
    p = fitted.params_
    assert fitted.n_instances_ >= 5
    assert abs(p["table_band"] - TRUE["table_band"]) < 0.003
    assert p["table_band_spread"] == 0.0  # the fit sets no spread; the scatter is a statistic
    assert fitted.statistics_["height"]["scatter"] < 0.004
    # the band is fitted through extraction: the renders' lowest points are the real ones
    bands = fitted.statistics_["height"]["per_instance"]
    assert len(bands) >= 5
    assert np.sum(np.abs(bands - TRUE["table_band"]) < 0.004) >= len(bands) - 1
    assert abs(p["incidence_angle"] - TRUE["incidence_angle"]) < 6.0
    assert abs(p["dropout"] - TRUE["dropout"]) < 0.03
    assert abs(p["erosion"] - TRUE["erosion"]) < 0.7
    assert abs(p["top_erosion"] - TRUE["top_erosion"]) < 0.5
    assert 0.6 * TRUE["sigma_coef"] < p["sigma_coef"] < 1.6 * TRUE["sigma_coef"]
    # a fitted model applies its fitted values; a clone is unfitted again
    assert fitted.values()["erosion"] == p["erosion"]
    assert clone(fitted).values()["erosion"] == SensorModel().erosion


def flat_frame():
    depth = np.full((60, 80), 1.0)
    labels = np.full((60, 80), 2)
    labels[20:40, 20:50], depth[20:40, 20:50] = 3, 0.95
    normals = np.zeros((60, 80, 3))
    normals[..., 2] = -1.0
    Ks = Intrinsics(fx=200.0, fy=200.0, cx=39.5, cy=29.5, width=80, height=60)
    plane = TablePlane(np.array([0.0, 0.0, -1.0]), 1.0, 0, 1.0, 0.0, 0.0)
    return depth, labels, normals, plane, Ks


#: Every mechanism of the model off but erosion (and the top erosion).
EXACT = dict(
    table_band=0.0,
    incidence_angle=None,
    dropout=0.0,
    sigma_coef=0.0,
    disparity_step=0.0,
    depth_unit=0.0,
)


def test_erosion_band_and_dropout_do_what_they_say():
    depth, labels, normals, plane, Ks = flat_frame()
    off = EXACT
    _, lab = SensorModel(erosion=3.0, **off).apply_frame(
        depth, labels, normals=normals, plane=plane, intrinsics=Ks
    )
    assert (lab == 3).sum() == 14 * 24  # three rings off a 20 x 30 rectangle
    assert (lab[20:40, 20:50] == 2).sum() == 600 - 14 * 24  # eroded pixels become the table
    # fractional erosion: the next ring with that probability
    _, lab = SensorModel(erosion=0.5, **off).apply_frame(
        depth, labels, normals=normals, plane=plane, intrinsics=Ks, random_state=0
    )
    ring = 600 - 18 * 28
    assert abs((600 - (lab == 3).sum()) - ring / 2) < 4 * np.sqrt(ring / 4)
    # the band: the object is 5 cm above the plane; a band of 6 cm takes it all, 4 cm nothing
    for band, left in ((0.06, 0), (0.04, 600)):
        _, lab = SensorModel(
            table_band=band,
            table_band_spread=0.0,
            erosion=0.0,
            **{k: v for k, v in off.items() if k != "table_band"},
        ).apply_frame(depth, labels, normals=normals, plane=plane, intrinsics=Ks)
        assert (lab == 3).sum() == left
    # drop-out: a surface facing the camera loses `dropout` of its pixels, depth and label
    model = SensorModel(erosion=0.0, **{**off, "dropout": 0.3})
    z, lab = model.apply_frame(depth, labels, normals=normals, intrinsics=Ks, random_state=1)
    lost = (lab[20:40, 20:50] == 0) & (z[20:40, 20:50] == 0)
    assert abs(lost.mean() - 0.3) < 0.06
    assert (lab[:20] == 2).all()
    assert (z[:20] == 1.0).all()


def test_erosion_spares_the_base_of_the_silhouette():
    # a 20 x 30 face rising from the table: its two bottom rows are less than 5 mm high
    depth = np.zeros((60, 80))
    mask = np.zeros((60, 80), dtype=bool)
    mask[20:40, 20:50], depth[20:40, 20:50] = True, 1.0
    height = np.where(mask, (39 - np.arange(60))[:, None] * 0.004 + np.zeros((1, 80)), 0.0)
    model = SensorModel(erosion=1.0, **EXACT)
    _, keep = model.apply_view(depth, mask, None, height, random_state=0)
    # the top row and the two sides above the base rows go; the bottom rows stay
    assert keep.sum() == 600 - (30 + 2 * 17)
    assert keep[38:40, 20:50].all()
    assert not keep[20, 20:50].any()
    # without the heights the whole contour is eroded
    _, keep = model.apply_view(depth, mask, None, None, random_state=0)
    assert keep.sum() == 18 * 28
    # a band takes the base rows, eroded or not, to the table
    _, keep = model.set_params(table_band=0.006).apply_view(depth, mask, None, height)
    assert not keep[38:40].any()
    assert keep.sum() == 600 - (30 + 2 * 17) - 2 * 30


def test_drop_probability_curve():
    m = SensorModel(incidence_angle=70.0, incidence_width=5.0, dropout=0.1)
    p = m.drop_probability([0.0, 70.0, 89.9])
    assert p[0] == pytest.approx(0.1, abs=1e-5)
    assert p[1] == pytest.approx(0.1 + 0.9 * 0.5)
    assert p[2] > 0.95
    assert SensorModel(incidence_angle=None, dropout=0.2).drop_probability(80.0) == 0.2


def test_deterministic_for_a_seed():
    depth, labels, normals, plane, Ks = flat_frame()
    m = SensorModel(dropout=0.2, erosion=1.5, incidence_angle=40.0)
    a = m.apply_frame(depth, labels, normals=normals, plane=plane, intrinsics=Ks, random_state=5)
    b = m.apply_frame(depth, labels, normals=normals, plane=plane, intrinsics=Ks, random_state=5)
    c = m.apply_frame(depth, labels, normals=normals, plane=plane, intrinsics=Ks, random_state=6)
    assert np.array_equal(a[0], b[0])
    assert np.array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])
    # a single view: the same as a frame with one instance
    d1, m1 = m(np.where(labels == 3, depth, 0.0), normals=normals, intrinsics=Ks, random_state=5)
    d2, m2 = m(np.where(labels == 3, depth, 0.0), normals=normals, intrinsics=Ks, random_state=5)
    assert np.array_equal(d1, d2)
    assert np.array_equal(m1, m2)
    assert m1.sum() < 600
    assert (d1[~m1] == 0).all()


def test_depth_noise_grows_with_z_squared():
    off = {**EXACT, "erosion": 0.0, "sigma_coef": 2e-3}
    sd = []
    for z0 in (0.5, 1.0, 2.0):
        depth = np.full((100, 100), z0)
        z, _ = SensorModel(**off)(depth, random_state=0)
        sd.append(np.std(z - z0))
    assert sd == pytest.approx([2e-3 * 0.25, 2e-3, 8e-3], rel=0.05)


def test_bad_input():
    depth, labels, normals, _plane, Ks = flat_frame()
    with pytest.raises(InvalidParameterError):
        SensorModel(erosion=-1).apply_frame(depth, labels, intrinsics=Ks)
    with pytest.raises(InvalidParameterError):
        SensorModel(dropout=1.5).values()
    with pytest.raises(ValueError, match="labels have shape"):
        SensorModel().apply_frame(depth, labels[:10], intrinsics=Ks)
    with pytest.raises(ValueError, match="normals must have shape"):
        SensorModel().apply_frame(depth, labels, normals=normals[:, :, :2], intrinsics=Ks)
    with pytest.raises(ValueError, match="intrinsics describe"):
        SensorModel().apply_frame(depth, labels, intrinsics=K)
    with pytest.raises(TypeError, match="integer instance ids"):
        SensorModel().apply_frame(depth, labels.astype(float) + 0.5, intrinsics=Ks)
    with pytest.raises(TypeError, match="annotated frames"):
        SensorModel().fit([np.zeros((4, 4))], {"box": None})
    with pytest.raises(TypeError, match="dict"):
        SensorModel().fit([], ["box"])
    with pytest.raises(ValueError, match="no registered instance"):
        SensorModel().fit([], {})
    with pytest.raises(TypeError, match="random_state"):
        SensorModel().apply_frame(depth, labels, intrinsics=Ks, random_state="seed")


def test_match_mesh_recovers_a_synthetic_pose():
    mesh_dict = meshes()
    box = {"box": mesh_dict["box"]}
    (scene,) = make_cluttered_scenes(box, 1, n_objects=1, random_state=4, intrinsics=K)
    m = match_mesh(scene.depth, scene.labels, 3, box["box"], K, n_yaw=8, name="box")
    assert m.cost < 0.002
    assert m.support < 0.003
    assert not m.tilted
    # the rendered depth is the scene's depth (whole millimetres) where both see the box
    v0, v1, u0, u1 = m.window
    zs = scene.depth[v0:v1, u0:u1] / 1000.0
    both = m.render & m.real
    assert both.sum() > 0.95 * m.real.sum()
    assert np.median(np.abs(zs[both] - m.depth[both])) < 0.001
    # the composite frame holds the render where the real instance was
    stats = m.compare()
    assert stats["real"]["n_points"] == pytest.approx(stats["render"]["n_points"], rel=0.03)
    for key in ("extent_long", "extent_short", "extent_up", "depth_range"):
        assert stats["real"][key] == pytest.approx(stats["render"][key], abs=0.004)
    dims = sorted(
        [stats["real"]["extent_long"], stats["real"]["extent_short"], stats["real"]["extent_up"]]
    )
    assert dims[-1] == pytest.approx(0.14, abs=0.006)
    # a DepthNoise model goes through too, deterministically
    a = m.compare(DepthNoise(), random_state=0)
    assert a == m.compare(DepthNoise(), random_state=0)
    with pytest.raises(ValueError, match="not in the labels"):
        match_mesh(scene.depth, scene.labels, 9, box["box"], K)
    clouds = extract_objects(*m.frame(SensorModel(), random_state=0), K)
    assert [c.instance_id for c in clouds] == [3]


def test_render_view_through_the_model():
    import open3d as o3d

    from skslice import render_view

    box = o3d.geometry.TriangleMesh.create_box(0.1, 0.08, 0.12)
    model = SensorModel(table_band=0.02, table_band_spread=0.0, erosion=1.0, dropout=0.0)
    a = render_view(box, 30, 60, 1.0, noise=model, random_state=3)
    b = render_view(box, 30, 60, 1.0, noise=model, random_state=3)
    clean = render_view(box, 30, 60, 1.0)
    assert np.array_equal(a.points, b.points)
    assert 0.5 * len(clean.points) < len(a.points) < len(clean.points)
    # the band is above the mesh's base plane (z = 0 in the mesh frame): in the camera frame
    # that plane is the one through the clean cloud's lowest points, along the view's "down"
    _, _depth, mask = render_view(box, 30, 60, 1.0, return_depth=True)
    assert mask.sum() == len(clean.points)
    from skslice._render import camera_pose

    pos, R = camera_pose(np.array([0.05, 0.04, 0.06]), 30, 60, 1.0)
    up_cam = R @ np.array([0.0, 0.0, 1.0])
    h_clean = clean.points @ up_cam + pos[2]
    h_model = a.points @ up_cam + pos[2]
    assert h_clean.min() < 0.005
    assert h_model.min() >= 0.02 - 0.004  # depth noise moves the boundary by millimetres
    with pytest.raises(TypeError, match="SensorModel"):
        render_view(box, 30, 60, 1.0, noise="noisy")


def test_training_views_through_the_model_do_not_depend_on_jobs():
    import open3d as o3d

    from skslice.datasets import make_training_views

    meshes_ = {
        "tall": o3d.geometry.TriangleMesh.create_box(0.1, 0.15, 0.25),
        "flat": o3d.geometry.TriangleMesh.create_box(0.2, 0.12, 0.04),
    }
    kw = dict(
        azimuth_step=60, elevation_step=40, noise=SensorModel(), progress=False, mirror=False
    )
    a, ya = make_training_views(meshes_, random_state=3, **kw)
    b, yb = make_training_views(meshes_, random_state=3, n_jobs=2, **kw)
    clean, _ = make_training_views(meshes_, **{**kw, "noise": None})
    assert list(ya) == list(yb)
    assert all(np.array_equal(p.points, q.points) for p, q in zip(a, b))
    assert all(p.n_points < q.n_points for p, q in zip(a, clean))


def test_cluttered_scenes_through_the_model():
    mesh_dict = meshes()
    kw = dict(n_objects=3, random_state=7, intrinsics=K)
    (clean,) = make_cluttered_scenes(mesh_dict, 1, **kw)
    # a model that does nothing gives the clean scene
    off = SensorModel(erosion=0.0, **EXACT)
    (same,) = make_cluttered_scenes(mesh_dict, 1, noise=off, **kw)
    assert np.array_equal(same.depth, clean.depth)
    assert np.array_equal(same.labels, clean.labels)
    model = SensorModel(table_band=0.02, table_band_spread=0.0, erosion=1.0, dropout=0.1)
    (a,) = make_cluttered_scenes(mesh_dict, 1, noise=model, **kw)
    (b,) = make_cluttered_scenes(mesh_dict, 1, noise=model, **kw)
    assert np.array_equal(a.depth, b.depth)
    assert np.array_equal(a.labels, b.labels)
    # the ground truth describes the clean scene; the table and the floor are left alone
    assert [o.visible_pixels for o in a.objects] == [o.visible_pixels for o in clean.objects]
    background = np.isin(clean.labels, (1, 2))
    assert np.array_equal(a.depth[background], clean.depth[background])
    # every object loses pixels: a tenth by drop-out (depth 0), a ring, the band
    for obj in clean.objects:
        n_clean = int((clean.labels == obj.label_id).sum())
        n_model = int((a.labels == obj.label_id).sum())
        assert n_model < 0.9 * n_clean
    lost = (clean.labels >= 3) & (a.depth == 0)
    assert 0.07 < lost.sum() / (clean.labels >= 3).sum() < 0.13
    # no object pixel is left within the band above the table (heights from the camera pose)
    obj = (a.labels >= 3) & (a.depth > 0)
    p = K.pixel_rays()[obj] * (a.depth[obj, None] / 1000.0)
    height = p @ a.camera_pose[2, :3] + a.camera_pose[2, 3]
    assert height.min() > 0.02 - 0.004  # depth noise and whole millimetres move it a little
    assert ((clean.labels >= 3) & (height_map(clean) < 0.015)).any()  # the clean scene has some


def height_map(scene):
    z = scene.depth / 1000.0
    p = K.pixel_rays() * z[..., None]
    return np.where(z > 0, p @ scene.camera_pose[2, :3] + scene.camera_pose[2, 3], np.inf)


def test_models_with_the_same_values_are_equal():
    import pickle

    a, b = SensorModel(), SensorModel()
    assert a == b
    assert hash(a) == hash(b)
    assert a == clone(a)
    assert a == pickle.loads(pickle.dumps(a))
    assert SensorModel(erosion=2.0) != a
    assert SensorModel(erosion=2.0) == SensorModel(erosion=2.0)
    assert a != DepthNoise()
    assert a != "SensorModel()"
    # a fitted model applies its fitted values: equal only to one fitted alike
    fitted = SensorModel()
    fitted.params_ = {**{k: a.values()[k] for k in ("table_band", "erosion")}, "erosion": 1.5}
    assert fitted != a
    again = pickle.loads(pickle.dumps(fitted))
    assert again == fitted
    assert hash(again) == hash(fitted)
    # the hash does not move when the parameters do
    h = hash(b)
    b.set_params(erosion=3.0)
    assert hash(b) == h
    assert b != a
    assert len({SensorModel(), SensorModel(), SensorModel(erosion=2.0)}) == 2


def rising_face(flip=False):
    """Return a 20 x 30 face rising from the table, 4 mm a row, its two bottom rows below 5 mm.

    ``flip``: the image upside down (the face rises towards the bottom of the image).
    """
    depth = np.zeros((60, 80))
    mask = np.zeros((60, 80), dtype=bool)
    mask[20:40, 20:50], depth[20:40, 20:50] = True, 1.0
    height = np.where(mask, (39 - np.arange(60))[:, None] * 0.004 + np.zeros((1, 80)), 0.0)
    if flip:
        depth, mask, height = depth[::-1], mask[::-1], height[::-1]
    return depth, mask, height


def test_top_erosion_erodes_the_far_rim_only():
    depth, mask, height = rising_face()
    model = SensorModel(erosion=1.0, top_erosion=2.0, **EXACT)
    _, keep = model.apply_view(depth, mask, None, height, random_state=0)
    # the top (the row where the height is largest) loses 1 + 2 rows
    assert not keep[20:23, 22:48].any()
    assert keep[23:38, 21:49].all()
    # the sides lose the one ring of `erosion`, the base rows none
    assert not keep[25:38, 20].any()
    assert not keep[25:38, 49].any()
    assert keep[38:40, 20:50].all()
    # against the erosion alone: exactly two more rows of the top's 28 inner columns
    _, alone = model.set_params(top_erosion=0.0).apply_view(depth, mask, None, height)
    assert keep.sum() <= alone.sum() - 2 * 28
    assert alone[21:23, 21:49].all()
    # the top is where the height grows, whatever the image's orientation
    d2, m2, h2 = rising_face(flip=True)
    _, keep2 = model.set_params(top_erosion=2.0).apply_view(d2, m2, None, h2, random_state=0)
    assert not keep2[37:40, 22:48].any()
    assert keep2[20:22, 20:50].all()
    # no heights, or heights that do not change across the image: no top, the erosion alone
    _, none = model.apply_view(depth, mask, None, None, random_state=0)
    assert none.sum() == 18 * 28
    flat = np.where(mask, 0.05, 0.0)
    _, flat_keep = model.apply_view(depth, mask, None, flat, random_state=0)
    assert flat_keep.sum() == 18 * 28


def test_fractional_top_erosion():
    depth, mask, height = rising_face()
    model = SensorModel(erosion=1.0, top_erosion=0.5, **EXACT)
    lost = []
    for seed in range(8):
        _, keep = model.apply_view(depth, mask, None, height, random_state=seed)
        lost.append(28 - keep[21, 21:49].sum())  # the second row of the top, inner columns
    # the next ring with probability one half: 14 of 28 pixels on average
    assert abs(np.mean(lost) - 14) < 3 * np.sqrt(28 * 0.25 / 8)


def test_default_model_is_the_model_before_top_erosion():
    # what the model made before top_erosion existed: pixels per label and their depth sums (mm)
    # of one frame, and one view's cloud; within a few pixels, not bit for bit, as open3d's ray
    # casting and numpy's vector maths round differently on other processors (the exact checksums
    # of these arrays differ between machines with the code unchanged)
    import open3d as o3d

    from skslice import render_view

    assert SensorModel().top_erosion == 0.0
    assert SensorModel().far_erosion == 0.0
    (frame,), _ = sensor_frames(SensorModel(), n_scenes=1, seed=3)
    labels = frame.labels.ravel()
    count = np.bincount(labels, minlength=6)
    depth_sum = np.bincount(labels, weights=frame.depth.ravel().astype(np.float64), minlength=6)
    expected_count = [287, 105524, 193829, 3674, 1867, 2019]
    expected_sum = [0, 216264502, 200109445, 3528952, 1823408, 2104165]
    np.testing.assert_allclose(count, expected_count, rtol=0.004, atol=2)
    np.testing.assert_allclose(depth_sum, expected_sum, rtol=0.004, atol=2)
    assert (frame.depth[frame.labels == 0] == 0).all()
    box = o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05)
    cloud = render_view(box, 30, 60, noise=SensorModel(), random_state=0)
    assert abs(len(cloud.points) - 3059) <= 12
    np.testing.assert_allclose(cloud.points.mean(axis=0), [-0.00159, 0.00041, 0.97326], atol=2e-4)
    np.testing.assert_allclose(cloud.points.min(axis=0), [-0.06464, -0.05411, 0.925], atol=1e-3)
    np.testing.assert_allclose(cloud.points.max(axis=0), [0.06399, 0.05247, 1.046], atol=1e-3)
    # the development fit differs from the default in top_erosion only
    dev = SensorModel.dev_fit()
    assert dev.top_erosion == 0.04
    assert {k: v for k, v in dev.get_params().items() if k != "top_erosion"} == {
        k: v for k, v in SensorModel().get_params().items() if k != "top_erosion"
    }
    assert SensorModel.dev_fit(erosion=2.0).erosion == 2.0


def receding_face(flip=False):
    """Return a 20 x 30 face 5 cm above the table whose depth grows by 2 mm a row upwards.

    Its far rim is its top row (row 20; ``flip``: the image upside down, the bottom row).
    """
    depth = np.zeros((60, 80))
    mask = np.zeros((60, 80), dtype=bool)
    rows = np.arange(60)[:, None] + np.zeros((1, 80))
    mask[20:40, 20:50] = True
    depth = np.where(mask, 1.0 + 0.002 * (39 - rows), 0.0)
    height = np.where(mask, 0.05, 0.0)
    if flip:
        depth, mask, height = depth[::-1], mask[::-1], height[::-1]
    return depth, mask, height


def test_far_erosion_erodes_the_far_rim_by_its_depth_step():
    depth, mask, height = receding_face()
    # behind the left half of the top, no reading (an unbounded step: weight 1); behind the
    # right half, a surface at the rim's own depth (no step: weight 0)
    background = np.zeros_like(depth)
    background[:, 35:] = 1.0 + 0.002 * 19
    model = SensorModel(erosion=1.0, far_erosion=2.0, **EXACT)
    _, keep = model.apply_view(depth, mask, None, height, random_state=0, background=background)
    # left half: 1 + 2 rows of the top; right half: the one row of `erosion`
    assert not keep[20:23, 22:34].any()
    assert keep[23, 22:34].all()
    assert not keep[20, 36:48].any()
    assert keep[21:39, 36:48].all()
    # the other sides lose the one ring of `erosion` (no base: the face is 5 cm up)
    assert not keep[:, 20].any()
    assert not keep[:, 49].any()
    assert not keep[39].any()
    assert keep[23:39, 21:49].all()
    _, alone = model.set_params(far_erosion=0.0).apply_view(
        depth, mask, None, height, background=background
    )
    assert alone.sum() == 18 * 28
    # exactly two more rows of the left half's far rim: its columns 21..34 (14)
    assert alone.sum() - keep.sum() == 2 * 14
    # the far side is where the depth grows, whatever the image's orientation
    d2, m2, h2 = receding_face(flip=True)
    _, keep2 = model.set_params(far_erosion=2.0).apply_view(
        d2, m2, None, h2, random_state=0, background=background[::-1]
    )
    assert not keep2[37:40, 22:34].any()
    assert keep2[36, 22:34].all()
    assert not keep2[39, 36:48].any()
    assert keep2[21:39, 36:48].all()
    # no background known: every step unbounded, the whole top loses three rows
    _, none = model.apply_view(depth, mask, None, height, random_state=0)
    assert not none[20:23, 22:48].any()
    assert none[23, 22:48].all()
    # a depth that does not change across the image has no far rim: the erosion alone
    flat = np.where(mask, 1.0, 0.0)
    _, flat_keep = model.apply_view(flat, mask, None, height, random_state=0)
    assert flat_keep.sum() == 18 * 28


def test_far_erosion_step_weight():
    depth, mask, height = receding_face()
    # a step of FAR_STEP * ln 4 behind the whole top: weight 3/4, 1 + 2 * 0.75 = 2.5 rows
    background = np.where(mask, 0.0, 1.0 + 0.002 * 19 + 0.02 * np.log(4.0))
    model = SensorModel(erosion=1.0, far_erosion=2.0, **EXACT)
    lost = []
    for seed in range(8):
        _, keep = model.apply_view(
            depth, mask, None, height, random_state=seed, background=background
        )
        assert not keep[20:22, 22:48].any()
        assert keep[23, 22:48].all()
        lost.append(26 - keep[22, 22:48].sum())
    # the third row with probability one half: 13 of 26 pixels on average
    assert abs(np.mean(lost) - 13) < 3 * np.sqrt(26 * 0.25 / 8)


def test_far_erosion_in_a_view_steps_to_the_table_plane():
    # through __call__ the background of a view is the table plane along each ray
    Ks = Intrinsics(fx=200.0, fy=200.0, cx=39.5, cy=29.5, width=80, height=60)
    n = np.array([0.0, -0.6, -0.8])  # a tilted table: up (towards the camera) is -z, -y
    plane = TablePlane(n, 0.83, 0, 0.83, 0.0, 0.0)  # 3-4 cm behind the face's top row
    depth, mask, _ = receding_face()
    rays = Ks.pixel_rays()
    model = SensorModel(erosion=1.0, far_erosion=1.0, **EXACT)
    _, keep = model(depth, mask, plane=plane, intrinsics=Ks, random_state=0)
    table = -0.83 / (rays @ n)  # the depth where each ray meets n . p + 0.83 = 0
    height = plane.distance(rays * depth[..., None])
    _, ref = model.apply_view(
        depth, mask, None, height, random_state=0, background=np.where(table > 0, table, 0.0)
    )
    assert np.array_equal(keep, ref)
    _, unknown = model.apply_view(depth, mask, None, height, random_state=0)
    # the steps to the plane are finite (weights below 1): fewer than the two full rows go
    assert unknown.sum() < keep.sum()
    assert not unknown[20:22, 22:48].any()


def test_far_erosion_zero_is_the_model_without_it():
    depth, labels, normals, plane, Ks = flat_frame()
    # the box's face recedes upwards: its top row (row 20) is its far rim, 5 cm before the table
    depth[20:40, 20:50] = 0.95 - 0.002 * (np.arange(20, 40) - 20)[:, None]
    kw = dict(normals=normals, plane=plane, intrinsics=Ks, random_state=5)
    base = SensorModel().apply_frame(depth, labels, **kw)
    off = SensorModel(far_erosion=0.0).apply_frame(depth, labels, **kw)
    on = SensorModel(far_erosion=2.0).apply_frame(depth, labels, **kw)
    assert all(np.array_equal(a, b) for a, b in zip(base, off))
    assert (on[1] == 3).sum() < (base[1] == 3).sum()
    # in a frame the step is to the frame's own depth outside the instance: the table 5 cm
    # behind the far rim (weight 0.92, 0.8 + 1.84 rows), the pixels eroded become table
    lost = (base[1] == 3) & (on[1] != 3)
    assert lost.any()
    assert np.all(on[1][lost] == 2)
    assert np.all(np.nonzero(lost)[0] <= 22)


@pytest.mark.slow
def test_fit_recovers_a_known_far_erosion():
    true = {**TRUE, "top_erosion": 0.0, "far_erosion": 2.0}
    frames, mesh_dict = sensor_frames(SensorModel(**true))
    p = SensorModel().fit(frames, mesh_dict, n_yaw=8, max_poses=3).params_
    frames0, _ = sensor_frames(SensorModel(**{**true, "far_erosion": 0.0}))
    p0 = SensorModel().fit(frames0, mesh_dict, n_yaw=8, max_poses=3).params_
    # an underestimate (1.39 for 2): registration error moves real pixels just outside the
    # render, and the shallow steps' bins are few pixels
    assert abs(p["far_erosion"] - 2.0) < 0.7
    # a model with the far erosion on fits its band through it: the true band again
    p_on = SensorModel(far_erosion=1.0).fit(frames, mesh_dict, n_yaw=8, max_poses=3).params_
    assert p_on["far_erosion"] == p["far_erosion"]
    assert abs(p_on["table_band"] - true["table_band"]) < 0.003
    assert p0["far_erosion"] < 0.4
    assert abs(p0["erosion"] - true["erosion"]) < 0.7
