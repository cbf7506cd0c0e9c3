"""skslice.evaluation: one frame, the OCID protocol and synthetic scenes, called directly."""

from __future__ import annotations

import json

import pytest
from _trees import check_schema, synthetic_ocid

from skslice import Intrinsics
from skslice.datasets import load_meshes, make_cluttered_scenes
from skslice.evaluation import (
    OCIDReport,
    evaluate_ocid,
    frame_clouds,
    frame_intrinsics,
    recognise_clouds,
    recognise_frame,
    scene_instances,
    scene_scores,
    score_scenes,
)
from skslice.scene import extract_objects
from skslice.training import TrainingConfig, train_library

OBJECTS = ["003_cracker_box", "058_golf_ball", "077_rubiks_cube"]
CONFIG = TrainingConfig(azimuth_step=90, elevation_step=80)


@pytest.fixture(scope="module")
def meshes():
    return load_meshes(OBJECTS)


@pytest.fixture(scope="module")
def pipe(meshes):
    return train_library(meshes, CONFIG)


@pytest.fixture(scope="module")
def scenes(meshes):
    return make_cluttered_scenes(meshes, 2, n_objects=3, random_state=3)


# ---------------------------------------------------------------------------
# one frame
# ---------------------------------------------------------------------------
def test_frame_intrinsics():
    assert frame_intrinsics((480, 640)) == Intrinsics.ocid()
    small = frame_intrinsics((100, 200))
    assert (small.fx, small.cx, small.cy, small.width, small.height) == (
        Intrinsics.ocid().fx,
        99.5,
        49.5,
        200,
        100,
    )
    given = frame_intrinsics((10, 20), [100, 110, 9, 4])
    assert (given.fx, given.fy, given.cx, given.cy) == (100, 110, 9, 4)
    with pytest.raises(ValueError, match="200x100"):
        frame_intrinsics((480, 640), small)


def test_recognise_frame_is_the_pipeline_on_the_extracted_clouds(pipe, scenes):
    scene = scenes[0]
    records = recognise_frame(pipe, scene.depth, scene.labels, scene.intrinsics)
    clouds = extract_objects(scene.depth, scene.labels, scene.intrinsics)
    assert [r["id"] for r in records] == [c.instance_id for c in clouds]
    assert [r["object"] for r in records] == [str(p) for p in pipe.predict(clouds)]
    # the probability of the answer: the combined one (the size check taken into account)
    conf = pipe[-1].predict_confidence(pipe[:-1].transform(clouds))
    assert [r["probability"] for r in records] == [round(float(p), 4) for p in conf]
    proba = pipe.predict_proba(clouds)
    assert [r["candidates"][0][0] for r in records] == list(pipe.classes_[proba.argmax(axis=1)])
    assert records == recognise_clouds(pipe, clouds)
    for r in records:
        assert r["error"] is None
        assert r["view_set"] in r["view_sets"]
        assert 1 <= r["observed_slices"]
        assert 1 <= r["n_slices"] <= pipe[-1].n_slices_


def test_frame_clouds_collects_notes(scenes):
    scene = scenes[0]
    clouds, notes = frame_clouds(scene.depth, scene.labels, scene.intrinsics)
    assert sorted(clouds) == sorted(
        c.instance_id for c in extract_objects(scene.depth, scene.labels, scene.intrinsics)
    )
    labels = scene.labels.copy()
    labels[0, 0] = 99  # a one-pixel instance: too small, a note instead of a warning
    with __import__("warnings").catch_warnings():
        __import__("warnings").simplefilter("error")
        clouds, notes = frame_clouds(scene.depth, labels, scene.intrinsics)
    assert 99 not in clouds
    assert notes


def test_a_cloud_that_cannot_be_described_gets_an_error_record(pipe, scenes, monkeypatch):
    clouds = extract_objects(scenes[0].depth, scenes[0].labels, scenes[0].intrinsics)[:2]
    slicer = pipe.named_steps["slice"]
    real = type(slicer).transform

    def fails_on_the_second(self, X):
        if any(c.instance_id == clouds[1].instance_id for c in X):
            raise ValueError("cannot slice this one\nsecond line")
        return real(self, X)

    monkeypatch.setattr(type(slicer), "transform", fails_on_the_second)
    records = recognise_clouds(pipe, clouds)
    assert records[0]["object"] in OBJECTS
    assert records[0]["error"] is None
    assert records[1]["id"] == clouds[1].instance_id
    assert records[1]["object"] is None
    assert records[1]["error"] == "cannot slice this one"


