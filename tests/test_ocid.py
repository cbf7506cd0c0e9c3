"""The OCID reader and writer."""

import numpy as np
import pytest
from _shared import OCID
from PIL import Image

from skslice import Intrinsics
from skslice.datasets import OCIDFrame, make_cluttered_scenes, read_ocid, write_ocid

K = Intrinsics(fx=120.0, fy=120.0, cx=79.5, cy=59.5, width=160, height=120)


def boxes():
    import open3d as o3d

    return {
        "box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
        "cube": o3d.geometry.TriangleMesh.create_box(0.06, 0.06, 0.06),
        "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12),
    }


def real_frames():
    if not (OCID / "YCB10").is_dir():
        pytest.skip(f"the OCID frames are not available ({OCID} is absent)")
    return list(read_ocid(OCID))


def test_real_frames_in_time_order():
    frames = real_frames()
    # two sequences, in sorted path order: cuboid seqC (7 frames), then mixed seqA (2 frames)
    seqs = [f.sequence.relative_to(OCID).as_posix() for f in frames]
    assert seqs == ["YCB10/table/top/cuboid/seqC"] * 7 + ["YCB10/table/top/mixed/seqA"] * 2
    for name in ("seqC", "seqA"):
        seq = [f for f in frames if f.sequence.name == name]
        stems = [f.stem for f in seq]
        assert stems == sorted(stems)
        for k, f in enumerate(seq):
            assert isinstance(f, OCIDFrame)
            assert f.depth.dtype == np.uint16
            assert f.labels.dtype == np.uint16
            assert f.depth.shape == (480, 640)
            assert f.rgb.shape == (480, 640, 3)
            assert f.ignore == (0, 1, 2)
            assert f.scene_type == "table"
            # objects are added frame by frame; the annotation names each of them
            assert f.instance_ids == list(range(3, 3 + len(f.instance_ids)))
            assert sorted(f.objects) == f.instance_ids
            if k:
                assert len(f.instance_ids) > len(seq[k - 1].instance_ids)
            # the depth is millimetres: the table is about a metre away
            assert 900 < np.median(f.depth[f.labels == 2]) < 1300
    assert frames[0].stem == "result_2018-08-24-13-32-44"
    assert frames[0].instance_ids == []
    last_c, last_a = frames[6], frames[8]
    assert last_c.objects[3] == "036_wood_block"
    assert last_c.objects[9] == "008_pudding_box"
    occ = {r["label_id"]: r["occlusion"] for r in last_c.annotations}
    assert occ[3] == "partial"
    assert occ[5] == "none"
    assert {"confidence", "occlusion"} <= set(last_c.annotations[0])
    assert last_a.instance_ids == list(range(3, 11))
    assert last_a.objects[3] == "053_mini_soccer_ball"
    assert last_a.objects[10] == "056_tennis_ball"
    # equal label ids name different objects in the two sequences
    assert last_c.objects[4] != last_a.objects[4]


def test_real_frames_without_annotations():
    frames = real_frames()
    bare = list(read_ocid(OCID, annotations=False))
    assert [f.stem for f in bare] == [f.stem for f in frames]
    assert all(f.objects == {} and f.annotations == () for f in bare)


def test_round_trip(tmp_path):
    scenes = make_cluttered_scenes(
        boxes(), 3, n_objects=(2, 3), random_state=1, intrinsics=K, rgb=True
    )
    write_ocid(scenes, tmp_path)
    frames = list(read_ocid(tmp_path))
    assert len(frames) == 3
    for scene, frame in zip(scenes, frames):
        np.testing.assert_array_equal(frame.depth, scene.depth)
        np.testing.assert_array_equal(frame.labels, scene.labels)
        np.testing.assert_array_equal(frame.rgb, scene.rgb)
        assert frame.objects == {o.label_id: o.name for o in scene.objects}
        for row, o in zip(frame.annotations, scene.objects):
            assert float(row["hidden_fraction"]) == pytest.approx(o.hidden_fraction, abs=1e-4)
            assert row["occlusion"] in ("none", "partial", "heavy")
            assert (row["occlusion"] != "none") == (o.hidden_fraction > 0.1)
        assert frame.ignore == (0, 1, 2)
    header = (tmp_path / "annotations.tsv").read_text().splitlines()[0].split("\t")
    assert header == ["frame", "label_id", "object", "occlusion", "hidden_fraction"]
    # OCID's layout
    seq = frames[0].sequence
    assert seq.relative_to(tmp_path).parts[1:4] == ("table", "top", "mixed")
    assert {p.name for p in seq.iterdir()} == {"depth", "label", "rgb"}


def test_floor_scenes_and_missing_rgb(tmp_path):
    seq = tmp_path / "YCB10" / "floor" / "bottom" / "curved" / "seq07"
    for sub in ("depth", "label"):
        (seq / sub).mkdir(parents=True)
    for stem, k in (("result_2019-01-01-10-00-05", 2), ("result_2019-01-01-09-59-59", 1)):
        Image.fromarray(np.full((4, 5), 800, np.uint16)).save(seq / "depth" / f"{stem}.png")
        Image.fromarray(np.full((4, 5), k, np.uint16)).save(seq / "label" / f"{stem}.png")
    frames = list(read_ocid(tmp_path))
    assert [f.stem[-8:] for f in frames] == ["09-59-59", "10-00-05"]
    assert frames[0].ignore == (0, 1)
    assert frames[0].scene_type == "floor"
    assert frames[0].rgb is None
    assert frames[1].instance_ids == [2]


def test_8bit_depth_rejected(tmp_path):
    seq = tmp_path / "seq01"
    for sub in ("depth", "label"):
        (seq / sub).mkdir(parents=True)
    Image.fromarray(np.full((4, 5), 80, np.uint8)).save(seq / "depth" / "result_x.png")
    Image.fromarray(np.full((4, 5), 3, np.uint16)).save(seq / "label" / "result_x.png")
    with pytest.raises(ValueError, match="8-bit"):
        list(read_ocid(tmp_path))


def test_bad_annotations(tmp_path):
    (tmp_path / "a.tsv").write_text("frame\tobject\nx\ty\n")
    with pytest.raises(ValueError, match="label_id"):
        list(read_ocid(tmp_path, annotations=tmp_path / "a.tsv"))
    with pytest.raises(ValueError, match="does not exist"):
        list(read_ocid(tmp_path, annotations=tmp_path / "missing.tsv"))
    with pytest.raises(ValueError, match="not a folder"):
        list(read_ocid(tmp_path / "nowhere"))


def test_missing_label_image(tmp_path):
    seq = tmp_path / "seq01"
    for sub in ("depth", "label"):
        (seq / sub).mkdir(parents=True)
    Image.fromarray(np.full((4, 5), 800, np.uint16)).save(seq / "depth" / "result_x.png")
    with pytest.raises(ValueError, match="no label image"):
        list(read_ocid(tmp_path))


def test_write_rejects_non_scenes(tmp_path):
    with pytest.raises(TypeError, match="scene record"):
        write_ocid([np.zeros((2, 2))], tmp_path)
