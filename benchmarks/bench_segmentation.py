"""Table-top segmentation from depth alone (``skslice.scene.segment_tabletop``), measured.

On the real OCID frames of ../shared/data/ocid (two sequences, 9 frames, 34 instances) and on
two sets of synthetic cluttered scenes of 10 bundled YCB meshes (exact labels): clean depth with
objects at least 5 mm apart, and depth with sensor noise (``DepthNoise()``: independent noise,
disparity steps, whole millimetres) with objects allowed to touch (``min_gap=0``):

- per-instance IoU with the annotated mask, the share found with IoU >= 0.7, merges (two objects
  in one segment) and splits, by hidden fraction (synthetic) or annotated occlusion (real);
- the two ways of splitting the points into objects (``method="components"``, ``"dbscan"``);
- CPU time per 640x480 frame on one thread;
- with ``--sweep``: each parameter varied around its default, on the first 50 scenes of each
  synthetic set and both real sequences;
- with ``--recognition``: end-to-end accuracy with the frame's own labels against the
  segmentation (a library per real sequence of its annotated objects; one library of the 10
  meshes for the synthetic scenes; each annotated object takes the prediction of the segment
  matched to it, an object with no segment counts as wrong), and per real instance its cloud
  from the given label against the one from its own segment.

    OMP_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_segmentation.py \
        [--scenes 200] [--touching 100] [--seed 3] [--sweep] [--recognition] [--step DEG]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

import numpy as np

from skslice import DepthNoise
from skslice.datasets import (
    BENCHMARK_OBJECTS,
    BUNDLED_MESHES,
    load_meshes,
    make_cluttered_scenes,
    read_ocid,
)
from skslice.evaluation import (
    frame_clouds,
    recognise_clouds,
    recognise_frame,
    recognise_segmented,
)
from skslice.scene import fit_table_plane, match_segments, segment_tabletop

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(
    os.environ.get("SKSLICE_SHARED_DATA")
    or next(
        (
            p
            for p in (ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data")
            if p.is_dir()
        ),
        ROOT.parent / "shared" / "data",
    )
)
BINS = [(0.0, 0.1), (0.1, 0.3), (0.3, 0.5), (0.5, 1.01)]
SWEEP = {
    "crease_depth": [None, 0.001, 0.0015, 0.002, 0.003],
    "crease_length": [5, 7, 9, 11],
    "crease_offset": [1, 2, 3],
    "crease_quantile": [0.0, 0.8, 0.9, 0.95, 0.99],
    "crease_strong": [1.0, 1.5, 2.0, 3.0],
    "max_distance": [0.0075, 0.01, 0.015],
    "min_height": [0.008, 0.012, 0.016],
}


def real_frames() -> list:
    root = DATA / "ocid"
    return list(read_ocid(root)) if (root / "YCB10").is_dir() else []


def score_real(frames: list, **params) -> list[dict]:
    """One row per annotated instance: sequence, occlusion level, IoU, merged, split."""
    rows = []
    for f in frames:
        seg = segment_tabletop(f.depth, **params)
        level = {r["label_id"]: r["occlusion"] for r in f.annotations}
        for m in match_segments(seg, f.labels.astype(np.int64), ignore=f.ignore):
            rows.append({**m, "sequence": f.sequence.name, "level": level.get(m["id"], "?")})
    return rows


def score_scenes(scenes: list, **params) -> tuple[list[dict], list[float]]:
    """One row per object of the scenes (IoU, merged, split, hidden), and CPU seconds a frame."""
    rows, times = [], []
    for sc in scenes:
        t0 = time.process_time()
        seg = segment_tabletop(sc.depth, sc.intrinsics, **params)
        times.append(time.process_time() - t0)
        by_id = {m["id"]: m for m in match_segments(seg, sc.labels.astype(np.int64))}
        for o in sc.objects:
            if o.visible_pixels == 0:
                continue
            m = by_id.get(o.label_id, {"iou": 0.0, "merged": False, "split": False})
            rows.append({**m, "hidden": o.hidden_fraction})
    return rows, times


def _summary(rows: list[dict]) -> str:
    if not rows:
        return "n=0"
    iou = np.array([r["iou"] for r in rows])
    return (
        f"found {np.mean(iou >= 0.7):6.1%} (n={iou.size:4d})  mean IoU {iou.mean():.3f}  "
        f"merged {np.mean([r['merged'] for r in rows]):5.1%}  "
        f"split {np.mean([r['split'] for r in rows]):5.1%}"
    )


def report_quality(frames: list, scenes: list, touching: list, method: str) -> None:
    print(f"\n== method={method!r}")
    times = []
    for name, part_scenes in (("synthetic", scenes), ("noisy, touching", touching)):
        if not part_scenes:
            continue
        rows, t = score_scenes(part_scenes, method=method)
        times += t
        vis = [r for r in rows if r["hidden"] <= 0.3]
        print(f"{name}, >= 70 % visible".ljust(32), _summary(vis))
        for lo, hi in BINS:
            part = [r for r in rows if lo <= r["hidden"] < hi]
            print(f"  hidden {lo:.0%}-{min(hi, 1):.0%}".ljust(32), _summary(part))
    t = np.array(times) * 1000
    print(
        f"CPU time per frame: median {np.median(t):.0f} ms, 90th percentile "
        f"{np.percentile(t, 90):.0f} ms, max {t.max():.0f} ms ({t.size} synthetic frames of "
        f"{scenes[0].depth.shape[1]}x{scenes[0].depth.shape[0]})"
    )
    if frames:
        real = score_real(frames, method=method)
        print(f"real, all annotated instances   {_summary(real)}")
        for key in ("seqC", "seqA"):
            print(f"  {key}".ljust(32), _summary([r for r in real if r["sequence"] == key]))
        for level in ("none", "partial", "heavy"):
            part = [r for r in real if r["level"] == level]
            if part:
                print(f"  occlusion {level}".ljust(32), _summary(part))


def _cell(rows: list[dict]) -> str:
    """Found share (n), merged share, split share of ``rows``."""
    if not rows:
        return "-"
    iou = np.array([r["iou"] for r in rows])
    merged = np.mean([r["merged"] for r in rows])
    split = np.mean([r["split"] for r in rows])
    return f"{np.mean(iou >= 0.7):6.1%} (n={iou.size}) M {merged:5.1%} S {split:5.1%}"


def sweep(frames: list, scenes: list, touching: list) -> None:
    print(
        "\n== one parameter at a time around the defaults (found = IoU >= 0.7; M merged, S split)"
    )
    print("parameter       value    synthetic >=70% visible | noisy touching >=70% | seqC | seqA")
    for name, values in SWEEP.items():
        for v in values:
            cells = []
            for sc in (scenes, touching):
                rows, _ = score_scenes(sc, **{name: v})
                cells.append(_cell([r for r in rows if r["hidden"] <= 0.3]))
            real = score_real(frames, **{name: v}) if frames else []
            cells += [_cell([r for r in real if r["sequence"] == k]) for k in ("seqC", "seqA")]
            print(f"{name:15s} {v!s:8s}", " | ".join(cells), flush=True)


def end_to_end(pipe, depth, truth, names: dict, intrinsics=None) -> list[tuple]:
    """(object id, right with the given labels, right with own segmentation) per named object.

    An object that extraction (given labels) or the segmentation misses counts as wrong.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        given = {r["id"]: r["object"] for r in recognise_frame(pipe, depth, truth, intrinsics)}
        _, _, matches = recognise_segmented(pipe, depth, truth, intrinsics)
    own = {i: m["record"]["object"] for i, m in matches.items() if m["record"] is not None}
    return [(i, given.get(i) == n, own.get(i) == n) for i, n in names.items()]


