"""The ``skslice`` command: ``demo``, ``train``, ``recognize`` and ``evaluate-ocid``.

Every library is trained through :func:`skslice._train.train_library` (the one
place that holds the training-view options) on a
:func:`~skslice.slicing_pipeline` with its defaults, unless descriptor options
are given. Errors a user can make (missing files, an 8-bit depth image, an
annotations file naming unknown objects, a library from another skslice
version) end the command with one line on stderr and a non-zero exit code.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
import warnings
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from ._labels import TABLE_IGNORE

__all__ = ["main"]

#: Marks a file written by ``skslice train``.
LIBRARY_FORMAT = "skslice-library"

#: YCB objects of OCID's scenes that have no usable mesh: known names whose
#: instances ``evaluate-ocid`` counts as skipped (DESIGN.md §4).
UNMESHED_OBJECTS = ("001_chips_can", "076_timer")

#: The objects of ``skslice demo``: six bundled meshes of distinct shapes.
DEMO_OBJECTS = (
    "003_cracker_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "025_mug",
    "035_power_drill",
    "077_rubiks_cube",
)
#: The demo's viewpoint grid step (degrees): coarse, so that the demo stays short.
DEMO_STEP = 30.0
DEMO_SCENES = 12
DEMO_SEED = 0

EXIT_ERROR = 1


class CLIError(Exception):
    """An error reported to the user in one line, without a traceback."""


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------
def _say(args, *parts) -> None:
    if not getattr(args, "quiet", False):
        print(*parts, file=sys.stderr, flush=True)


def _names(values) -> list[str] | None:
    """``--objects a b,c`` -> ``["a", "b", "c"]``."""
    if not values:
        return None
    out = [n.strip() for v in values for n in v.split(",") if n.strip()]
    return out or None


def _parse_value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _pipeline_params(args) -> dict:
    params: dict[str, Any] = {}
    for opt, key in (
        ("thickness", "slice__thickness"),
        ("column_width", "persistence__column_width"),
        ("pixel_size", "image__pixel_size"),
    ):
        value = getattr(args, opt, None)
        if value is not None:
            params[key] = value
    for item in getattr(args, "param", None) or []:
        if "=" not in item:
            raise CLIError(f"--param {item!r}: expected step__name=value")
        key, value = item.split("=", 1)
        params[key.strip()] = _parse_value(value.strip())
    if params:
        from ._pipeline import slicing_pipeline

        slicing_pipeline(**params)  # unknown or invalid names fail here, before any work
    return params


def _train_options(args) -> dict:
    opts: dict[str, Any] = {
        "azimuth_step": getattr(args, "azimuth_step", None),
        "elevation_step": getattr(args, "elevation_step", None),
        "n_jobs": getattr(args, "n_jobs", None),
        "progress": not getattr(args, "quiet", False),
    }
    if getattr(args, "no_mirror", False):
        opts["mirror"] = False
    if getattr(args, "noise", False):
        opts["noise"] = True
    view_sets = getattr(args, "view_sets", None)
    if view_sets is not None:
        opts["view_sets"] = view_sets
    return opts


def _load_meshes(folder, names):
    from .datasets import load_meshes

    try:
        return load_meshes(names, path=folder)
    except FileNotFoundError as exc:
        raise CLIError(str(exc).strip("'\"")) from None


def _available_meshes(folder) -> list[str]:
    """Names of the meshes in ``folder`` (None: the bundled ones), without loading them."""
    from .datasets import BUNDLED_MESHES
    from .datasets._meshes import _mesh_files

    if folder is None:
        return list(BUNDLED_MESHES)
    path = Path(folder)
    if path.is_file():
        return [path.stem]
    if not path.is_dir():
        raise CLIError(f"no such mesh folder: {str(path)!r}")
    names = list(_mesh_files(path))
    if not names:
        raise CLIError(f"no mesh files in {str(path)!r}")
    return names


def _intrinsics(args, shape):
    from ._camera import Intrinsics

    h, w = shape
    if args.intrinsics is None:
        base = Intrinsics.ocid()
        if (base.height, base.width) == (h, w):
            return base
        # OCID's focal length, principal point at the centre of this image
        return Intrinsics(base.fx, base.fy, (w - 1) / 2, (h - 1) / 2, w, h)
    fx, fy, cx, cy = args.intrinsics
    return Intrinsics(fx, fy, cx, cy, w, h)


def _progress(iterable, args, **kw):
    from tqdm.auto import tqdm

    return tqdm(iterable, disable=getattr(args, "quiet", False), file=sys.stderr, **kw)


def _extract(depth, labels, K, ignore):
    """Object clouds of a frame and the warnings raised on the way (as one-line notes)."""
    from .scene import extract_objects

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        clouds = extract_objects(depth, labels, K, ignore=ignore)
    notes = [str(w.message).splitlines()[0] for w in caught]
    return clouds, notes


# ---------------------------------------------------------------------------
# libraries on disk
# ---------------------------------------------------------------------------
def save_library(pipe, path, objects, config) -> Path:
    """Write a fitted pipeline as a library file (``joblib.dump`` of a dict)."""
    import joblib

    from . import __version__
    from ._train import describe_config

    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    joblib.dump(
        {
            "format": LIBRARY_FORMAT,
            "skslice_version": __version__,
            "pipeline": pipe,
            "objects": [str(o) for o in objects],
            "training": describe_config(config),
        },
        path,
    )
    return path


def load_library(path) -> dict:
    """Read a library file written by :func:`save_library`; CLIError if it is not one."""
    import joblib

    from . import __version__

    path = Path(path)
    if not path.is_file():
        raise CLIError(f"library file {str(path)!r} does not exist")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = joblib.load(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise CLIError(
            f"{str(path)!r} is not a readable skslice library ({type(exc).__name__}: {msg}); "
            "it may come from another skslice version: train it again with 'skslice train'"
        ) from None
    if not isinstance(data, dict) or data.get("format") != LIBRARY_FORMAT:
        raise CLIError(f"{str(path)!r} is not an skslice library (written by 'skslice train')")
    version = data.get("skslice_version")
    if version != __version__:
        raise CLIError(
            f"library {str(path)!r} was written by skslice {version}, this is skslice "
            f"{__version__}: train it again with 'skslice train'"
        )
    return data


# ---------------------------------------------------------------------------
# recognition
# ---------------------------------------------------------------------------
class _OneObject:
    """Stands in for a library when a sequence holds a single object with a mesh."""

    def __init__(self, name):
        self.classes_ = np.array([name])


def recognise(pipe, clouds) -> list[dict]:
    """Recognise object clouds; one dict per cloud (same order).

    Keys: ``id``, ``object``, ``probability``, ``occluded``, ``n_slices`` (the
    slice count of the model whose answer was taken), ``observed_slices``,
    ``view_set`` (of that model) and ``view_sets`` (all consulted), ``error``
    (None, or why the cloud could not be described).
    """
    if not clouds:
        return []
    if isinstance(pipe, _OneObject):
        return [
            {
                "id": int(c.instance_id) if c.instance_id is not None else i,
                "object": str(pipe.classes_[0]),
                "probability": 1.0,
                "occluded": None if c.occluded is None else bool(c.occluded),
                "n_slices": None,
                "observed_slices": None,
                "view_set": None,
                "view_sets": [],
                "error": None,
            }
            for i, c in enumerate(clouds)
        ]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            batch = pipe[:-1].transform(clouds)
            consulted = pipe[-1].explain(batch)
    except ValueError:
        if len(clouds) == 1:
            raise
        out = []
        for c in clouds:
            try:
                out.extend(recognise(pipe, [c]))
            except ValueError as exc:
                out.append(_failed(c, len(out), exc))
        return out
    out = []
    for i, (cloud, entries) in enumerate(zip(clouds, consulted)):
        best = next(e for e in entries if e["chosen"])
        out.append(
            {
                "id": int(cloud.instance_id) if cloud.instance_id is not None else i,
                "object": str(best["prediction"]),
                "probability": round(float(best["probability"]), 4),
                "occluded": None if cloud.occluded is None else bool(cloud.occluded),
                "n_slices": int(best["n_slices"]),
                "observed_slices": int(batch.n_observed_slices[i]),
                "view_set": str(best["view_set"]),
                "view_sets": [str(e["view_set"]) for e in entries],
                "error": None,
            }
        )
    return out


def _failed(cloud, i, exc) -> dict:
    return {
        "id": int(cloud.instance_id) if cloud.instance_id is not None else i,
        "object": None,
        "probability": 0.0,
        "occluded": None if cloud.occluded is None else bool(cloud.occluded),
        "n_slices": None,
        "observed_slices": None,
        "view_set": None,
        "view_sets": [],
        "error": str(exc).splitlines()[0],
    }


# ---------------------------------------------------------------------------
# train
# ---------------------------------------------------------------------------
def cmd_train(args) -> int:
    from ._train import train_library

    names = _names(args.objects)
    available = _available_meshes(args.meshes)
    if names:
        missing = [n for n in names if n not in available]
        if missing:
            raise CLIError(
                f"unknown object(s) {', '.join(missing)}: no such mesh in "
                f"{args.meshes or 'the bundled meshes'}"
            )
    params = _pipeline_params(args)
    meshes = _load_meshes(args.meshes, names)
    if len(meshes) < 2:
        raise CLIError(f"a library needs at least two objects, got {sorted(meshes)}")
    _say(args, f"training a library of {len(meshes)} objects")
    t0 = time.perf_counter()
    pipe = train_library(meshes, **_train_options(args), **params)
    path = save_library(pipe, args.out, list(meshes), pipe.training_config_)
    _say(args, f"wrote {path} ({len(meshes)} objects, {time.perf_counter() - t0:.0f} s)")
    return 0


# ---------------------------------------------------------------------------
# recognize
# ---------------------------------------------------------------------------
def _read_image(path, kind):
    from .datasets._ocid import read_png

    path = Path(path)
    if not path.is_file():
        raise CLIError(f"{kind} image {str(path)!r} does not exist")
    return read_png(path, kind)


def cmd_recognize(args) -> int:
    lib = load_library(args.library)
    depth = _read_image(args.depth, "depth")
    labels = _read_image(args.labels, "label")
    if depth.shape != labels.shape:
        raise CLIError(
            f"depth image {depth.shape[1]}x{depth.shape[0]} and label image "
            f"{labels.shape[1]}x{labels.shape[0]} differ in size"
        )
    K = _intrinsics(args, depth.shape)
    clouds, notes = _extract(depth, labels, K, tuple(args.ignore))
    for note in notes:
        _say(args, f"note: {note}")
    results = recognise(lib["pipeline"], clouds)
    for r in results:
        if args.json:
            print(json.dumps(r))
        elif r["error"] is not None:
            print(f"{r['id']}\t-\t0.000\toccluded={_yn(r['occluded'])}\t-\t-\t({r['error']})")
        else:
            print(
                f"{r['id']}\t{r['object']}\t{r['probability']:.3f}\t"
                f"occluded={_yn(r['occluded'])}\tslices={r['n_slices']}\t"
                f"view_sets={','.join(r['view_sets'])}"
            )
    if not results:
        _say(args, "no object instances found in the label image")
    return 0


def _yn(flag) -> str:
    return "?" if flag is None else ("yes" if flag else "no")


# ---------------------------------------------------------------------------
# evaluate-ocid
# ---------------------------------------------------------------------------
def _acc(correct: int, n: int) -> float | None:
    return round(correct / n, 4) if n else None


def _pct(x) -> str:
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def cmd_evaluate_ocid(args) -> int:
    from .datasets import read_ocid
    from .datasets._ocid import _read_annotations

    root = Path(args.root)
    if not root.is_dir():
        raise CLIError(f"OCID root {str(root)!r} is not a folder")
    ann_path = Path(args.annotations) if args.annotations else root / "annotations.tsv"
    if not ann_path.is_file():
        raise CLIError(f"annotations file {str(ann_path)!r} does not exist")
    annotations = _read_annotations(ann_path)
    available = set(_available_meshes(args.meshes))
    named = sorted({r["object"] for rows in annotations.values() for r in rows})
    known = available | set(UNMESHED_OBJECTS) | set(_names(args.skip_objects) or ())
    unknown = [n for n in named if n not in known]
    if unknown:
        raise CLIError(
            f"annotations file {str(ann_path)!r} names object(s) with no mesh in "
            f"{args.meshes or 'the bundled meshes'} and not known to lack one: "
            f"{', '.join(unknown)} (a typo? --skip-objects counts them as skipped)"
        )

    # frames by sequence (read_ocid yields them sequence by sequence)
    sequences: dict[Path, list] = {}
    for frame in read_ocid(root, ann_path):
        sequences.setdefault(frame.sequence, []).append(frame)
    if not sequences:
        raise CLIError(f"no OCID sequences (folders holding depth/ and label/) under {root}")
    if not any(f.objects for frames in sequences.values() for f in frames):
        raise CLIError(
            f"no frame under {root} has an annotation in {str(ann_path)!r} "
            "(do the 'frame' stems match the file names?)"
        )

    from ._train import train_library

    opts = _train_options(args)
    params = _pipeline_params(args)
    t0 = time.perf_counter()
    shared = None
    config = None
    if args.protocol == "all":
        meshes = _load_meshes(args.meshes, sorted(available))
        _say(args, f"training one library of all {len(meshes)} objects")
        shared = train_library(meshes, **opts, **params)
        config = shared.training_config_

    seq_rows, instances = [], []
    trained: dict = {}  # in memory only: sequences of the same objects share a library
    per_object = defaultdict(Counter)
    for seq, frames in sequences.items():
        rel = seq.relative_to(root).as_posix() if seq != root else "."
        names = sorted({n for f in frames for n in f.objects.values()})
        meshed = [n for n in names if n in available]
        if shared is not None:
            pipe = shared
        elif tuple(meshed) in trained:
            pipe = trained[tuple(meshed)]  # the same objects as an earlier sequence
        elif len(meshed) >= 2:
            _say(args, f"{rel}: training a library of {len(meshed)} objects")
            pipe = train_library(_load_meshes(args.meshes, meshed), **opts, **params)
            trained[tuple(meshed)] = pipe
            config = pipe.training_config_
        elif len(meshed) == 1:
            _say(args, f"{rel}: a single object with a mesh, {meshed[0]}: nothing to tell apart")
            pipe = _OneObject(meshed[0])
        else:
            pipe = None
        n = correct = skipped = missed = absent = 0
        annotated = [f for f in frames if f.objects]
        for frame in _progress(annotated, args, desc=f"recognising {rel}", unit="frame"):
            present = set(frame.instance_ids)
            absent += sum(i not in present for i in frame.objects)
            here = {i: o for i, o in frame.objects.items() if i in present}
            wanted = {i: o for i, o in here.items() if o in available}
            skipped += len(here) - len(wanted)
            for o in here.values():
                if o not in available:
                    per_object[o]["skipped"] += 1
            if not wanted:
                continue
            K = _intrinsics(args, frame.depth.shape)
            clouds, _ = _extract(frame.depth, frame.labels, K, frame.ignore)
            clouds = [c for c in clouds if c.instance_id in wanted]
            found = {r["id"]: r for r in recognise(pipe, clouds)}
            occl = {int(r["label_id"]): r.get("occlusion") for r in frame.annotations}
            for i, truth in sorted(wanted.items()):
                r = found.get(i)
                pred = None if r is None else r["object"]
                ok = pred == truth
                n += 1
                correct += ok
                missed += r is None
                per_object[truth]["n"] += 1
                per_object[truth]["correct"] += ok
                instances.append(
                    {
                        "sequence": rel,
                        "frame": frame.stem,
                        "label_id": int(i),
                        "object": truth,
                        "predicted": pred,
                        "correct": bool(ok),
                        "probability": None if r is None else r["probability"],
                        "occluded": None if r is None else r["occluded"],
                        "occlusion": occl.get(int(i)),
                        "n_slices": None if r is None else r["n_slices"],
                        "view_sets": [] if r is None else r["view_sets"],
                    }
                )
        seq_rows.append(
            {
                "path": rel,
                "n": n,
                "correct": int(correct),
                "accuracy": _acc(correct, n),
                "skipped": skipped,
                "missed": missed,
                "absent": absent,
                "objects": meshed if shared is None else sorted(available),
            }
        )
    elapsed = time.perf_counter() - t0

    n = sum(s["n"] for s in seq_rows)
    correct = sum(s["correct"] for s in seq_rows)
    accs = [s["accuracy"] for s in seq_rows if s["accuracy"] is not None]
    split = {}
    for key, sel in (
        ("occluded", lambda r: r["occluded"] is True),
        ("not_occluded", lambda r: r["occluded"] is False),
    ):
        rows = [r for r in instances if sel(r)]
        k = sum(r["correct"] for r in rows)
        split[key] = {"n": len(rows), "correct": k, "accuracy": _acc(k, len(rows))}
    by_level = defaultdict(list)
    for r in instances:
        if r["occlusion"]:
            by_level[r["occlusion"]].append(r["correct"])
    from ._train import describe_config

    report = {
        "sequences": seq_rows,
        "overall": {
            "n": n,
            "correct": int(correct),
            "accuracy": _acc(correct, n),
            "skipped": sum(s["skipped"] for s in seq_rows),
            "missed": sum(s["missed"] for s in seq_rows),
            "absent": sum(s["absent"] for s in seq_rows),
            "mean_sequence_accuracy": round(float(np.mean(accs)), 4) if accs else None,
        },
        "per_object": {
            name: {
                "n": c["n"],
                "correct": c["correct"],
                "accuracy": _acc(c["correct"], c["n"]),
                "skipped": c["skipped"],
            }
            for name, c in sorted(per_object.items())
        },
        "by_occlusion": {
            "flag": split,
            "annotation": {
                lvl: {"n": len(v), "correct": int(sum(v)), "accuracy": _acc(sum(v), len(v))}
                for lvl, v in sorted(by_level.items())
            },
        },
        "config": {
            "protocol": args.protocol,
            "root": str(root),
            "annotations": str(ann_path),
            "meshes": args.meshes or "bundled",
            "intrinsics": args.intrinsics or "ocid",
            "training": None if config is None else describe_config(config),
            "pipeline_params": {k: repr(v) for k, v in params.items()},
            "seconds": round(elapsed, 1),
        },
    }
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"ocid_{args.protocol}.json").write_text(json.dumps(report, indent=2) + "\n")
        with open(out / f"ocid_{args.protocol}_instances.tsv", "w", encoding="utf-8") as fh:
            cols = list(instances[0]) if instances else ["sequence"]
            fh.write("\t".join(cols) + "\n")
            for r in instances:
                fh.write("\t".join(_cell(r[c]) for c in cols) + "\n")
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        _print_report(report)
    return 0


def _cell(v) -> str:
    if isinstance(v, list):
        return ",".join(map(str, v))
    return "" if v is None else str(v)


def _print_report(report) -> None:
    cfg = report["config"]
    what = "one library per sequence" if cfg["protocol"] == "sequence" else "one library of all"
    print(f"protocol: {cfg['protocol']} ({what})")
    width = max([len("overall")] + [len(s["path"]) for s in report["sequences"]])
    print(f"{'sequence':<{width}}  instances  correct  accuracy  skipped")
    for s in report["sequences"]:
        print(
            f"{s['path']:<{width}}  {s['n']:9d}  {s['correct']:7d}  {_pct(s['accuracy']):>8}  "
            f"{s['skipped']:7d}"
        )
    o = report["overall"]
    print(
        f"{'overall':<{width}}  {o['n']:9d}  {o['correct']:7d}  {_pct(o['accuracy']):>8}  "
        f"{o['skipped']:7d}"
    )
    if len(report["sequences"]) > 1:
        print(f"mean over sequences: {_pct(o['mean_sequence_accuracy']).strip()}")
    if o["missed"]:
        print(f"{o['missed']} annotated instance(s) could not be extracted (counted wrong)")
    if o["absent"]:
        print(f"{o['absent']} annotated id(s) absent from their label image (not counted)")
    flag = report["by_occlusion"]["flag"]
    print(
        "by occlusion flag: "
        + ", ".join(
            f"{k.replace('_', ' ')} {v['correct']}/{v['n']} ({_pct(v['accuracy']).strip()})"
            for k, v in flag.items()
        )
    )
    print("per object:")
    for name, c in report["per_object"].items():
        if c["n"]:
            print(f"  {name:<28} {c['correct']:3d}/{c['n']:<3d} {_pct(c['accuracy'])}")
        else:
            print(f"  {name:<28}   skipped {c['skipped']} (no mesh)")
    print(f"time: {cfg['seconds']:.0f} s")


# ---------------------------------------------------------------------------
# demo
# ---------------------------------------------------------------------------
def cmd_demo(args) -> int:
    from ._noise import DepthNoise
    from ._train import train_library
    from .datasets import load_meshes, make_cluttered_scenes

    t0 = time.perf_counter()
    out = Path(args.out)
    names = _names(args.objects) or list(DEMO_OBJECTS)
    meshes = load_meshes(names)
    if len(meshes) < 2:
        raise CLIError(f"the demo needs at least two objects, got {names}")
    step = args.step
    _say(args, f"1/3 training a library of {len(meshes)} objects ({step:g} degree viewpoint grid)")
    pipe = train_library(
        meshes, azimuth_step=step, elevation_step=step, n_jobs=args.n_jobs,
        progress=not args.quiet,
    )
    t_train = time.perf_counter() - t0
    _say(args, f"2/3 generating {args.scenes} cluttered scenes (seed {args.seed})")
    scenes = make_cluttered_scenes(
        meshes, args.scenes, n_objects=(min(4, len(meshes)), len(meshes)), random_state=args.seed,
        noise=DepthNoise(),
    )
    _say(args, "3/3 extracting and recognising the objects")
    rows, per_scene = [], []
    for s, scene in enumerate(_progress(scenes, args, desc="recognising", unit="scene")):
        clouds, _ = _extract(scene.depth, scene.labels, scene.intrinsics, scene.ignore)
        found = {r["id"]: r for r in recognise(pipe, clouds)}
        these = []
        for obj in scene.objects:
            if obj.visible_pixels == 0:
                continue
            r = found.get(obj.label_id)
            row = {
                "scene": s,
                "label_id": obj.label_id,
                "object": obj.name,
                "predicted": None if r is None else r["object"],
                "hidden_fraction": obj.hidden_fraction,
                "occluded": obj.hidden_fraction > 0.1,
                "extracted": r is not None,
            }
            rows.append(row)
            these.append(row)
        per_scene.append(these)
    elapsed = time.perf_counter() - t0

    rec = [r for r in rows if r["extracted"]]
    print(f"demo: {len(meshes)} objects, {len(scenes)} scenes, {len(rec)} objects recognised")
    print(f"{'object':<24} correct  accuracy")
    for name in meshes:
        sel = [r for r in rec if r["object"] == name]
        k = sum(r["predicted"] == name for r in sel)
        print(f"{name:<24} {k:3d}/{len(sel):<3d} {_pct(_acc(k, len(sel)))}")
    k = sum(r["predicted"] == r["object"] for r in rec)
    print(f"{'overall':<24} {k:3d}/{len(rec):<3d} {_pct(_acc(k, len(rec)))}")
    for label, flag in (("occluded (>10% hidden)", True), ("not occluded", False)):
        sel = [r for r in rec if r["occluded"] is flag]
        kk = sum(r["predicted"] == r["object"] for r in sel)
        print(f"{label:<24} {kk:3d}/{len(sel):<3d} {_pct(_acc(kk, len(sel)))}")
    missed = len(rows) - len(rec)
    if missed:
        print(f"{missed} visible object(s) too small to extract (not counted)")

    out.mkdir(parents=True, exist_ok=True)
    best = max(range(len(scenes)), key=lambda i: (sum(r["extracted"] for r in per_scene[i]), -i))
    fig_path = out / "skslice_demo.png"
    _scene_figure(scenes[best], per_scene[best], fig_path, f"scene {best}")
    with open(out / "skslice_demo.tsv", "w", encoding="utf-8") as fh:
        cols = list(rows[0]) if rows else ["scene"]
        fh.write("\t".join(cols) + "\n")
        for r in rows:
            fh.write("\t".join(_cell(r[c]) for c in cols) + "\n")
    print(f"figure: {fig_path}")
    print(f"time: {elapsed:.0f} s (training {t_train:.0f} s)")
    return 0


def _scene_figure(scene, rows, path, title) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    depth = scene.depth.astype(float)
    depth[depth == 0] = np.nan
    fig, ax = plt.subplots(figsize=(11, 6))
    ax.imshow(depth, cmap="gray_r")
    labels = scene.labels
    cmap = plt.get_cmap("tab10")
    overlay = np.zeros(labels.shape + (4,))
    for j, r in enumerate(rows):
        mask = labels == r["label_id"]
        overlay[mask] = (*cmap(j % 10)[:3], 0.35)
    ax.imshow(overlay)
    # labels in two columns beside the objects, each with an arrow to its object
    anchors = []
    for r in rows:
        ys, xs = np.nonzero(labels == r["label_id"])
        if xs.size:
            j = int(np.argmin((xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2))
            anchors.append((r, float(xs[j]), float(ys[j])))
    mid = np.median([a[1] for a in anchors]) if anchors else 0.0
    for side, x_text, ha in (("left", -0.02, "right"), ("right", 1.02, "left")):
        group = [a for a in anchors if (a[1] <= mid) == (side == "left")]
        group.sort(key=lambda a: a[2])
        for k, (r, x, y) in enumerate(group):
            ok = r["predicted"] == r["object"]
            text = f"{r['predicted'] or '(not extracted)'}\ntrue: {r['object']}"
            ax.annotate(
                text, xy=(x, y), xycoords="data",
                xytext=(x_text, 1 - (k + 0.5) / max(len(group), 1)), textcoords="axes fraction",
                ha=ha, va="center", fontsize=8, color="white",
                bbox={"facecolor": "green" if ok else "red", "alpha": 0.85, "pad": 2},
                arrowprops={"arrowstyle": "->", "color": "black", "lw": 0.8},
            )
    ys, xs = np.nonzero(np.isin(labels, [r["label_id"] for r in rows]))
    if xs.size:
        m = 60
        ax.set_xlim(max(xs.min() - m, 0), min(xs.max() + m, labels.shape[1] - 1))
        ax.set_ylim(min(ys.max() + m, labels.shape[0] - 1), max(ys.min() - m, 0))
    ax.set_title(f"skslice demo, {title}: predicted (box) and true name; green = correct")
    ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------
# argument parsing
# ---------------------------------------------------------------------------
def _add_common(p) -> None:
    p.add_argument("--n-jobs", type=int, default=-1, metavar="N",
                   help="processes for rendering and fitting (default -1: all cores)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or notes")


def _add_training(p, *, grid_default: str = "skslice._train.TRAINING_DEFAULTS") -> None:
    g = p.add_argument_group("training views and descriptor")
    g.add_argument("--azimuth-step", type=float, default=None, metavar="DEG",
                   help=f"viewpoint grid step in azimuth (default: {grid_default})")
    g.add_argument("--elevation-step", type=float, default=None, metavar="DEG",
                   help=f"viewpoint grid step in elevation (default: {grid_default})")
    g.add_argument("--no-mirror", action="store_true",
                   help="no mirroring augmentation (default: four mirrorings per view)")
    g.add_argument("--noise", action="store_true",
                   help="render training views with depth-sensor noise (DepthNoise())")
    g.add_argument("--view-sets", choices=["viewpoint", "geometric", "none"], default=None,
                   help="view set of each training view (default: viewpoint rule)")
    g.add_argument("--thickness", type=float, default=None, metavar="M",
                   help="slice thickness in metres (slice__thickness)")
    g.add_argument("--column-width", type=float, default=None, metavar="M",
                   help="column width in metres (persistence__column_width)")
    g.add_argument("--pixel-size", type=float, default=None, metavar="M",
                   help="persistence image pixel (image__pixel_size)")
    g.add_argument("--param", action="append", metavar="STEP__NAME=VALUE",
                   help="any slicing_pipeline parameter, e.g. library__area_tolerance=0.3 "
                   "(repeatable)")


def _intrinsics_arg(p) -> None:
    p.add_argument("--intrinsics", type=float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                   default=None,
                   help="camera intrinsics in pixels (default: OCID's 570.3 570.3 319.5 239.5)")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="skslice",
        description="Recognise objects, occluded ones too, from depth images with slicing-based "
        "topological descriptors (Samani & Banerjee).",
    )
    parser.add_argument("--version", action="version", version=f"skslice {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "demo", help="train on bundled meshes and recognise the objects of cluttered scenes",
        description="Train a library on a few bundled meshes, generate deterministic cluttered "
        "scenes of the same objects (with sensor noise), extract and recognise every object, "
        "print per-object and overall accuracy split by occlusion, and write a figure of one "
        "scene (skslice_demo.png) and the per-object results (skslice_demo.tsv) to --out.",
    )
    p.add_argument("--out", default=".", metavar="DIR", help="output folder (default: .)")
    p.add_argument("--objects", nargs="+", metavar="NAME", default=None,
                   help=f"bundled meshes to use (default: {' '.join(DEMO_OBJECTS)})")
    p.add_argument("--scenes", type=int, default=DEMO_SCENES, metavar="N",
                   help=f"number of scenes (default: {DEMO_SCENES})")
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="scene seed (default: 0)")
    p.add_argument("--step", type=float, default=DEMO_STEP, metavar="DEG",
                   help=f"viewpoint grid step of the training views (default: {DEMO_STEP:g})")
    _add_common(p)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "train", help="train a library from meshes and save it",
        description="Render training views of meshes, fit the slicing pipeline and write it as "
        "a library file (joblib) for 'skslice recognize'.",
    )
    p.add_argument("--meshes", metavar="DIR", default=None,
                   help="folder of mesh files in metres (.ply/.obj/.stl/.off; default: the "
                   "bundled YCB meshes)")
    p.add_argument("--objects", nargs="+", metavar="NAME", default=None,
                   help="mesh names (file stems) to train on (default: all in --meshes)")
    p.add_argument("--out", required=True, metavar="LIBRARY.joblib", help="library file to write")
    _add_training(p)
    _add_common(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser(
        "recognize", aliases=["recognise"], help="recognise the objects of a depth frame",
        description="Extract one cloud per instance of a labelled depth frame (16-bit PNGs: "
        "depth in millimetres, instance labels) and recognise each with a library. Prints one "
        "line per instance: id, object, probability, occluded, slice count, view sets "
        "consulted (tab-separated), or with --json one JSON object per line with keys id, "
        "object, probability, occluded, n_slices, observed_slices, view_set, view_sets, error.",
    )
    p.add_argument("--library", required=True, metavar="LIBRARY.joblib")
    p.add_argument("--depth", required=True, metavar="D.png", help="16-bit depth, millimetres")
    p.add_argument("--labels", required=True, metavar="L.png", help="16-bit instance labels")
    _intrinsics_arg(p)
    p.add_argument("--ignore", type=int, nargs="+", default=list(TABLE_IGNORE), metavar="ID",
                   help="label ids that are not objects (default: "
                   f"{' '.join(map(str, TABLE_IGNORE))}, OCID's table scenes)")
    p.add_argument("--json", action="store_true", help="one JSON object per instance")
    _add_common(p)
    p.set_defaults(func=cmd_recognize)

    p = sub.add_parser(
        "evaluate-ocid", help="the paper's evaluation on frames in OCID's layout",
        description="For each sequence under ROOT (a folder holding depth/ and label/), train "
        "a library on the annotated objects of that sequence that have a mesh, recognise every "
        "annotated instance of every frame, and report per sequence and overall: instances, "
        "correct, accuracy, and instances skipped for lack of a mesh. --protocol all trains "
        "ONE library on every mesh given instead. --json prints one JSON object: {sequences: "
        "[{path, n, correct, accuracy, skipped, ...}], overall: {n, correct, accuracy, ...}, "
        "per_object: {...}, by_occlusion: {...}, config: {...}}.",
    )
    p.add_argument("root", metavar="ROOT", help="OCID folder (or any folder inside it)")
    p.add_argument("--annotations", metavar="TSV", default=None,
                   help="TSV with columns frame, label_id, object (default: ROOT/annotations.tsv)")
    p.add_argument("--meshes", metavar="DIR", default=None,
                   help="folder of mesh files (default: the bundled YCB meshes)")
    p.add_argument("--protocol", choices=["sequence", "all"], default="sequence",
                   help="sequence: a library per sequence of its objects (the paper's); all: one "
                   "library of every mesh (default: sequence)")
    p.add_argument("--skip-objects", nargs="+", metavar="NAME", default=None,
                   help="object names known to lack a mesh, counted as skipped (besides "
                   f"{', '.join(UNMESHED_OBJECTS)})")
    _intrinsics_arg(p)
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="also write the report (ocid_<protocol>.json) and every instance "
                   "(ocid_<protocol>_instances.tsv) there")
    _add_training(p)
    _add_common(p)
    p.set_defaults(func=cmd_evaluate_ocid)
    return parser


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    if isinstance(exc, KeyError) or (text.startswith(("'", '"')) and text.endswith(("'", '"'))):
        text = text.strip("'\"")
    text = " ".join(text.split())
    return text or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the ``skslice`` command.

    Parameters
    ----------
    argv : list of str, default=None
        The arguments (None: ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 on success; 1 for an error (reported on stderr in one line); 2 for a
        usage error (argparse).

    Examples
    --------
    >>> from skslice.cli import main
    >>> main(["recognize", "--library", "no-such.joblib", "--depth", "d.png",
    ...       "--labels", "l.png"])
    1
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    # joblib's note when it recycles an idle worker is no news to the user
    warnings.filterwarnings("ignore", message="A worker stopped", category=UserWarning)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("skslice: interrupted", file=sys.stderr)
        return 130
    except (CLIError, ValueError, TypeError, OSError) as exc:
        print(f"skslice {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
