"""Table-top segmentation from depth alone (segment_tabletop) and its scoring (match_segments)."""

from __future__ import annotations

import numpy as np
import pytest

from skslice import Intrinsics
from skslice.scene import match_segments, segment_tabletop

# an OCID-like camera on a small image: 1.75 mm per pixel at 1 m
K = Intrinsics(fx=570.3, fy=570.3, cx=79.5, cy=59.5, width=160, height=120)


def _table(height: float = 1.0, tilt_deg: float = 0.0) -> np.ndarray:
    """Depth (metres) of a plane ``height`` below the camera, tilted about the x axis."""
    rays = K.pixel_rays()
    t = np.radians(tilt_deg)
    n = np.array([0.0, np.sin(t), -np.cos(t)])  # plane n @ p + height = 0
    return -height / (rays @ n)


def _box(depth: np.ndarray, rows: slice, cols: slice, z: float) -> np.ndarray:
    out = depth.copy()
    out[rows, cols] = z
    return out


def test_boxes_on_a_flat_table_are_found_exactly():
    depth = _box(_table(), slice(20, 50), slice(20, 60), 0.9)
    depth = _box(depth, slice(60, 100), slice(90, 140), 0.95)
    labels = segment_tabletop(depth, K)
    assert labels.dtype == np.uint16
    assert labels.shape == depth.shape
    assert sorted(np.unique(labels).tolist()) == [2, 3, 4]
    # ids in raster order, every pixel of each box and nothing else
    np.testing.assert_array_equal(
        np.argwhere(labels == 3),
        np.argwhere(np.pad(np.ones((30, 40), bool), ((20, 70), (20, 100)))),
    )
    assert int((labels == 4).sum()) == 40 * 50


def test_depth_jump_separates_objects_touching_in_the_image():
    depth = _box(_table(), slice(30, 70), slice(30, 80), 0.85)
    depth = _box(depth, slice(30, 70), slice(80, 130), 0.93)  # touching, 8 cm further
    labels = segment_tabletop(depth, K)
    assert len(np.unique(labels[labels >= 3])) == 2
    assert np.all(labels[30:70, 30:80] == labels[40, 40])
    assert np.all(labels[30:70, 80:130] == labels[40, 100])


def test_concave_crease_separates_objects_at_equal_depth():
    depth = _table()
    cols = np.arange(40, 121)
    # two faces meeting in a valley at column 80, 2 mm deeper per pixel towards it: the
    # valley pixel lies 4 mm behind the lines 2 pixels to either side
    depth[30:90, 40:121] = 0.88 + 0.002 * (40 - np.abs(cols - 80))[None, :]
    with_creases = segment_tabletop(depth, K)
    without = segment_tabletop(depth, K, crease_depth=None)
    assert len(np.unique(without[without >= 3])) == 1
    assert len(np.unique(with_creases[with_creases >= 3])) == 2
    left, right = with_creases[60, 50], with_creases[60, 110]
    assert left != right
    assert left >= 3
    assert right >= 3
    # the crease pixels are given back to the two objects
    assert np.isin(with_creases[30:90, 40:121], [left, right]).mean() > 0.97


def test_sphere_is_not_cut_by_the_crease_test():
    depth = _table()
    v, u = np.mgrid[0:120, 0:160]
    r2 = (u - 80.0) ** 2 + (v - 60.0) ** 2
    ball = r2 < 30**2
    depth[ball] = 0.95 - np.sqrt(30.0**2 - r2[ball]) / 570.3 * 0.95
    labels = segment_tabletop(depth, K)
    assert len(np.unique(labels[labels >= 3])) == 1
    assert (labels[ball] >= 3).mean() > 0.95


def test_tilted_camera_and_float_metres_or_integer_millimetres_agree():
    depth = _box(_table(1.0, 30.0), slice(40, 80), slice(50, 110), 0.0)
    table = _table(1.0, 30.0)
    depth[40:80, 50:110] = table[40:80, 50:110] - 0.08  # a slab 8 cm closer
    a = segment_tabletop(depth, K)
    b = segment_tabletop(np.round(depth * 1000).astype(np.uint16), K)
    assert np.all(a[40:80, 50:110] == 3)
    assert np.array_equal(a >= 3, b >= 3)


