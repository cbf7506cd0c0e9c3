"""View normalisation: invariances of the whole descriptor, signs, octant, mirrors, transform.

The sign rule tested (see ViewNormalizer): the box's z axis points away from
the camera (the camera is on the negative-z side), x is oriented so that the
third moment of the points along it is positive (or, for an occluded object,
towards its occluded end), and y = z x x. With that rule the normalised frame
of a view depends only on the view, so a rigid motion of points and camera
together leaves the descriptor unchanged up to rounding (1e-9 relative here).
"""

from __future__ import annotations

import numpy as np
import pytest
from _ycb import partial_view, sample_mesh, ycb_meshes
from scipy.spatial.transform import Rotation

from skslice import ObjectCloud, PersistenceImager, SlicePersistence, Slicer, ViewNormalizer
from skslice._normalize import _rot_y

N_SLICES = 10


def descriptor(clouds, **normalizer) -> np.ndarray:
    norm = ViewNormalizer(**normalizer).transform(clouds)
    dgms = SlicePersistence().transform(Slicer().transform(norm))
    return np.asarray(PersistenceImager(n_slices=N_SLICES).fit(dgms).transform(dgms))


def anisotropic(seed: int, n: int = 3000):
    """Return a skewed, anisotropic cloud (cm to dm) in front of a camera at the origin."""
    rng = np.random.default_rng(seed)
    local = np.column_stack(
        [rng.gamma(2.0, 0.04, n), rng.normal(0, 0.03, n), rng.uniform(0, 0.02, n)]
    )
    R = Rotation.random(random_state=seed).as_matrix()
    return local @ R.T + [0.05, -0.02, 0.9], np.zeros(3)


def views():
    out = [anisotropic(s) for s in range(3)]
    meshes = ycb_meshes()
    for seed, k in enumerate((2, 7, 20)):
        if k < len(meshes):
            pts, nrm = sample_mesh(meshes[k], 8000, seed)
            out.append(partial_view(pts, nrm, np.random.default_rng(seed)))
    return out


VIEWS = views()
IDS = [f"view{i}" for i in range(len(VIEWS))]


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


@pytest.mark.parametrize("view", VIEWS, ids=IDS)
def test_shuffling_points_changes_nothing(view):
    pts, cam = view
    rng = np.random.default_rng(0)
    perm = rng.permutation(pts.shape[0])
    boundary = pts[:, 0] > np.quantile(pts[:, 0], 0.9)
    a = descriptor([ObjectCloud(pts, camera=cam, boundary=boundary)])
    b = descriptor([ObjectCloud(pts[perm], camera=cam, boundary=boundary[perm])])
    assert np.array_equal(a, b)
    na = ViewNormalizer().transform([ObjectCloud(pts, camera=cam)])[0]
    nb = ViewNormalizer().transform([ObjectCloud(pts[perm], camera=cam)])[0]
    assert np.array_equal(na.transform, nb.transform)
    assert np.array_equal(na.points[perm], nb.points)


@pytest.mark.parametrize("view", VIEWS, ids=IDS)
def test_translation_changes_nothing(view):
    pts, cam = view
    a = descriptor([ObjectCloud(pts, camera=cam)])
    shift = np.array([0.7, -1.3, 2.1])
    b = descriptor([ObjectCloud(pts + shift, camera=cam + shift)])
    assert a.max() > 0
    assert _rel(b, a) < 1e-9


@pytest.mark.parametrize("view", VIEWS, ids=IDS)
@pytest.mark.parametrize("rot_seed", [1, 2])
def test_rigid_rotation_gives_the_same_descriptor(view, rot_seed):
    pts, cam = view
    R = Rotation.random(random_state=rot_seed).as_matrix()
    a = descriptor([ObjectCloud(pts, camera=cam)])
    b = descriptor([ObjectCloud(pts @ R.T, camera=R @ cam)])
    assert _rel(b, a) < 1e-9
    na = ViewNormalizer().transform([ObjectCloud(pts, camera=cam)])[0]
    nb = ViewNormalizer().transform([ObjectCloud(pts @ R.T, camera=R @ cam)])[0]
    np.testing.assert_allclose(nb.points, na.points, rtol=0, atol=1e-9)
    np.testing.assert_allclose(nb.box_extent, na.box_extent, rtol=1e-9)
    assert nb.viewed_face == na.viewed_face


@pytest.mark.parametrize("view", VIEWS, ids=IDS)
def test_camera_on_negative_z_side_and_first_octant(view):
    pts, cam = view
    out = ViewNormalizer(alpha=0.0).transform([ObjectCloud(pts, camera=cam)])[0]
    # before the alpha rotation the camera is on the box's negative-z side
    assert out.camera[2] < out.points[:, 2].mean()
    assert out.camera[2] < 0.0  # a view of an object seen from outside: below the box
    for alpha in (0.0, 45.0, -30.0):
        q = ViewNormalizer(alpha=alpha).transform([ObjectCloud(pts, camera=cam)])[0].points
        assert (q >= 0).all()
        np.testing.assert_array_equal(q.min(axis=0), 0.0)
    # axes ordered by the variance of the points along them: x largest, z smallest
    var = out.points.var(axis=0)
    assert var[0] >= var[1] >= var[2]


