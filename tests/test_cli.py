"""The ``skslice`` command: demo, train, recognize, evaluate-ocid, and its error exits."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import joblib
import numpy as np
import pytest
from _trees import check_schema, synthetic_ocid
from PIL import Image

import skslice
from skslice import SensorModel
from skslice.cli import build_parser, main
from skslice.datasets import load_meshes, make_cluttered_scenes, read_ocid, write_ocid
from skslice.evaluation import recognise_clouds
from skslice.scene import extract_objects, segment_tabletop
from skslice.training import TrainingConfig, load_library

#: Three bundled meshes of clearly different shapes, and a tiny viewpoint grid.
OBJECTS = ["003_cracker_box", "058_golf_ball", "077_rubiks_cube"]
GRID = ["--views", "grid", "--azimuth-step", "90", "--elevation-step", "80"]


def run(capsys, *argv):
    """``main(argv)``: (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, *words):
    assert code != 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], lines[0]


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    path = tmp_path_factory.mktemp("lib") / "lib.skops"
    assert main(["train", "--objects", *OBJECTS, "--out", str(path), "-q", *GRID]) == 0
    return path


@pytest.fixture(scope="module")
def scenes():
    return make_cluttered_scenes(load_meshes(OBJECTS), 2, n_objects=3, random_state=3)


# ---------------------------------------------------------------------------
# help
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("command", "option"),
    [
        ("demo", "--out"),
        ("train", "--meshes"),
        ("recognize", "--intrinsics"),
        ("evaluate-ocid", "--protocol"),
    ],
)
def test_help_of_each_command(capsys, command, option):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert option in out
    assert "--quiet" in out


def test_training_options_set_the_config_fields():
    from skslice.cli import _config

    args = build_parser().parse_args(
        ["train", "--meshes", "x", "--noise", "--noise-fraction", "0.5"]
        + ["--occluded-hidden", "0.2", "0.8", "--out", "lib.skops"]
    )
    cfg = _config(args)
    assert (cfg.noise_fraction, cfg.occluded_hidden) == (0.5, (0.2, 0.8))
    assert cfg.noise is not None
    union = _config(
        build_parser().parse_args(
            ["train", "--meshes", "x", "--views", "grid+table", "--n-views", "54"]
            + ["--sensor-model", "--noise-fraction", "0", "--out", "lib.skops"]
        )
    )
    assert (union.views, union.n_views, union.noise_fraction) == ("grid+table", 54, 0.0)
    assert [p.views for p in union.parts()] == ["grid", "table"]
    plain = _config(build_parser().parse_args(["train", "--meshes", "x", "--out", "lib.skops"]))
    assert plain == TrainingConfig()
    assert (plain.views, plain.noise_fraction, plain.occluded_hidden) == (
        "grid+table",
        0.0,
        (0.2, 0.6),
    )
    assert plain.noise == SensorModel()
    assert plain.table_options()["n_views"] == 108
    grid = _config(
        build_parser().parse_args(["train", "--meshes", "x", "--views", "grid", "--out", "x"])
    )
    assert grid == TrainingConfig(views="grid")
    assert grid.view_options()["noise_fraction"] == 0.0  # the paper's exact grid


def test_train_sensor_model_option():
    from skslice import DepthNoise, SensorModel
    from skslice.cli import _config

    def noise_of(*flags):
        argv = ["train", "--meshes", "x", *flags, "--out", "lib.skops"]
        return _config(build_parser().parse_args(argv)).noise

    mixed = _config(
        build_parser().parse_args(
            ["train", "--meshes", "x", "--sensor-model", "--noise-fraction", "0.5"]
            + ["--out", "lib.skops"]
        )
    )
    assert isinstance(mixed.noise, SensorModel)
    assert mixed.noise.get_params() == SensorModel().get_params()
    assert mixed.noise_fraction == 0.5
    assert noise_of("--noise", "--sensor-model") == SensorModel()
    assert noise_of() == SensorModel()  # the default
    assert noise_of("--noise") == SensorModel()
    assert noise_of("--no-sensor-model") == DepthNoise()
    assert noise_of("--noise", "--no-sensor-model") == DepthNoise()
    assert noise_of("--no-noise") is None
    assert noise_of("--no-noise", "--sensor-model") == SensorModel()


def test_no_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2