def compare_clouds(pipe, frame, names: dict) -> list[str]:
    """Return one line per named instance of a real frame: given label against own segment.

    Its cloud from the given label and from the matched own segment: points, lowest and
    highest point above the table plane fitted to the table label, pixels with depth only
    one of the two masks has (and the given labels of the own segment's extra pixels), and
    the answer with each.
    """
    depth, truth = frame.depth, frame.labels
    plane = fit_table_plane(depth, truth)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        given, _ = frame_clouds(depth, truth)
        seg, _, matches = recognise_segmented(pipe, depth, truth)
        answers = {r["id"]: r for r in recognise_clouds(pipe, list(given.values()))}
        own, _ = frame_clouds(depth, seg)
    lines = []
    for i, name in names.items():
        m = matches.get(i)
        g, o = given.get(i), own.get(m["segment"]) if m and m["segment"] else None
        if g is None:
            continue
        gm = truth == i
        om = seg == m["segment"] if o is not None else np.zeros(truth.shape, dtype=bool)
        extra = om & ~gm & (depth > 0)
        other = np.unique(truth[extra])
        where = ",".join("table" if k == 2 else "background" if k == 1 else f"#{k}" for k in other)
        hg, ho = plane.distance(g.points), plane.distance(o.points) if o else np.zeros(1)
        ra, ro = answers.get(i), m["record"] if m else None
        lines.append(
            f"  {frame.stem[-8:]} {name[:22]:22s} IoU {m['iou'] if m else 0:4.2f}  points "
            f"{g.points.shape[0]:5d}/{o.points.shape[0] if o else 0:5d}  lowest "
            f"{1000 * hg.min():5.1f}/{1000 * ho.min():5.1f} mm  highest {1000 * hg.max():5.1f}/"
            f"{1000 * ho.max():5.1f} mm  own only {int(extra.sum()):4d} ({where or '-'})  "
            f"given only {int((gm & ~om & (depth > 0)).sum()):4d}  answer "
            f"{_answer(ra, name)} / {_answer(ro, name)}"
        )
    return lines