def test_floor_dominant_frame_still_finds_the_table():
    # a table 1 m below covering the middle third, the floor 0.75 m further everywhere else
    depth = _table(1.75)
    depth[:, 55:105] = _table(1.0)[:, 55:105]
    depth[50:70, 65:95] = 0.9
    labels = segment_tabletop(depth, K, min_pixels=100)
    assert np.all(labels[:, :55] == 1)
    assert np.all(labels[:, 105:] == 1)
    assert np.all(labels[50:70, 65:95] == 3)
    assert int((labels == 2).sum()) == 120 * 50 - 20 * 30


def test_things_beyond_the_table_are_background():
    t = np.radians(30.0)
    n = np.array([0.0, np.sin(t), -np.cos(t)])  # the table plane n @ p + 1 = 0, 1 m below
    rays = K.pixel_rays()
    depth = -1.0 / (rays @ n)
    edge = rays[30, 80] * depth[30, 80]  # the table's far edge: rows 0-29 see beyond it
    away = np.array([0.0, -np.cos(t), -np.sin(t)])  # along the table, away from the camera
    wall = (edge + 0.1 * away) @ away / (rays[:30] @ away)  # a wall 10 cm beyond the edge
    depth[:30] = wall
    assert np.all(depth[:30] * (rays[:30] @ n) + 1.0 > 0.02)  # the wall rises above the table
    depth[70:100, 60:100] -= 0.1  # an object on the table
    labels = segment_tabletop(depth, K)
    assert np.all(labels[:30] == 1)
    assert np.all(labels[70:100, 60:100] == 3)
    assert sorted(np.unique(labels).tolist()) == [1, 2, 3]


def test_deterministic_and_dbscan_agrees_on_separated_objects():
    rng = np.random.default_rng(0)
    depth = _box(_table(), slice(20, 50), slice(20, 60), 0.9)
    depth = _box(depth, slice(60, 100), slice(90, 140), 0.95)
    depth = depth + rng.normal(0, 0.001, depth.shape)
    a = segment_tabletop(depth, K)
    np.testing.assert_array_equal(a, segment_tabletop(depth, K))
    d = segment_tabletop(depth, K, method="dbscan")
    for lab in (3, 4):
        assert np.mean(d[a == lab] == d[a == lab][0]) > 0.99


def test_no_depth_gives_an_empty_result():
    labels = segment_tabletop(np.zeros((120, 160), np.uint16), K)
    assert labels.shape == (120, 160)
    assert not labels.any()


def test_empty_table_gives_no_objects():
    labels = segment_tabletop(_table(1.0, 20.0), K)
    assert set(np.unique(labels).tolist()) <= {1, 2}
    assert (labels == 2).mean() > 0.99


@pytest.mark.parametrize(
    "depth",
    [
        np.random.default_rng(0).uniform(0.5, 3.0, (120, 160)),  # no plane
        np.pad(np.ones((10, 10)), ((0, 110), (0, 150))),  # a few pixels only
    ],
)
def test_no_table_in_view_is_a_clear_error(depth):
    with pytest.raises(ValueError, match="no table in view"):
        segment_tabletop(depth, K)


def test_bad_input_and_parameters():
    depth = _table()
    with pytest.raises(ValueError, match="2-D image"):
        segment_tabletop(np.zeros((120, 160, 3)), K)
    with pytest.raises(ValueError, match="intrinsics describe"):
        segment_tabletop(np.ones((10, 10)), K)
    with pytest.raises(TypeError, match="numbers"):
        segment_tabletop(np.full((120, 160), "a"), K)
    with pytest.raises(ValueError, match="method"):
        segment_tabletop(depth, K, method="watershed")
    with pytest.raises(ValueError, match="min_height must be a positive"):
        segment_tabletop(depth, K, min_height=-0.01)
    with pytest.raises(ValueError, match="max_height"):
        segment_tabletop(depth, K, min_height=0.2, max_height=0.1)
    with pytest.raises(ValueError, match="min_pixels must be a positive integer"):
        segment_tabletop(depth, K, min_pixels=2.5)
    nan = depth.copy()
    nan[:5] = np.nan  # non-finite depth is no reading
    assert np.all(segment_tabletop(nan, K)[:5] == 0)