# ---------------------------------------------------------------------------
# train
# ---------------------------------------------------------------------------
def test_train_writes_a_versioned_library(library):
    import skops.io as sio

    data = load_library(library)
    assert data.skslice_version == skslice.__version__
    assert data.objects == OBJECTS
    assert data.training["azimuth_step"] == 90.0
    assert data.training["elevation_step"] == 80.0
    assert data.training["mirror"] is True
    pipe = data.pipeline
    # the file is a skops file: skops itself reads it (given the types it lists)
    again = sio.load(library, trusted=sio.get_untrusted_types(file=library))
    assert [n for n, _ in again.steps] == [n for n, _ in pipe.steps]
    assert [n for n, _ in pipe.steps] == ["normalize", "slice", "persistence", "image", "library"]
    assert [str(c) for c in pipe.classes_] == OBJECTS
    # 3 viewpoint sets x K slice counts, every one fitted
    lib = pipe[-1]
    assert len(lib.estimators_) == len(lib.view_sets_) * lib.n_slices_


def test_train_descriptor_options_reach_the_pipeline(tmp_path, capsys):
    path = tmp_path / "lib.skops"
    code, _, _ = run(
        capsys,
        "train",
        "--objects",
        "058_golf_ball,077_rubiks_cube",
        "--out",
        path,
        "-q",
        "--no-mirror",
        "--view-sets",
        "none",
        "--thickness",
        "0.05",
        "--param",
        "library__area_tolerance=0.3",
        *GRID,
    )
    assert code == 0
    data = load_library(path)
    params = data.pipeline.get_params()
    assert params["slice__thickness"] == 0.05
    assert params["library__area_tolerance"] == 0.3
    assert data.training["mirror"] is False
    assert data.training["view_sets"] is None
    assert data.training["pipeline_params"] == {
        "slice__thickness": "0.05",
        "library__area_tolerance": "0.3",
    }
    assert data.pipeline[-1].view_sets_ == ("all",)


def test_train_from_a_mesh_folder(tmp_path, capsys):
    folder = tmp_path / "meshes"
    folder.mkdir()
    src = Path(skslice.__file__).parent / "datasets" / "data" / "meshes"
    for name in ("058_golf_ball", "077_rubiks_cube"):
        shutil.copy(src / f"{name}.ply", folder / f"{name}.ply")
    code, _, _ = run(
        capsys, "train", "--meshes", folder, "--out", tmp_path / "l.skops", "-q", *GRID
    )
    assert code == 0
    assert load_library(tmp_path / "l.skops").objects == ["058_golf_ball", "077_rubiks_cube"]


def test_train_errors(tmp_path, capsys):
    out = tmp_path / "l.skops"
    code, _, err = run(capsys, "train", "--objects", "058_golf_ball", "999_nothing", "--out", out)
    assert_one_line_error(code, err, "999_nothing")
    code, _, err = run(capsys, "train", "--objects", "058_golf_ball", "--out", out)
    assert_one_line_error(code, err, "at least two")
    code, _, err = run(capsys, "train", "--meshes", tmp_path / "none", "--out", out)
    assert_one_line_error(code, err, "none")
    code, _, err = run(
        capsys,
        "train",
        "--objects",
        *OBJECTS[:2],
        "--out",
        out,
        "--param",
        "nosuchstep__x=1",
        *GRID,
    )
    assert_one_line_error(code, err, "nosuchstep__x")
    assert not out.exists()


# ---------------------------------------------------------------------------
# recognize
# ---------------------------------------------------------------------------
def frame_files(scenes, tmp_path):
    write_ocid(scenes, tmp_path / "ocid")
    frame = next(iter(read_ocid(tmp_path / "ocid")))
    seq = frame.sequence
    return frame, seq / "depth" / f"{frame.stem}.png", seq / "label" / f"{frame.stem}.png"