def _answer(record, name: str) -> str:
    if record is None:
        return "none"
    mark = "right" if record["object"] == name else "WRONG"
    return f"{mark} {record['object'][:16]} {record['probability']:.2f}"


def recognition(frames: list, scenes: list, step: float | None = None) -> None:
    from skslice.training import TrainingConfig, train_library

    config = TrainingConfig()
    if step is not None:
        config = config.replace(azimuth_step=step, elevation_step=step)

    print("\n== end-to-end recognition: given labels against own segmentation")
    if frames:
        for seq in sorted({f.sequence for f in frames}):
            fs = [f for f in frames if f.sequence == seq]
            names = sorted({n for f in fs for n in f.objects.values()})
            meshes = load_meshes([n for n in names if n in BUNDLED_MESHES])
            t0 = time.perf_counter()
            pipe = train_library(meshes, config)
            res = [
                r
                for f in fs
                for r in end_to_end(
                    pipe, f.depth, f.labels, {i: n for i, n in f.objects.items() if n in meshes}
                )
            ]
            g, o = sum(r[1] for r in res), sum(r[2] for r in res)
            print(
                f"real {seq.name}: {len(meshes)} objects (library {time.perf_counter() - t0:.0f}"
                f" s), {len(res)} instances: given labels {g}/{len(res)} = "
                f"{g / len(res):.1%}, own segmentation {o}/{len(res)} = {o / len(res):.1%}"
            )
            print("  per instance, given label / own segment:")
            for f in fs:
                names = {i: n for i, n in f.objects.items() if n in meshes}
                for line in compare_clouds(pipe, f, names):
                    print(line)
    t0 = time.perf_counter()
    pipe = train_library(load_meshes(BENCHMARK_OBJECTS), config)
    res = []
    for sc in scenes:
        names = {o.label_id: o.name for o in sc.objects if o.hidden_fraction <= 0.7}
        hidden = {o.label_id: o.hidden_fraction for o in sc.objects}
        res += [
            (*r, hidden[r[0]]) for r in end_to_end(pipe, sc.depth, sc.labels, names, sc.intrinsics)
        ]
    print(
        f"synthetic: library of {len(BENCHMARK_OBJECTS)} objects "
        f"({time.perf_counter() - t0:.0f} s), "
        f"{len(res)} objects at least 30 % visible"
    )
    for lo, hi in [(0.0, 0.71)] + BINS[:3] + [(0.5, 0.71)]:
        part = [r for r in res if lo <= r[3] < hi]
        if part:
            g, o = np.mean([r[1] for r in part]), np.mean([r[2] for r in part])
            print(
                f"  hidden {lo:.0%}-{min(hi, 0.7):.0%} (n={len(part)}): given labels {g:.1%}, "
                f"own segmentation {o:.1%}, difference {100 * (o - g):+.1f} points"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=200)
    ap.add_argument("--touching", type=int, default=100, help="noisy scenes, objects touching")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--sweep", action="store_true")
    ap.add_argument("--recognition", action="store_true")
    ap.add_argument(
        "--step",
        type=float,
        default=None,
        help="training grid step, degrees (default: the training defaults)",
    )
    ap.add_argument("--methods", nargs="+", default=["components", "dbscan"])
    args = ap.parse_args()
    t0 = time.perf_counter()
    scenes = make_cluttered_scenes(
        load_meshes(BENCHMARK_OBJECTS), args.scenes, random_state=args.seed
    )
    touching = make_cluttered_scenes(
        load_meshes(BENCHMARK_OBJECTS),
        args.touching,
        random_state=args.seed + 1,
        noise=DepthNoise(),
        min_gap=0.0,
    )
    frames = real_frames()
    n_obj = sum(o.visible_pixels > 0 for sc in scenes for o in sc.objects)
    n_touch = sum(o.visible_pixels > 0 for sc in touching for o in sc.objects)
    print(
        f"{len(scenes)} synthetic scenes (seed {args.seed}, {n_obj} objects in view) and "
        f"{len(touching)} noisy ones with touching objects (seed {args.seed + 1}, {n_touch} "
        f"objects), {time.perf_counter() - t0:.0f} s to render; {len(frames)} real frames"
    )
    for method in args.methods:
        report_quality(frames, scenes, touching, method)
    if args.sweep:
        sweep(frames, scenes[:50], touching[:50])
    if args.recognition:
        recognition(frames, scenes, args.step)


if __name__ == "__main__":
    main()