def test_flat_plate_seen_from_the_front():
    rng = np.random.default_rng(3)
    pts = np.column_stack(
        [rng.uniform(-0.1, 0.1, 2000), rng.uniform(-0.05, 0.05, 2000), np.full(2000, 1.0)]
    )
    out = ViewNormalizer(alpha=0.0).transform([ObjectCloud(pts)])[0]
    assert out.viewed_face == 2
    np.testing.assert_allclose(out.camera[2], -1.0, atol=1e-12)
    np.testing.assert_allclose(out.points[:, 2], 0.0, atol=1e-12)
    # the default box spans the central 96 % of a uniform side
    np.testing.assert_allclose(out.box_extent[:2], [0.192, 0.096], atol=2e-3)
    whole = ViewNormalizer(alpha=0.0, extent_quantile=0).transform([ObjectCloud(pts)])[0]
    np.testing.assert_allclose(whole.box_extent[:2], [0.2, 0.1], atol=2e-3)
    np.testing.assert_array_equal(whole.points, out.points)


def _plate_with_strays(rng, n_strays):
    """Return a 20 x 10 cm plate 2 cm thick and ``n_strays`` points up to 15 cm behind it."""
    plate = rng.uniform(size=(3000, 3)) * [0.2, 0.1, 0.02] + [0.0, 0.0, 1.0]
    strays = np.column_stack(
        [
            rng.uniform(0, 0.2, n_strays),
            rng.uniform(0, 0.1, n_strays),
            1.0 + rng.uniform(0.05, 0.15, n_strays),
        ]
    )
    return np.vstack([plate, strays])


def test_quantile_box_ignores_stray_points():
    # 20 stray points (0.7 %: a neighbour's rim labelled as the object) stretch the
    # extreme box's thin side about 7 times; the default quantile box keeps 0.96 x 2 cm
    rng = np.random.default_rng(4)
    pts = _plate_with_strays(rng, 20)
    box = ViewNormalizer().transform([ObjectCloud(pts)])[0].box_extent
    whole = ViewNormalizer(extent_quantile=0).transform([ObjectCloud(pts)])[0].box_extent
    assert whole[2] > 0.1
    np.testing.assert_allclose(box, [0.192, 0.096, 0.0192], rtol=0.03)
    # the extent of one cloud does not depend on the batch or the point order
    other = ObjectCloud(rng.normal(size=(500, 3)) * 0.05 + [0, 0, 1])
    perm = rng.permutation(len(pts))
    batch = ViewNormalizer().transform([other, ObjectCloud(pts[perm]), other])
    np.testing.assert_array_equal(batch[1].box_extent, box)


def test_quantile_box_reference():
    # the extents are the quantile ranges of the points along the principal axes
    rng = np.random.default_rng(5)
    pts = _plate_with_strays(rng, 40) @ np.linalg.qr(rng.normal(size=(3, 3)))[0]
    for q in (0.01, 0.05):
        box = ViewNormalizer(extent_quantile=q).transform([ObjectCloud(pts)])[0].box_extent
        c = pts - pts.mean(axis=0)
        axes = np.linalg.eigh(np.cov(c.T))[1][:, ::-1]
        lo, hi = np.quantile(c @ axes, [q, 1 - q], axis=0)
        np.testing.assert_allclose(box, hi - lo, rtol=1e-9)


def test_extent_quantile_of_an_older_normalizer():
    # a normalizer unpickled from before the parameter measured the extreme box
    state = ViewNormalizer().__getstate__()
    del state["extent_quantile"]
    old = ViewNormalizer.__new__(ViewNormalizer)
    old.__setstate__(state)
    assert old.get_params()["extent_quantile"] == 0.0


@pytest.mark.parametrize("end", ["low", "high"])
def test_occluded_end_goes_to_the_last_slices(end):
    pts, cam = anisotropic(5)
    # the ends along the cloud's longest axis
    centred = pts - pts.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    s = centred @ axis
    boundary = s < np.quantile(s, 0.05) if end == "low" else s > np.quantile(s, 0.95)
    cloud = ObjectCloud(pts, camera=cam, boundary=boundary)
    assert cloud.occluded
    out = ViewNormalizer().transform([cloud])[0]
    sliced = Slicer().transform([out])[0]
    idx = np.floor(out.points[:, 2] / 0.04).astype(int)
    n = sliced.n_slices
    # the boundary points lie in the upper slices, above 90 % of the other points,
    # and the last slice holds boundary points
    assert idx[boundary].max() == n - 1
    assert np.median(idx[boundary]) >= np.quantile(idx[~boundary], 0.9)
    # and in the normalised frame before alpha, at the +x end
    flat = ViewNormalizer(alpha=0.0).transform([cloud])[0].points
    assert flat[boundary, 0].min() > np.quantile(flat[:, 0], 0.8)
    # not occluded: the boundary flags are not used
    free = ObjectCloud(pts, camera=cam, boundary=boundary, occluded=False)
    ref = ViewNormalizer().transform([ObjectCloud(pts, camera=cam)])[0]
    assert np.array_equal(ViewNormalizer().transform([free])[0].points, ref.points)