# ---------------------------------------------------------------------------
# synthetic scenes
# ---------------------------------------------------------------------------
def test_score_scenes_against_the_ground_truth(pipe, scenes):
    rows = score_scenes(pipe, scenes)
    visible = [
        (s, o.label_id) for s, sc in enumerate(scenes) for o in sc.objects if o.visible_pixels > 0
    ]
    assert [(r["scene"], r["label_id"]) for r in rows] == visible
    for r in rows:
        scene = scenes[r["scene"]]
        obj = next(o for o in scene.objects if o.label_id == r["label_id"])
        assert r["object"] == obj.name
        assert r["hidden_fraction"] == obj.hidden_fraction
        assert r["occluded"] == (obj.hidden_fraction > 0.1)
    found = scene_instances(scenes)
    assert [(i.scene, i.label_id) for i in found] == visible
    assert [r["extracted"] for r in rows] == [i.cloud is not None for i in found]
    s = scene_scores(rows, OBJECTS)
    rec = [r for r in rows if r["extracted"]]
    assert s["overall"]["n"] == len(rec)
    assert s["overall"]["correct"] == sum(r["predicted"] == r["object"] for r in rec)
    assert sum(c["n"] for c in s["per_object"].values()) == len(rec)
    assert s["occluded"]["n"] + s["not_occluded"]["n"] == len(rec)
    assert s["not_extracted"] == len(rows) - len(rec)


# ---------------------------------------------------------------------------
# the OCID protocol
# ---------------------------------------------------------------------------
def test_evaluate_ocid_counts(scenes, tmp_path):
    root = tmp_path / "ocid"
    present = [[o.label_id for o in s.objects if (s.labels == o.label_id).any()] for s in scenes]
    timer = present[1][0]
    tsv = synthetic_ocid(
        scenes, root, extra=[(0, 40, "076_timer")], rename=(1, timer, "076_timer")
    )
    report = evaluate_ocid(root, tsv, config=CONFIG)
    assert isinstance(report, OCIDReport)
    data = report.to_dict()
    check_schema(data)
    assert json.loads(report.to_json()) == data
    assert [s["n"] for s in report.sequences] == [len(present[0]), len(present[1]) - 1]
    assert [s["skipped"] for s in report.sequences] == [0, 1]
    assert report.per_object["076_timer"] == {"n": 0, "correct": 0, "accuracy": None, "skipped": 1}
    assert report.config["training"] == CONFIG.to_dict()
    assert len(report.instances) == report.overall["n"]
    assert sum(i["correct"] for i in report.instances) == report.overall["correct"]
    json_path, tsv_path = report.write(tmp_path / "out")
    assert json.loads(json_path.read_text()) == data
    assert len(tsv_path.read_text().splitlines()) == 1 + report.overall["n"]
    text = report.format()
    assert text.startswith("protocol: sequence")
    assert "per object:" in text
    assert f"{report.overall['n']:9d}  {report.overall['correct']:7d}" in text