def test_cluttered_synthetic_scenes_match_their_exact_labels():
    import open3d as o3d

    from skslice.datasets import make_cluttered_scenes

    meshes = {
        "box": o3d.geometry.TriangleMesh.create_box(0.08, 0.05, 0.1),
        "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.11, resolution=40),
        "slab": o3d.geometry.TriangleMesh.create_box(0.12, 0.09, 0.04),
    }
    scenes = make_cluttered_scenes(meshes, 6, n_objects=(2, 4), random_state=0)
    found = total = 0
    for sc in scenes:
        seg = segment_tabletop(sc.depth, sc.intrinsics)
        by_id = {m["id"]: m for m in match_segments(seg, sc.labels.astype(np.int64))}
        for o in sc.objects:
            if o.hidden_fraction <= 0.3 and o.label_id in by_id:
                total += 1
                found += by_id[o.label_id]["iou"] >= 0.7
    assert total >= 12
    assert found / total >= 0.9


def test_real_ocid_frames(ocid_root):
    from skslice.datasets import read_ocid

    frames = list(read_ocid(ocid_root))
    empty = next(f for f in frames if not f.instance_ids)
    seg = segment_tabletop(empty.depth)
    assert not (seg >= 3).any()
    assert (seg[empty.labels == 2] == 2).mean() > 0.99
    ious = [
        m["iou"]
        for f in frames
        for m in match_segments(segment_tabletop(f.depth), f.labels.astype(np.int64))
    ]
    assert len(ious) == 34
    # a regression floor under the measured figure (see benchmarks/bench_segmentation.py)
    assert np.mean(np.array(ious) >= 0.7) >= 0.9


def test_match_segments_counts_merges_and_splits():
    truth = np.array([[3, 3, 3, 3, 2, 4, 4, 4, 4, 1, 5, 5, 5, 5, 5]])
    found = np.array([[6, 6, 6, 6, 2, 6, 6, 6, 6, 1, 7, 7, 7, 8, 8]])
    m = {r["id"]: r for r in match_segments(found, truth)}
    assert m[3]["merged"]
    assert m[4]["merged"]
    assert not m[5]["merged"]
    assert m[3]["segment"] == 6
    assert m[4]["segment"] is None
    assert m[4]["iou"] == 0.0
    assert m[3]["iou"] == pytest.approx(4 / 8)
    assert m[5]["split"]
    assert m[5]["segment"] == 7
    assert m[5]["iou"] == pytest.approx(3 / 5)
    assert [r["pixels"] for r in m.values()] == [4, 4, 5]
    # perfect segmentation, other ids
    perfect = np.where(truth >= 3, truth + 10, truth)
    assert all(
        r["iou"] == 1.0 and not r["merged"] and not r["split"]
        for r in match_segments(perfect, truth)
    )
    assert match_segments(truth, np.ones_like(truth)) == []


def test_match_segments_bad_input():
    with pytest.raises(ValueError, match="one shape"):
        match_segments(np.zeros((2, 2), int), np.zeros((2, 3), int))
    with pytest.raises(TypeError, match="integer labels"):
        match_segments(np.zeros((2, 2)), np.zeros((2, 2), int))
    with pytest.raises(ValueError, match="split_share"):
        match_segments(np.zeros((2, 2), int), np.zeros((2, 2), int), split_share=0.8)