def test_recognize_round_trip(library, scenes, tmp_path, capsys):
    frame, depth, labels = frame_files(scenes, tmp_path)
    code, out, _ = run(
        capsys,
        "recognize",
        "--library",
        library,
        "--depth",
        depth,
        "--labels",
        labels,
        "--json",
        "-q",
        "--unknown-threshold",
        "none",
    )
    assert code == 0
    results = [json.loads(line) for line in out.splitlines()]
    # the same answers as the library itself gives on the same clouds
    clouds = extract_objects(frame.depth, frame.labels)
    pipe = load_library(library).pipeline
    assert [r["id"] for r in results] == [c.instance_id for c in clouds]
    assert [r["object"] for r in results] == [str(p) for p in pipe.predict(clouds)]
    assert {r["id"] for r in results} <= set(frame.objects)
    for r in results:
        assert set(r) >= {"id", "object", "probability", "occluded", "n_slices", "view_sets"}
        assert r["object"] in OBJECTS
        assert 0 <= r["probability"] <= 1
        assert isinstance(r["occluded"], bool)
        assert 1 <= r["n_slices"] <= pipe[-1].n_slices_
        assert r["view_set"] in r["view_sets"]
        assert set(r["view_sets"]) <= set(pipe[-1].view_sets_)
    assert all(r.pop("frame") == str(depth) for r in results)
    assert recognise_clouds(pipe, clouds) == results

    code, text, _ = run(
        capsys,
        "recognize",
        "--library",
        library,
        "--depth",
        depth,
        "--labels",
        labels,
        "-q",
        "--unknown-threshold=none",
    )
    assert code == 0
    rows = [line.split("\t") for line in text.splitlines()]
    assert {r[0] for r in rows} == {str(depth)}
    assert [int(r[1]) for r in rows] == [r["id"] for r in results]
    assert [r[2] for r in rows] == [r["object"] for r in results]
    assert all(len(r) == 8 and r[4].startswith("occluded=") for r in rows)
    # the three best candidates, the answer first
    for row, r in zip(rows, results):
        names = [c.split(":")[0] for c in row[7].removeprefix("candidates=").split(",")]
        assert names == [n for n, _ in r["candidates"]]
        assert names[0] == r["object"]
        assert len(names) == 3
    # threshold 1: every answer not certain is unknown, with the reason
    code, text, _ = run(
        capsys,
        "recognize",
        "--library",
        library,
        "--depth",
        depth,
        "--labels",
        labels,
        "-q",
        "--unknown-threshold",
        "1.0",
        "--json",
    )
    unknown = [json.loads(line) for line in text.splitlines()]
    assert code == 0
    assert any(u["unknown"] for u in unknown)
    assert all((u["object"] == "unknown") == u["unknown"] for u in unknown)
    assert all(u["unknown"] or u["probability"] >= 1.0 for u in unknown)
    assert [u["candidates"] for u in unknown] == [r["candidates"] for r in results]
    assert all(
        "threshold" in u["reason"] or "size" in u["reason"] for u in unknown if u["unknown"]
    )


def test_recognize_unknown_threshold_defaults_to_the_librarys_own(
    library, scenes, tmp_path, capsys
):
    frame, depth, labels = frame_files(scenes, tmp_path)
    base = ["recognize", "--library", library, "--depth", depth, "--labels", labels, "-q"]
    pipe = load_library(library).pipeline
    lib = pipe[-1]
    clouds = extract_objects(frame.depth, frame.labels)
    outs = {}
    for extra in ([], ["--unknown-threshold"], ["--unknown-threshold", "AUTO"]):
        code, out, _ = run(capsys, *base, "--json", *extra)
        assert code == 0
        outs[len(extra)] = [json.loads(line) for line in out.splitlines()]
    # no option, the option alone and "auto": the threshold the library chose at fit
    assert outs[0] == outs[1] == outs[2]
    got = [(r.pop("frame"), r)[1] for r in outs[0]]
    assert got == recognise_clouds(pipe, clouds, unknown_threshold="auto")
    auto = lib.auto_threshold_
    assert 0 < auto < 1
    for r in got:
        assert r["unknown"] == (r["probability"] < auto or "every class" in (r["reason"] or ""))
    # the same answers as the threshold given as a number
    code, out, _ = run(capsys, *base, "--json", "--unknown-threshold", repr(auto))
    assert [json.loads(line)["object"] for line in out.splitlines()] == [r["object"] for r in got]
    for bad in ("1.5", "-0.1", "sometimes"):
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in base] + ["--unknown-threshold", bad])
        assert exc.value.code == 2
        assert "auto, none or a probability" in capsys.readouterr().err