def test_evaluate_ocid_unknown_objects(scenes, tmp_path):
    root = tmp_path / "ocid"
    present = [[o.label_id for o in s.objects if (s.labels == o.label_id).any()] for s in scenes]
    timer = present[1][0]
    tsv = synthetic_ocid(scenes, root, rename=(1, timer, "076_timer"))
    plain = evaluate_ocid(root, tsv, config=CONFIG)
    assert plain.unknown is None
    assert "unknown" not in plain.to_dict()
    assert plain.overall["abstained"] == 0
    # threshold 1: every answer not certain is unknown; the timer is right when unknown
    report = evaluate_ocid(root, tsv, config=CONFIG, unknown_threshold=1.0, include_unknown=True)
    check_schema(report.to_dict())
    n_known = plain.overall["n"]
    assert report.overall["n"] == n_known + 1
    assert report.overall["skipped"] == 0
    rows = report.instances
    (timer_row,) = [r for r in rows if not r["known"]]
    assert timer_row["correct"] == timer_row["abstained"] == (timer_row["predicted"] == "unknown")
    assert report.unknown == {
        "n": 1,
        "rejected": int(timer_row["abstained"]),
        "false_rejects": sum(r["abstained"] for r in rows if r["known"]),
    }
    assert report.overall["abstained"] == sum(r["abstained"] for r in rows) > 0
    # answered: certain (abstained ones may show 1.0: the report rounds to 4 digits)
    assert all(r["abstained"] or r["probability"] == 1.0 for r in rows if r["known"])
    assert report.per_object["076_timer"]["correct"] == int(timer_row["abstained"])
    # the probabilities, and so their calibration error, do not depend on the threshold
    assert report.overall["ece"] == plain.overall["ece"]
    assert "answered unknown" in report.format()
    assert report.config["unknown_threshold"] == 1.0
    # the threshold each sequence's library answered with
    assert all(s["unknown_threshold"] == 1.0 for s in report.sequences if s["n"])
    assert all(s["unknown_threshold"] is None for s in plain.sequences)


def test_evaluate_ocid_the_same_objects_share_a_library(scenes, tmp_path):
    root = tmp_path / "ocid"
    synthetic_ocid(scenes, root)
    calls = []
    import skslice.evaluation._ocid as module

    real = module.train_library
    module.train_library = lambda *a, **k: calls.append(1) or real(*a, **k)
    try:
        report = evaluate_ocid(root, config=CONFIG)
    finally:
        module.train_library = real
    objects = [tuple(s["objects"]) for s in report.sequences]
    assert len(calls) == len(set(objects))


def test_evaluate_ocid_errors(scenes, tmp_path):
    root = tmp_path / "ocid"
    tsv = synthetic_ocid(scenes, root, extra=[(0, 3, "036_wood_blok")])
    with pytest.raises(ValueError, match="036_wood_blok"):
        evaluate_ocid(root, tsv, config=CONFIG)
    report = evaluate_ocid(root, tsv, config=CONFIG, skip_objects=["036_wood_blok"])
    assert report.overall["n"] > 0  # named as known to lack a mesh: no error
    with pytest.raises(ValueError, match="protocol"):
        evaluate_ocid(root, tsv, protocol="paper")
    with pytest.raises(ValueError, match="not a folder"):
        evaluate_ocid(tmp_path / "nowhere")


@pytest.mark.slow
def test_evaluate_ocid_on_the_real_frames(ocid_root):
    report = evaluate_ocid(
        ocid_root,
        ocid_root / "annotations.tsv",
        config=TrainingConfig(azimuth_step=30, elevation_step=30),
        n_jobs=2,
    )
    check_schema(report.to_dict())
    seq_c, seq_a = report.sequences
    assert seq_c["path"] == "YCB10/table/top/cuboid/seqC"
    assert seq_a["path"] == "YCB10/table/top/mixed/seqA"
    # seqC: 24 annotated instances, the two of 076_timer have no mesh; seqA: 10, all with a mesh
    assert (seq_c["n"], seq_c["skipped"]) == (22, 2)
    assert (seq_a["n"], seq_a["skipped"]) == (10, 0)
    assert sorted(seq_c["objects"]) == [
        "004_sugar_box",
        "008_pudding_box",
        "009_gelatin_box",
        "036_wood_block",
        "071_nine_hole_peg_test",
        "077_rubiks_cube",
    ]
    assert sorted(seq_a["objects"]) == [
        "002_master_chef_can",
        "008_pudding_box",
        "051_large_clamp",
        "052_extra_large_clamp",
        "053_mini_soccer_ball",
        "056_tennis_ball",
        "057_racquetball",
        "071_nine_hole_peg_test",
    ]
    assert report.overall["n"] == 32
    print("real OCID frames, 30 degree grid:", [(s["correct"], s["n"]) for s in report.sequences])
    # a coarse 30 degree grid: well above chance (1/6 and 1/8) on both sequences
    assert seq_c["accuracy"] >= 0.5
    assert seq_a["accuracy"] >= 0.4