@pytest.mark.parametrize(("mirror", "flip"), [(1, [-1, 1, 1]), (2, [1, -1, 1]), (3, [-1, -1, 1])])
def test_mirror_mirrors_the_cloud(mirror, flip):
    pts, cam = anisotropic(7)
    base = ViewNormalizer(alpha=0.0).transform([ObjectCloud(pts, camera=cam)])[0]
    m = ViewNormalizer(alpha=0.0).transform([ObjectCloud(pts, camera=cam, mirror=mirror)])[0]
    expect = base.points * flip
    expect = expect - expect.min(axis=0)
    np.testing.assert_allclose(m.points, expect, rtol=0, atol=1e-12)
    # one flip is a mirror, two flips a turn by pi about z
    assert np.sign(np.linalg.det(m.transform[:3, :3])) == np.prod(flip)
    # the alpha rotation comes after the mirror
    m45 = ViewNormalizer().transform([ObjectCloud(pts, camera=cam, mirror=mirror)])[0]
    rot = m.points @ _rot_y(45.0).T
    np.testing.assert_allclose(m45.points, rot - rot.min(axis=0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("mirror", [0, 1, 3])
@pytest.mark.parametrize("scale", [1.0, 2.5])
@pytest.mark.parametrize("bounding_box", ["pca", "minimal"])
def test_transform_maps_input_points_to_output(mirror, scale, bounding_box):
    pts, _ = anisotropic(11, n=800)
    cam = np.array([0.1, 0.2, -0.3])
    cloud = ObjectCloud(pts, camera=cam, mirror=mirror)
    out = ViewNormalizer(scale=scale, bounding_box=bounding_box).transform([cloud])[0]
    T = out.transform
    assert T.shape == (4, 4)
    assert np.array_equal(T[3], [0, 0, 0, 1])
    homo = np.column_stack([pts, np.ones(len(pts))]) @ T.T
    np.testing.assert_allclose(homo[:, :3], out.points, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ cam + T[:3, 3], out.camera, rtol=0, atol=1e-12)
    # linear part: scale times an orthogonal matrix
    A = T[:3, :3] / scale
    np.testing.assert_allclose(A @ A.T, np.eye(3), atol=1e-12)


def test_minimal_box_is_not_larger_than_pca_box():
    rng = np.random.default_rng(4)
    local = rng.uniform(size=(4000, 3)) * [0.2, 0.12, 0.05]
    local = local[local[:, 0] + local[:, 1] < 0.25]  # a box with a corner cut off
    R = Rotation.random(random_state=4).as_matrix()
    pts = local @ R.T + [0, 0, 1]
    pca = ViewNormalizer().transform([pts])[0]
    mini = ViewNormalizer(bounding_box="minimal").transform([pts])[0]
    assert np.prod(mini.box_extent) <= np.prod(pca.box_extent) * (1 + 1e-9)
    assert (mini.points >= 0).all()
    assert mini.box_extent[0] >= mini.box_extent[1] >= mini.box_extent[2] * 0.999


@pytest.mark.parametrize(
    "pts",
    [
        np.column_stack([np.linspace(0, 0.2, 50), np.linspace(0, 0.1, 50) ** 2, np.ones(50)]),
        np.column_stack([np.linspace(0, 0.2, 30), np.zeros(30), np.ones(30)]),  # collinear
        np.array([[0.0, 0.0, 1.0]] * 3),  # one point repeated
        np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0], [0.0, 0.1, 1.0]]),
    ],
    ids=["flat", "collinear", "repeated", "three"],
)
def test_minimal_box_falls_back_on_flat_clouds(pts):
    pca = ViewNormalizer(bounding_box="minimal").transform([pts])[0]
    ref = ViewNormalizer().transform([pts])[0]
    assert np.isfinite(pca.points).all()
    assert np.isfinite(pca.transform).all()
    assert np.array_equal(pca.points, ref.points)


def test_view_information_fields():
    pts, cam = anisotropic(2)
    out = ViewNormalizer().transform([ObjectCloud(pts, camera=cam, view_set="top")])[0]
    assert out.view_set == "top"
    assert out.viewed_face in (0, 1, 2)
    ex, ey, ez = out.box_extent
    np.testing.assert_allclose(out.face_areas, [ey * ez, ex * ez, ex * ey])
    assert out.slices is None
    assert out.diagrams is None
