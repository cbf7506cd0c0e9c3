"""Object clouds from a depth frame and its labels; the table plane."""

import numpy as np
import pytest
from _shared import OCID

from skslice import Intrinsics
from skslice.scene import extract_objects, fit_table_plane

OCID_SEQ = OCID / "YCB10" / "table" / "top" / "cuboid" / "seqC"

K = Intrinsics(fx=200.0, fy=200.0, cx=59.5, cy=39.5, width=120, height=80)


def two_boxes():
    """Return a table at 1 m with three boxes.

    A rear box (3) at 0.9 m, a front box (4) at 0.8 m hiding its corner, a third box (5) at
    0.95 m cut by the right image border.
    """
    depth = np.full((80, 120), 1000, dtype=np.uint16)
    labels = np.full((80, 120), 2, dtype=np.uint16)
    labels[10:40, 10:60], depth[10:40, 10:60] = 3, 900
    labels[25:60, 35:80], depth[25:60, 35:80] = 4, 800
    labels[20:50, 100:120], depth[20:50, 100:120] = 5, 950
    return depth, labels


def test_two_boxes_occlusion_and_boundary():
    depth, labels = two_boxes()
    rear, front, cut = extract_objects(depth, labels, K)
    assert [c.instance_id for c in (rear, front, cut)] == [3, 4, 5]
    assert rear.occluded
    assert cut.occluded
    assert not front.occluded
    assert not front.boundary.any()
    # the rear box keeps every visible pixel: 30*50 minus the 15*25 hidden corner
    assert rear.n_points == 30 * 50 - 15 * 25
    # its boundary points lie along the shared border (rows 23..24 or columns 33..34)
    v, u = np.nonzero((labels == 3) & (depth > 0))
    b = rear.boundary
    assert b.sum() > 0
    assert np.all((v[b] >= 23) & (u[b] >= 33))
    # points on the shared border are boundary points, points far from it are not
    assert b[(v == 24) & (u == 45)].all()
    assert b[(v == 30) & (u == 34)].all()
    assert not b[(v == 15) & (u == 15)].any()
    assert not b[(v == 20) & (u == 45)].any()
    # the cut box: boundary along the right image border only
    _vc, uc = np.nonzero(labels == 5)
    assert np.all(uc[cut.boundary] >= 118)
    assert cut.boundary[uc == 119].all()
    # camera frame, metres
    np.testing.assert_allclose(front.points[:, 2], 0.8)
    np.testing.assert_allclose(rear.points[:, 2], 0.9)
    x0 = (35 - K.cx) * 0.8 / K.fx
    assert front.points[:, 0].min() == pytest.approx(x0)


def test_occlusion_survives_eroded_silhouettes_and_dropped_readings():
    # as SensorModel (and real annotation) leave them: the front box's outermost pixels are
    # labelled as the rear box but keep the front box's depth, and readings drop inside it
    depth, labels = two_boxes()
    rim = np.zeros(labels.shape, dtype=bool)
    rim[25, 35:60] = rim[25:40, 35] = True  # the front box's edge inside the rear box
    labels[rim] = 3
    rng = np.random.default_rng(0)
    holes = (labels == 3) & ~rim & (rng.uniform(size=labels.shape) < 0.15)
    labels[holes], depth[holes] = 0, 0
    rear, front, _ = extract_objects(depth, labels, K)
    assert rear.occluded
    assert not front.occluded
    # the rim (0.8 m) is cleaned away; the boundary runs along the front box's border
    np.testing.assert_allclose(rear.points[:, 2], 0.9)
    b = rear.points[rear.boundary]
    u, v = np.rint(b[:, 0] * K.fx / b[:, 2] + K.cx), np.rint(b[:, 1] * K.fy / b[:, 2] + K.cy)
    assert b.shape[0] > 20
    assert np.all((v >= 23) & (u >= 33))


