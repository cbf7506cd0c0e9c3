"""Test read_frames, format_record, run_demo and parse_pipeline_params directly."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from skslice.evaluation import DEMO_OBJECTS, format_record, read_frames, run_demo
from skslice.training import parse_pipeline_params


def _png(path, array):
    Image.fromarray(np.asarray(array, dtype=np.uint16)).save(path)
    return path


def _table_with_box(h=120, w=160):
    """Return a depth image of a table 1 m away with a 4 cm high box, and its labels."""
    depth = np.full((h, w), 1000, np.uint16)
    labels = np.full((h, w), 2, np.uint16)
    depth[40:80, 60:100] = 960
    labels[40:80, 60:100] = 3
    return depth, labels


def test_read_frames_given_labels_are_read_unchanged_and_saved(tmp_path):
    depth, labels = _table_with_box()
    d, lab = _png(tmp_path / "d.png", depth), _png(tmp_path / "l.png", labels)
    notes = []
    (frame,) = read_frames(None, [d], [lab], save_labels=[tmp_path / "s.png"], notify=notes.append)
    assert frame.name == str(d)
    assert frame.segmented is False
    assert frame.ignore == (0, 1, 2)
    np.testing.assert_array_equal(frame.depth, depth)
    np.testing.assert_array_equal(frame.labels, labels)
    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "s.png")), labels)
    assert notes == []


def test_read_frames_without_labels_segments_and_says_so(tmp_path):
    depth, _ = _table_with_box(240, 320)
    depth[80:160, 120:200] = 940
    d = _png(tmp_path / "d.png", depth)
    notes = []
    (frame,) = read_frames(None, [d], notify=notes.append)
    assert frame.segmented is True
    assert len(notes) == 1
    assert "segmenting the table top" in notes[0]
    # the two boxes (rows 40-80 and 80-160) are two objects, each one label throughout
    small, big = frame.labels[50:70, 70:90], frame.labels[100:140, 140:180]
    assert len(np.unique(small)) == len(np.unique(big)) == 1
    assert {int(small[0, 0]), int(big[0, 0])} == {3, 4}
    assert set(np.unique(frame.labels).tolist()) == {2, 3, 4}


@pytest.mark.parametrize(
    ("depths", "labels", "saves", "match"),
    [
        ([], [], [], "got 0 depth and 0 label images"),
        (["a.png", "b.png"], ["l.png"], [], "got 2 depth and 1 label images"),
        (["a.png"], [], ["s.png", "t.png"], "got 2 for 1"),
    ],
)
def test_read_frames_counts_must_match(depths, labels, saves, match):
    with pytest.raises(ValueError, match=match):
        list(read_frames(None, depths, labels, save_labels=saves))


def test_read_frames_sizes_must_match(tmp_path):
    d = _png(tmp_path / "d.png", np.full((20, 30), 1000))
    lab = _png(tmp_path / "l.png", np.full((21, 30), 2))
    with pytest.raises(ValueError, match="differ in size"):
        list(read_frames(None, [d], [lab]))


def test_read_frames_of_an_ocid_folder(ocid_root):
    frames = list(read_frames(ocid_root))
    assert len(frames) == 9  # cuboid seqC 7 frames, mixed seqA 2
    assert all(not f.segmented for f in frames)
    assert all(f.depth.shape == f.labels.shape == (480, 640) for f in frames)
    assert len({f.name for f in frames}) == 9


RECORD = {
    "id": 4,
    "object": "025_mug",
    "probability": 0.8125,
    "occluded": True,
    "n_slices": 5,
    "view_sets": ["side", "top"],
    "candidates": [("025_mug", 0.8125), ("077_rubiks_cube", 0.1)],
    "unknown": False,
    "reason": None,
    "error": None,
}


def test_format_record_fields_and_json():
    line = format_record("seq/frame", RECORD)
    assert line.split("\t") == [
        "seq/frame",
        "4",
        "025_mug",
        "0.812",
        "occluded=yes",
        "slices=5",
        "view_sets=side,top",
        "candidates=025_mug:0.812,077_rubiks_cube:0.100",
    ]
    assert json.loads(format_record("f", RECORD, as_json=True)) == {
        "frame": "f",
        **RECORD,
        "candidates": [["025_mug", 0.8125], ["077_rubiks_cube", 0.1]],
    }
    unknown = {**RECORD, "object": "unknown", "unknown": True, "reason": "size fits none"}
    assert format_record("f", unknown).endswith("\t(size fits none)")
    broken = {**RECORD, "error": "too few points", "occluded": None}
    assert format_record("f", broken).split("\t")[2:5] == ["-", "0.000", "occluded=?"]


def test_parse_pipeline_params_reads_literals_and_checks_names():
    got = parse_pipeline_params(
        ["slice__thickness=0.04", "library__calibration=None", "library__slice_rule=occlusion"],
        image__pixel_size=0.01,
    )
    assert got == {
        "image__pixel_size": 0.01,
        "slice__thickness": 0.04,
        "library__calibration": None,
        "library__slice_rule": "occlusion",
    }
    assert parse_pipeline_params([]) == {}
    with pytest.raises(ValueError, match="expected step__name=value"):
        parse_pipeline_params(["slice__thickness"])
    with pytest.raises(ValueError, match="no_such"):
        parse_pipeline_params(["slice__no_such=1"])


def test_run_demo_scores_and_files(tmp_path):
    notes = []
    result = run_demo(
        DEMO_OBJECTS[:2], n_scenes=2, step=90, out=tmp_path, n_jobs=1, progress=notes.append
    )
    assert [n[:3] for n in notes] == ["1/3", "2/3", "3/3"]
    assert result.objects == list(DEMO_OBJECTS[:2])
    assert result.n_scenes == 2
    assert result.figure == tmp_path / "skslice_demo.png"
    assert result.table == tmp_path / "skslice_demo.tsv"
    assert result.figure.exists()
    extracted = [r for r in result.rows if r["extracted"]]
    correct = sum(r["predicted"] == r["object"] for r in extracted)
    assert result.scores["overall"]["n"] == len(extracted) > 0
    assert result.scores["overall"]["correct"] == correct
    assert 0 < result.train_seconds <= result.seconds
    assert result.format().startswith(f"demo: 2 objects, 2 scenes, {len(extracted)} objects")
    with pytest.raises(ValueError, match="at least two objects"):
        run_demo(DEMO_OBJECTS[:1], out=tmp_path)