def test_recognize_many_frames_in_one_call(library, scenes, tmp_path, capsys):
    write_ocid(scenes, tmp_path / "ocid")
    frames = list(read_ocid(tmp_path / "ocid"))
    pipe = load_library(library).pipeline
    expected = [
        (f"{f.sequence.relative_to(tmp_path / 'ocid').as_posix()}/{f.stem}", r)
        for f in frames
        for r in recognise_clouds(
            pipe, extract_objects(f.depth, f.labels), unknown_threshold="auto"
        )
    ]
    code, out, _ = run(
        capsys, "recognize", "--library", library, "--frames", tmp_path / "ocid", "--json", "-q"
    )
    assert code == 0
    got = [json.loads(line) for line in out.splitlines()]
    assert [(g.pop("frame"), g) for g in got] == expected
    assert len({name for name, _ in expected}) == len(frames) == 2
    # the same frames as depth/label pairs
    depths = [f.sequence / "depth" / f"{f.stem}.png" for f in frames]
    labels = [f.sequence / "label" / f"{f.stem}.png" for f in frames]
    code, text, _ = run(
        capsys, "recognize", "--library", library, "--depth", *depths, "--labels", *labels, "-q"
    )
    assert code == 0
    rows = [line.split("\t") for line in text.splitlines()]
    assert [(r[1], r[2]) for r in rows] == [(str(r["id"]), r["object"]) for _, r in expected]
    assert [r[0] for r in rows] == [str(depths[0])] * sum(
        n.endswith(frames[0].stem) for n, _ in expected
    ) + [str(depths[1])] * sum(n.endswith(frames[1].stem) for n, _ in expected)
    code, _, err = run(
        capsys, "recognize", "--library", library, "--depth", *depths, "--labels", labels[0]
    )
    assert_one_line_error(code, err, "2 depth and 1 label")


def test_recognize_without_labels_segments_the_depth(library, scenes, tmp_path, capsys):
    frame, depth, _ = frame_files(scenes, tmp_path)
    saved = tmp_path / "used.png"
    code, out, err = run(
        capsys,
        "recognize",
        "--library",
        library,
        "--depth",
        depth,
        "--save-labels",
        saved,
        "--json",
    )
    assert code == 0
    assert "segmenting the table top" in err
    used = np.asarray(Image.open(saved))
    np.testing.assert_array_equal(used, segment_tabletop(frame.depth))
    results = [json.loads(line) for line in out.splitlines()]
    # one answer per segment, the same as the library gives on the segments' clouds
    clouds = extract_objects(frame.depth, used)
    assert [r["id"] for r in results] == [c.instance_id for c in clouds]
    assert len(results) >= 1
    assert all(r["id"] >= 3 for r in results)
    pipe = load_library(library).pipeline
    assert results == [
        {"frame": str(depth), **r}
        for r in recognise_clouds(pipe, clouds, unknown_threshold="auto")
    ]
    # with the labels given, nothing is segmented and --save-labels writes them unchanged
    code, _, err = run(
        capsys,
        "recognize",
        "--library",
        library,
        "--depth",
        depth,
        "--labels",
        frame.sequence / "label" / f"{frame.stem}.png",
        "--save-labels",
        saved,
    )
    assert code == 0
    assert "segmenting" not in err
    np.testing.assert_array_equal(np.asarray(Image.open(saved)), frame.labels)