def _flush_boxes(rng: np.random.Generator, sigma: float) -> np.ndarray:
    """Two boxes 12 cm tall standing flush side by side, columns 50-79 and 80-109.

    Their rounded top edges leave a groove along the seam: 3 mm deep over most of
    it and 10 mm deep over its first 8 rows, where the boxes' corners meet (as
    between the two boxes standing flush in OCID's seq C).
    """
    depth = _table()
    depth[40:80, 50:110] = 0.88
    groove = np.array([0.0015, 0.003, 0.003, 0.0015])
    depth[40:80, 78:82] += groove
    depth[40:48, 78:82] += 0.007 * groove / 0.003
    return depth + rng.normal(0, sigma, depth.shape)


def test_boxes_standing_flush_are_split_at_the_groove():
    depth = _flush_boxes(np.random.default_rng(1), 0.0005)
    labels = segment_tabletop(depth, K)
    without = segment_tabletop(depth, K, crease_depth=None)
    assert len(np.unique(without[without >= 3])) == 1  # connected in 3-D without the test
    left, right = labels[60, 60], labels[60, 100]
    assert left >= 3
    assert right >= 3
    assert left != right
    assert sorted(np.unique(labels[labels >= 3]).tolist()) == sorted([left, right])
    truth = np.zeros_like(labels, dtype=np.int64)
    truth[40:80, 50:80], truth[40:80, 80:110] = 3, 4
    ious = [m["iou"] for m in match_segments(labels, truth)]
    assert min(ious) > 0.9


def test_single_box_with_a_shallow_groove_or_noise_stays_whole():
    rng = np.random.default_rng(2)
    # the shallow part of the groove alone, without a deep end: not a crease
    depth = _table()
    depth[40:80, 50:110] = 0.88
    depth[40:80, 78:82] += [0.0015, 0.003, 0.003, 0.0015]
    depth += rng.normal(0, 0.0005, depth.shape)
    labels = segment_tabletop(depth, K)
    assert len(np.unique(labels[labels >= 3])) == 1
    assert (labels[40:80, 50:110] >= 3).mean() > 0.97
    # white noise of 3 mm: the threshold rises to the table's noise, the box stays whole
    noisy = _table()
    noisy[40:80, 50:110] = 0.88
    noisy += rng.normal(0, 0.003, noisy.shape)
    labels = segment_tabletop(noisy, K)
    assert len(np.unique(labels[labels >= 3])) == 1
    assert (labels[40:80, 50:110] >= 3).mean() > 0.95


def test_object_lying_against_a_lower_one_is_split_at_the_step():
    # a slab 4.5 cm tall and, lying against its left side, a flat bar 6 cm tall whose
    # end rests on the slab's edge: 1.5 cm higher, a step of one pixel
    depth = _table()
    depth[45:75, 40:120] = 0.955
    depth[55:65, 15:90] = 0.94
    depth += np.random.default_rng(3).normal(0, 0.0005, depth.shape)
    labels = segment_tabletop(depth, K, min_pixels=100)
    bar, slab = labels[60, 50], labels[50, 110]
    assert bar >= 3
    assert slab >= 3
    assert bar != slab
    assert (labels[55:65, 15:90] == bar).mean() > 0.9
    assert (labels[45:55, 40:120] == slab).mean() > 0.9


def test_ball_with_noise_is_not_cut():
    depth = _table()
    v, u = np.mgrid[0:120, 0:160]
    r2 = (u - 80.0) ** 2 + (v - 60.0) ** 2
    ball = r2 < 30**2
    depth[ball] = 0.95 - np.sqrt(30.0**2 - r2[ball]) / 570.3 * 0.95
    depth += np.random.default_rng(4).normal(0, 0.001, depth.shape)
    labels = segment_tabletop(depth, K)
    assert len(np.unique(labels[labels >= 3])) == 1
    assert (labels[ball] >= 3).mean() > 0.95