def test_float_metres_equals_uint16_millimetres():
    depth, labels = two_boxes()
    a = extract_objects(depth, labels, K)
    b = extract_objects(depth / 1000.0, labels, K)
    c = extract_objects(depth.astype(np.float32), labels, K, depth_scale=0.001)
    for x, y, z in zip(a, b, c):
        np.testing.assert_allclose(x.points, y.points)
        np.testing.assert_allclose(x.points, z.points, rtol=1e-6)
        assert (x.boundary == y.boundary).all()


def test_side_by_side_at_equal_depth_do_not_occlude():
    depth = np.full((80, 120), 1000, dtype=np.uint16)
    labels = np.full((80, 120), 2, dtype=np.uint16)
    rng = np.random.default_rng(0)
    labels[20:50, 20:60], labels[20:50, 60:100] = 3, 4
    depth[20:50, 20:100] = 900 + rng.integers(-3, 4, (30, 80))
    a, b = extract_objects(depth, labels, K)
    assert not a.occluded
    assert not b.occluded


def test_flying_pixels_removed_without_eating_the_object():
    depth, labels = two_boxes()
    labels[labels == 5] = 2
    depth[labels == 2] = 1000
    # flying pixels: a column right of the front box takes the label 4 with depths between
    # the box and the table
    labels[25:60, 80] = 4
    depth[25:60, 80] = np.linspace(850, 950, 35).astype(np.uint16)
    # and one stray pixel far behind
    labels[70, 5], depth[70, 5] = 4, 1500
    front = extract_objects(depth, labels, K)[1]
    assert front.n_points == 35 * 45  # exactly the box, nothing eaten
    np.testing.assert_allclose(front.points[:, 2], 0.8)


def test_depth_outlier_cluster_removed():
    depth, labels = two_boxes()
    # a patch of label-4 pixels bleeding onto the far background, connected to the box
    labels[60:70, 40:80], depth[60:70, 40:80] = 4, 1400
    front = extract_objects(depth, labels, K)[1]
    assert front.points[:, 2].max() == pytest.approx(0.8)
    assert front.n_points == 35 * 45


def test_grazed_object_has_boundary_points_but_is_not_occluded():
    depth = np.full((80, 120), 1000, dtype=np.uint16)
    labels = np.full((80, 120), 2, dtype=np.uint16)
    labels[10:40, 10:60], depth[10:40, 10:60] = 3, 900
    labels[38:46, 55:63], depth[38:46, 55:63] = 4, 800  # a small box hiding a 2x5 corner
    rear = extract_objects(depth, labels, K)[0]
    assert rear.boundary.sum() > 0
    assert not rear.occluded
    assert extract_objects(depth, labels, K, min_boundary_fraction=0.0)[0].occluded


def test_small_instance_skipped_with_warning():
    depth, labels = two_boxes()
    labels[75:78, 5:8], depth[75:78, 5:8] = 9, 900
    with pytest.warns(UserWarning, match="instance 9"):
        clouds = extract_objects(depth, labels, K)
    assert [c.instance_id for c in clouds] == [3, 4, 5]
    assert all(c.n_points > 0 for c in clouds)


def test_no_depth_instance_skipped():
    depth, labels = two_boxes()
    depth[labels == 5] = 0
    with pytest.warns(UserWarning, match="instance 5: only 0 pixels"):
        clouds = extract_objects(depth, labels, K)
    assert [c.instance_id for c in clouds] == [3, 4]


def test_ignore_labels():
    depth, labels = two_boxes()
    ids = [c.instance_id for c in extract_objects(depth, labels, K, ignore=(0, 1))]
    assert ids == [2, 3, 4, 5]  # floor-scene convention: the "table" label 2 is an object


@pytest.mark.parametrize(
    ("depth", "labels", "exc", "match"),
    [
        (np.zeros((80, 120, 3)), np.zeros((80, 120), int), ValueError, "2-D"),
        (np.zeros((80, 120)), np.zeros((80, 100), int), ValueError, "labels have shape"),
        (np.zeros((80, 120)), np.full((80, 120), 0.5), TypeError, "integer"),
        (np.zeros((80, 120), dtype=object), np.zeros((80, 120), int), TypeError, "numbers"),
        ("depth.png", np.zeros((80, 120), int), TypeError, "depth"),
        (np.zeros((40, 60)), np.zeros((40, 60), int), ValueError, "intrinsics"),
    ],
)
def test_bad_input(depth, labels, exc, match):
    with pytest.raises(exc, match=match):
        extract_objects(depth, labels, K)