def test_recognize_errors(library, scenes, tmp_path, capsys):
    _, depth, labels = frame_files(scenes, tmp_path)
    base = ["recognize", "--library", library, "--depth", depth, "--labels", labels]

    code, _, err = run(capsys, *base[:2], tmp_path / "missing.skops", *base[3:])
    assert_one_line_error(code, err, "missing.skops", "does not exist")

    code, _, err = run(capsys, *base[:4], tmp_path / "missing.png", *base[5:])
    assert_one_line_error(code, err, "missing.png")

    code, _, err = run(capsys, *base[:3])
    assert_one_line_error(code, err, "--frames")

    eight = tmp_path / "depth8.png"
    Image.fromarray((np.asarray(Image.open(depth)) // 256).astype(np.uint8)).save(eight)
    code, _, err = run(capsys, *base[:4], eight, *base[5:])
    assert_one_line_error(code, err, "depth8.png", "8-bit")

    junk = tmp_path / "junk.joblib"
    junk.write_bytes(b"not a library at all")
    code, _, err = run(capsys, *base[:2], junk, *base[3:], "--trusted")
    assert_one_line_error(code, err, "'" + str(junk) + "'", "not readable")

    # a joblib (pickle) file loads only when the user says it is trusted
    other = tmp_path / "other.joblib"
    joblib.dump({"something": 1}, other)
    code, _, err = run(capsys, *base[:2], other, *base[3:])
    assert_one_line_error(code, err, "not a skops file", "--trusted")
    code, _, err = run(capsys, *base[:2], other, *base[3:], "--trusted")
    assert_one_line_error(code, err, "not an skslice library")

    small = tmp_path / "small.png"
    Image.fromarray(np.zeros((10, 10), dtype=np.uint16)).save(small)
    code, _, err = run(capsys, *base[:6], small)
    assert_one_line_error(code, err, "differ in size")


def test_main_returns_one_on_error_as_a_subprocess_would(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "skslice.cli",
            "recognize",
            "--library",
            str(tmp_path / "x"),
            "--depth",
            "d.png",
            "--labels",
            "l.png",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1
    assert "does not exist" in proc.stderr
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# evaluate-ocid
# ---------------------------------------------------------------------------
def test_evaluate_ocid_on_a_synthetic_tree(scenes, tmp_path, capsys):
    root = tmp_path / "ocid"
    present = [[o.label_id for o in s.objects if (s.labels == o.label_id).any()] for s in scenes]
    # an object in sight in the second frame becomes a timer (no mesh: skipped), and the
    # first frame gets a timer that is absent from its label image (not counted)
    timer = present[1][0]
    tsv = synthetic_ocid(
        scenes, root, extra=[(0, 40, "076_timer")], rename=(1, timer, "076_timer")
    )
    out = tmp_path / "out"
    code, text, _ = run(
        capsys, "evaluate-ocid", root, "--annotations", tsv, "--json", "-q", "--out", out, *GRID
    )
    assert code == 0
    report = json.loads(text)
    check_schema(report)
    assert len(report["sequences"]) == 2
    assert [s["n"] for s in report["sequences"]] == [len(present[0]), len(present[1]) - 1]
    assert [s["skipped"] for s in report["sequences"]] == [0, 1]
    assert [s["absent"] for s in report["sequences"]] == [
        len(scenes[0].objects) - len(present[0]) + 1,
        len(scenes[1].objects) - len(present[1]),
    ]
    assert report["per_object"]["076_timer"] == {
        "n": 0,
        "correct": 0,
        "accuracy": None,
        "skipped": 1,
    }
    assert report["config"]["protocol"] == "sequence"
    assert report["config"]["training"]["azimuth_step"] == 90.0
    assert sorted(p.name for p in out.iterdir()) == [
        "ocid_sequence.json",
        "ocid_sequence_instances.tsv",
    ]
    assert json.loads((out / "ocid_sequence.json").read_text())["overall"] == report["overall"]
    lines = (out / "ocid_sequence_instances.tsv").read_text().splitlines()
    assert len(lines) == 1 + report["overall"]["n"]

    # without --unknown-threshold, every instance gets an object (the paper's protocol)
    assert report["overall"]["abstained"] == 0
    assert report["config"]["unknown_threshold"] is None
    assert "unknown" not in report
    # --include-unknown: the timer is recognised too, at each library's own threshold
    code, text, _ = run(
        capsys,
        "evaluate-ocid",
        root,
        "--annotations",
        tsv,
        "--json",
        "-q",
        "--include-unknown",
        *GRID,
    )
    assert code == 0
    opened = json.loads(text)
    check_schema(opened)
    assert opened["config"]["unknown_threshold"] == "auto"
    assert opened["overall"]["n"] == report["overall"]["n"] + 1
    u = opened["unknown"]
    assert u["n"] == 1
    assert opened["per_object"]["076_timer"]["correct"] == u["rejected"]
    assert opened["overall"]["abstained"] == u["rejected"] + u["false_rejects"]
    code, text, _ = run(
        capsys,
        "evaluate-ocid",
        root,
        "--annotations",
        tsv,
        "--json",
        "-q",
        "--include-unknown",
        "--unknown-threshold",
        "1",
        *GRID,
    )
    certain = json.loads(text)
    assert certain["config"]["unknown_threshold"] == 1.0
    assert certain["overall"]["abstained"] >= opened["overall"]["abstained"]

    # the text table: one row per sequence and an overall row
    code, text, _ = run(capsys, "evaluate-ocid", root, "-q", *GRID)
    assert code == 0
    assert text.count("seq0") == 2
    assert f"{report['overall']['n']:9d}  {report['overall']['correct']:7d}" in text


def test_evaluate_ocid_protocol_all_with_a_mesh_folder(scenes, tmp_path, capsys):
    root = tmp_path / "ocid"
    synthetic_ocid(scenes, root)
    folder = tmp_path / "meshes"
    folder.mkdir()
    src = Path(skslice.__file__).parent / "datasets" / "data" / "meshes"
    for name in [*OBJECTS, "025_mug"]:
        shutil.copy(src / f"{name}.ply", folder / f"{name}.ply")
    code, text, _ = run(
        capsys,
        "evaluate-ocid",
        root,
        "--meshes",
        folder,
        "--protocol",
        "all",
        "--json",
        "-q",
        *GRID,
    )
    assert code == 0
    report = json.loads(text)
    check_schema(report)
    assert report["config"]["protocol"] == "all"
    # one library of every mesh in the folder, the mug included
    assert all(s["objects"] == sorted([*OBJECTS, "025_mug"]) for s in report["sequences"])


def test_evaluate_ocid_segment(scenes, tmp_path, capsys):
    root = tmp_path / "ocid"
    tsv = synthetic_ocid(scenes, root)
    code, text, _ = run(
        capsys, "evaluate-ocid", root, "--annotations", tsv, "--json", "-q", "--segment", *GRID
    )
    assert code == 0
    report = json.loads(text)
    check_schema(report)
    given = json.loads(
        run(capsys, "evaluate-ocid", root, "--annotations", tsv, "--json", "-q", *GRID)[1]
    )
    assert "segmentation" not in given
    assert given["config"]["segment"] is False
    # the same annotated instances are counted; the label images only score the segmentation
    assert report["overall"]["n"] == given["overall"]["n"]
    assert report["config"]["segment"] is True
    q = report["segmentation"]["overall"]
    assert q["n"] == report["overall"]["n"] + report["overall"]["skipped"]
    assert q["found"] >= q["n"] // 2
    assert 0.4 <= q["mean_iou"] <= 1.0
    assert sorted(report["segmentation"]["sequences"]) == [s["path"] for s in report["sequences"]]
    code, text, _ = run(
        capsys, "evaluate-ocid", root, "--annotations", tsv, "-q", "--segment", *GRID
    )
    assert code == 0
    assert "own segmentation" in text
    assert "found with IoU >= 0.7" in text


def test_evaluate_ocid_errors(scenes, tmp_path, capsys):
    root = tmp_path / "ocid"
    tsv = synthetic_ocid(scenes, root, extra=[(0, 3, "036_wood_blok")])
    code, _, err = run(capsys, "evaluate-ocid", root, "--annotations", tsv, *GRID)
    assert_one_line_error(code, err, "036_wood_blok")
    code, _, err = run(capsys, "evaluate-ocid", tmp_path / "nowhere", *GRID)
    assert_one_line_error(code, err, "nowhere")
    code, _, err = run(capsys, "evaluate-ocid", root, "--annotations", tmp_path / "no.tsv")
    assert_one_line_error(code, err, "no.tsv")
    bad = tmp_path / "bad.tsv"
    bad.write_text("frame\tobject\nx\ty\n")
    code, _, err = run(capsys, "evaluate-ocid", root, "--annotations", bad)
    assert_one_line_error(code, err, "label_id")
    # a depth image that is not 16-bit
    root = tmp_path / "ocid8"
    synthetic_ocid(scenes, root)
    depth = next(root.rglob("depth/*.png"))
    Image.fromarray(np.zeros((480, 640), dtype=np.uint8)).save(depth)
    code, _, err = run(capsys, "evaluate-ocid", root, *GRID)
    assert_one_line_error(code, err, "8-bit", depth.name)


# ---------------------------------------------------------------------------
# demo
# ---------------------------------------------------------------------------
def test_demo_small(tmp_path, capsys, monkeypatch):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    out = tmp_path / "out"
    code, text, _ = run(
        capsys, "demo", "--out", out, "--objects", *OBJECTS, "--scenes", "2", "--step", "90", "-q"
    )
    assert code == 0
    assert list(cwd.iterdir()) == []  # nothing written outside --out
    assert sorted(p.name for p in out.iterdir()) == ["skslice_demo.png", "skslice_demo.tsv"]
    with Image.open(out / "skslice_demo.png") as im:
        assert im.size[0] > 300
    rows = list(csv.DictReader(open(out / "skslice_demo.tsv"), delimiter="\t"))
    rec = [r for r in rows if r["extracted"] == "True"]
    correct = sum(r["predicted"] == r["object"] for r in rec)
    for name in OBJECTS:
        assert name in text
    assert f"{'overall':<24} {correct:3d}/{len(rec):<3d}" in text
    assert "occluded (>10% hidden)" in text
    assert "not occluded" in text


def test_parser_lists_the_four_commands():
    text = build_parser().format_help()
    for cmd in ("demo", "train", "recognize", "evaluate-ocid"):
        assert cmd in text