def test_far_side_of_a_depth_jump_joins_the_surface_it_continues():
    from skslice.scene._segment import _grow

    # one image row: a steep object (3) ending 8 mm in front of a flat one (4); between
    # them three set-aside pixels on the flat one's surface, the first one next to object 3
    z = np.full((1, 16), 1.0)
    z[0, :5] = [0.96, 0.965, 0.97, 0.976, 0.992]
    labels = np.zeros((1, 16), dtype=np.uint16)
    labels[0, :5], labels[0, 8:] = 3, 4
    rest = np.zeros((1, 16), dtype=bool)
    rest[0, 5:8] = True
    row = Intrinsics(fx=570.3, fy=570.3, cx=7.5, cy=0.0, width=16, height=1)
    _grow(labels, rest, z, row, 0.01)
    # breadth-first growth would give pixel 5 to object 3 (8 mm away, its only labelled
    # neighbour); along the flat surface object 4 lies 3 x 1.75 mm = 5.3 mm away
    assert labels[0, 5:8].tolist() == [4, 4, 4]
    # a pixel out of reach of every object (a jump over max_distance) keeps its label
    labels[0, 5:8] = 0
    z[0, 5:8] = 1.05
    _grow(labels, rest, z, row, 0.01)
    assert labels[0, 5:8].tolist() == [0, 0, 0]


def test_real_frame_ball_in_front_of_a_board_keeps_none_of_the_board(ocid_root):
    from skslice.datasets import read_ocid

    frame = next(f for f in read_ocid(ocid_root) if f.stem.endswith("13-16-51"))
    ball = next(i for i, n in frame.objects.items() if n == "057_racquetball")
    seg = segment_tabletop(frame.depth)
    (row,) = [m for m in match_segments(seg, frame.labels.astype(np.int64)) if m["id"] == ball]
    mine = seg == row["segment"]
    # the ball stands in front of the nine-hole peg board: the board's pixels just behind
    # its silhouette went to the ball when crease pixels grew breadth-first (5 pixels)
    assert row["iou"] >= 0.995
    assert int((mine & (frame.labels != ball) & (frame.depth > 0)).sum()) == 0


def test_large_box_top_is_an_object_not_the_table():
    # a box 4.6 cm tall whose flat top holds 5,400 pixels, over a third of the table's
    # 13,800 in view: a plane parallel to the table, nearer the camera, but no floor
    depth = _table()
    depth[35:95, 35:125] = 0.954
    labels = segment_tabletop(depth, K, min_pixels=100)
    assert np.all(labels[35:95, 35:125] == 3)
    assert int((labels == 2).sum()) == 120 * 160 - 60 * 90
    assert not (labels == 1).any()


def test_box_top_larger_than_the_table_in_view_is_an_object():
    # two halves of a box top 6 cm above the table (12,100 pixels) hold more of the frame
    # than the table around and between them (7,100): the box top is the dominant plane,
    # the table the parallel plane below it
    depth = _table()
    depth[5:115, 20:140] = 0.94
    depth[5:115, 75:85] = 1.0
    labels = segment_tabletop(depth, K, min_pixels=100)
    assert int((labels == 2).sum()) == 120 * 160 - 110 * 110
    left, right = labels[60, 40], labels[60, 100]
    assert left >= 3
    assert right >= 3
    assert left != right
    assert np.all(labels[5:115, 20:75] == left)
    assert np.all(labels[5:115, 85:140] == right)


def test_sliver_of_an_object_behind_a_tall_one_is_an_object():
    # 8 rows of a box top seen above a box 10 cm nearer the camera: the crease test sets
    # nearly all of the sliver aside (the far side of the depth jump), leaving a piece
    # under min_pixels, and no object is within max_distance to grow into it
    depth = _table()
    depth[52:60, 40:100] = 0.95
    depth[60:100, 30:110] = 0.85
    labels = segment_tabletop(depth, K)
    front = labels[80, 70]
    assert front == 3
    assert np.all(labels[60:100, 30:110] == front)
    assert np.all(labels[52:60, 40:100] == 4)
    # a sliver under min_pixels stays background
    small = segment_tabletop(depth, K, min_pixels=500)
    assert np.all(small[52:60, 40:100] == 1)