def test_bad_parameters():
    depth, labels = two_boxes()
    with pytest.raises(ValueError, match="depth_scale"):
        extract_objects(depth, labels, K, depth_scale=-1.0)
    with pytest.raises(ValueError, match="min_points"):
        extract_objects(depth, labels, K, min_points=-3)
    with pytest.raises(TypeError, match="intrinsics"):
        extract_objects(depth, labels, (200, 200, 60, 40))


def test_millimetres_as_metres_warns():
    depth, labels = two_boxes()
    with pytest.warns(UserWarning, match="millimetres"):
        extract_objects(depth.astype(float), labels, K)


def test_table_plane_synthetic():
    # a plane seen at 30 degrees from its normal, camera 1 m above it
    tilt = np.radians(30)
    n = np.array([0.0, -np.sin(tilt), -np.cos(tilt)])  # towards the camera
    rays = K.pixel_rays()
    t = -1.0 / (rays @ n)  # n.p + 1 = 0
    depth = np.where(t > 0, t, 0.0)
    plane = fit_table_plane(depth, intrinsics=K)
    assert plane.height == pytest.approx(1.0, abs=1e-9)
    assert plane.tilt == pytest.approx(30.0, abs=1e-6)
    np.testing.assert_allclose(plane.normal, n, atol=1e-9)
    assert plane.rms < 1e-9
    assert plane.n_inliers == depth.size


def test_table_plane_bad_input():
    depth, labels = two_boxes()
    with pytest.raises(ValueError, match="label 7"):
        fit_table_plane(depth, labels, K, table_label=7)


def _ocid_frames():
    if not OCID_SEQ.is_dir():
        pytest.skip(f"the OCID frames are not available ({OCID_SEQ} is absent)")
    from skslice.datasets._ocid import read_png

    stems = sorted(p.stem for p in (OCID_SEQ / "depth").glob("*.png"))
    for stem in stems:
        yield (
            stem,
            read_png(OCID_SEQ / "depth" / f"{stem}.png"),
            read_png(OCID_SEQ / "label" / f"{stem}.png", "label"),
        )


def test_table_plane_on_real_frames():
    for _, depth, labels in _ocid_frames():
        plane = fit_table_plane(depth, labels)
        assert plane.height == pytest.approx(1.035, abs=0.005)
        assert plane.tilt == pytest.approx(29.0, abs=1.0)
        assert 0.002 < plane.rms < 0.004
        # the whole frame without labels finds the same dominant plane
    whole = fit_table_plane(depth)
    assert whole.height == pytest.approx(1.035, abs=0.01)


def test_real_frames_objects_and_occlusion():
    import csv

    frames = list(_ocid_frames())
    ann = {}
    with open(OCID / "annotations.tsv", newline="") as fh:
        for row in csv.DictReader(fh, delimiter="\t"):
            ann[(row["frame"], int(row["label_id"]))] = row["occlusion"]
    agree = total = 0
    for stem, depth, labels in frames:
        clouds = extract_objects(depth, labels)
        ids = sorted(int(i) for i in np.unique(labels) if i > 2)
        assert [c.instance_id for c in clouds] == ids
        for c in clouds:
            mask_px = int((labels == c.instance_id).sum())
            # cleaning removes next to nothing from real objects (no erosion)
            assert c.n_points >= 0.99 * mask_px
            # camera frame: objects between 0.9 and 1.2 m in front of the camera
            assert 0.85 < np.median(c.points[:, 2]) < 1.2
            if (stem, c.instance_id) in ann:
                total += 1
                agree += c.occluded == (ann[(stem, c.instance_id)] != "none")
    assert total == 24
    assert agree / total >= 0.9
