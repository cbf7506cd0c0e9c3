"""The ``skslice`` command (demo, train, recognize, evaluate-ocid): it parses, calls and prints.

The work is :mod:`skslice.training`'s and :mod:`skslice.evaluation`'s. A user's error (a missing
file, an 8-bit depth, an unknown object, a library of another version) ends in one line on stderr.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from ._labels import TABLE_IGNORE
from .training import TrainingConfig

__all__ = ["main"]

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

#: The training defaults, shown by ``--help``.
DEFAULTS = TrainingConfig()


class CLIError(Exception):
    """An error reported to the user in one line, without a traceback."""


def _say(args, *parts) -> None:
    if not getattr(args, "quiet", False):
        print(*parts, file=sys.stderr, flush=True)


def _names(values) -> list[str] | None:
    """``--objects a b,c`` -> ``["a", "b", "c"]``."""
    out = [n.strip() for v in values or () for n in v.split(",") if n.strip()]
    return out or None


def _parse_value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


#: The descriptor options of the command and the pipeline parameters they set.
DESCRIPTOR_OPTIONS = {
    "thickness": "slice__thickness",
    "column_width": "persistence__column_width",
    "pixel_size": "image__pixel_size",
}


def _pipeline_params(args) -> dict:
    params: dict[str, Any] = {
        key: getattr(args, opt)
        for opt, key in DESCRIPTOR_OPTIONS.items()
        if getattr(args, opt) is not None
    }
    for item in args.param or []:
        if "=" not in item:
            raise CLIError(f"--param {item!r}: expected step__name=value")
        key, value = item.split("=", 1)
        params[key.strip()] = _parse_value(value.strip())
    if params:
        from ._pipeline import slicing_pipeline

        slicing_pipeline(**params)  # unknown or invalid names fail here, before any work
    return params


def _config(args) -> TrainingConfig:
    """Return the training configuration of the command line's options."""
    from . import DepthNoise

    return DEFAULTS.replace(
        azimuth_step=args.azimuth_step,
        elevation_step=args.elevation_step,
        mirror=args.mirror,
        noise=(DEFAULTS.noise or DepthNoise()) if args.noise else None,
        view_sets=None if args.view_sets == "none" else args.view_sets,
        occluded_copies=args.occluded_copies,
        views=args.views,
        n_views=args.n_views,
        focal_jitter=args.focal_jitter,
        label_band=args.label_band,
        pipeline_params=_pipeline_params(args),
    )


def cmd_train(args) -> int:
    from .datasets import load_meshes
    from .training import save_library, train_library

    config = _config(args)
    meshes = load_meshes(_names(args.objects), path=args.meshes)
    if len(meshes) < 2:
        raise CLIError(f"a library needs at least two objects, got {sorted(meshes)}")
    _say(args, f"training a library of {len(meshes)} objects")
    t0 = time.perf_counter()
    pipe = train_library(meshes, config, n_jobs=args.n_jobs, verbose=not args.quiet)
    path = save_library(pipe, args.out, objects=list(meshes), config=config)
    _say(args, f"wrote {path} ({len(meshes)} objects, {time.perf_counter() - t0:.0f} s)")
    return 0


def _print_record(frame: str, r: dict, as_json: bool) -> None:
    occluded = {None: "?", True: "yes", False: "no"}[r["occluded"]]
    if as_json:
        print(json.dumps({"frame": frame, **r}))
    elif r["error"] is not None:
        print(f"{frame}\t{r['id']}\t-\t0.000\toccluded={occluded}\t-\t-\t-\t({r['error']})")
    else:
        cands = ",".join(f"{n}:{p:.3f}" for n, p in r["candidates"])
        why = f"\t({r['reason']})" if r["unknown"] and r["reason"] else ""
        print(
            f"{frame}\t{r['id']}\t{r['object']}\t{r['probability']:.3f}\t"
            f"occluded={occluded}\tslices={r['n_slices']}\t"
            f"view_sets={','.join(r['view_sets'])}\tcandidates={cands}{why}"
        )


def _frames(args):
    """``(name, depth, labels, ignore)`` of every frame asked for, one at a time."""
    from .datasets import read_ocid, read_png
    from .evaluation import frame_intrinsics
    from .scene import segment_tabletop

    if args.frames is not None:
        root = Path(args.frames)
        for f in read_ocid(root, annotations=False):
            yield (f.sequence / f.stem).relative_to(root).as_posix(), f.depth, f.labels, f.ignore
        return
    depths, labels = args.depth or [], args.labels or []
    saves = args.save_labels or []
    if not depths or (labels and len(depths) != len(labels)):
        raise CLIError(
            f"give --frames ROOT, or --depth images with as many --labels, or none "
            f"to segment (got {len(depths)} depth and {len(labels)} label images)"
        )
    if saves and len(saves) != len(depths):
        raise CLIError(
            f"give one --save-labels file per --depth image (got {len(saves)} for {len(depths)})"
        )
    for i, d in enumerate(depths):
        depth = read_png(d, "depth")
        if labels:
            ids = read_png(labels[i], "label")
        else:
            _say(args, f"{d}: no --labels: segmenting the table top from the depth alone")
            ids = segment_tabletop(depth, frame_intrinsics(depth.shape, args.intrinsics))
        if depth.shape != ids.shape:
            raise CLIError(
                f"depth image {d} ({depth.shape[1]}x{depth.shape[0]}) and label "
                f"image {labels[i]} ({ids.shape[1]}x{ids.shape[0]}) differ in size"
            )
        if saves:
            from PIL import Image

            Image.fromarray(ids.astype("uint16")).save(saves[i])
        yield str(d), depth, ids, TABLE_IGNORE


def cmd_recognize(args) -> int:
    from .evaluation import frame_clouds, recognise_clouds
    from .training import load_library

    lib = load_library(args.library, trusted=args.trusted)
    found = 0
    for name, depth, labels, ignore in _frames(args):
        clouds, notes = frame_clouds(depth, labels, args.intrinsics, args.ignore or ignore)
        for note in notes:
            _say(args, f"note: {name}: {note}")
        for r in recognise_clouds(
            lib.pipeline, list(clouds.values()), unknown_threshold=args.unknown_threshold
        ):
            found += 1
            _print_record(name, r, args.json)
    if not found:
        _say(args, "no object instances found")
    return 0


def cmd_evaluate_ocid(args) -> int:
    from ._library import UNKNOWN_THRESHOLD
    from .evaluation import evaluate_ocid

    threshold = args.unknown_threshold
    if args.include_unknown and threshold is None:
        threshold = UNKNOWN_THRESHOLD
    report = evaluate_ocid(
        args.root,
        args.annotations,
        args.meshes,
        protocol=args.protocol,
        config=_config(args),
        skip_objects=_names(args.skip_objects) or (),
        intrinsics=args.intrinsics,
        unknown_threshold=threshold,
        include_unknown=args.include_unknown,
        segment=args.segment,
        n_jobs=args.n_jobs,
        verbose=not args.quiet,
    )
    if args.out:
        report.write(args.out)
    print(report.to_json() if args.json else report.format())
    return 0


def cmd_demo(args) -> int:
    from . import DepthNoise
    from .datasets import load_meshes, make_cluttered_scenes
    from .evaluation import (
        format_scene_scores,
        scene_figure,
        scene_scores,
        score_scenes,
        write_tsv,
    )
    from .training import train_library

    t0 = time.perf_counter()
    names = _names(args.objects)
    meshes = load_meshes(names)
    if len(meshes) < 2:
        raise CLIError(f"the demo needs at least two objects, got {names}")
    what = (
        f"{args.step:g} degree viewpoint grid"
        if DEFAULTS.views == "grid"
        else f"{DEFAULTS.views} views, as many per object as the {args.step:g} degree grid "
        "has viewpoints"
    )
    _say(args, f"1/3 training a library of {len(meshes)} objects ({what})")
    config = DEFAULTS.replace(azimuth_step=args.step, elevation_step=args.step)
    pipe = train_library(meshes, config, n_jobs=args.n_jobs, verbose=not args.quiet)
    t_train = time.perf_counter() - t0
    _say(args, f"2/3 generating {args.scenes} cluttered scenes (seed {args.seed})")
    scenes = make_cluttered_scenes(
        meshes,
        args.scenes,
        n_objects=(min(4, len(meshes)), len(meshes)),
        random_state=args.seed,
        noise=DepthNoise(),
    )
    _say(args, "3/3 extracting and recognising the objects")
    rows = score_scenes(pipe, scenes, verbose=not args.quiet)
    elapsed = time.perf_counter() - t0
    s = scene_scores(rows, list(meshes))
    print(
        f"demo: {len(meshes)} objects, {len(scenes)} scenes, {s['overall']['n']} objects "
        f"recognised\n{format_scene_scores(s)}"
    )
    out = Path(args.out)
    count = [sum(r["extracted"] for r in rows if r["scene"] == i) for i in range(len(scenes))]
    best = max(range(len(scenes)), key=lambda i: (count[i], -i))
    fig = scene_figure(
        scenes[best],
        [r for r in rows if r["scene"] == best],
        out / "skslice_demo.png",
        f"scene {best}",
    )
    write_tsv(rows, out / "skslice_demo.tsv", "scene")
    print(f"figure: {fig}")
    print(f"time: {elapsed:.0f} s (training {t_train:.0f} s)")
    return 0


# -- argument parsing: every option's help shows its real default ------------------------------
def _add_common(p) -> None:
    p.add_argument(
        "--n-jobs",
        type=int,
        default=-1,
        metavar="N",
        help="processes for rendering and fitting (-1: all cores)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or notes")


def _add_training(p) -> None:
    d, bool_opt = DEFAULTS, argparse.BooleanOptionalAction
    g = p.add_argument_group("training views and descriptor (skslice.training.TrainingConfig)")
    g.add_argument(
        "--views",
        choices=["grid", "table", "table+occluders"],
        default=d.views,
        help="grid: the viewpoint sphere (the paper's protocol); table: table-top "
        "frames cut out as real frames are; table+occluders: a share of them with "
        "another mesh in front",
    )
    g.add_argument(
        "--n-views",
        type=int,
        default=d.n_views,
        metavar="N",
        help="table views per mesh (default: as many as the viewpoint grid has viewpoints)",
    )
    g.add_argument(
        "--focal-jitter",
        type=float,
        default=d.focal_jitter,
        metavar="F",
        help="table views: the focal length of each render scaled by up to exp(+-F)",
    )
    g.add_argument(
        "--label-band",
        type=float,
        default=d.label_band,
        metavar="M",
        help="table views: object pixels less than M metres above the table are labelled table",
    )
    g.add_argument(
        "--azimuth-step",
        type=float,
        default=d.azimuth_step,
        metavar="DEG",
        help="viewpoint grid step in azimuth",
    )
    g.add_argument(
        "--elevation-step",
        type=float,
        default=d.elevation_step,
        metavar="DEG",
        help="viewpoint grid step in elevation",
    )
    g.add_argument(
        "--mirror",
        action=bool_opt,
        default=d.mirror,
        help="four mirrorings of every training view",
    )
    g.add_argument(
        "--noise",
        action=bool_opt,
        default=d.noise is not None,
        help="depth-sensor noise on the training views (DepthNoise())",
    )
    g.add_argument(
        "--view-sets",
        choices=["viewpoint", "geometric", "none"],
        default=d.view_sets or "none",
        help="view set of each training view",
    )
    g.add_argument(
        "--occluded-copies",
        type=int,
        default=d.occluded_copies,
        metavar="N",
        help="occluded copies of every training view",
    )
    for opt, key in DESCRIPTOR_OPTIONS.items():
        g.add_argument(
            "--" + opt.replace("_", "-"),
            type=float,
            default=None,
            metavar="M",
            help=f"{key} in metres (default: the pipeline's)",
        )
    g.add_argument(
        "--param",
        action="append",
        metavar="STEP__NAME=VALUE",
        help="any slicing_pipeline parameter, e.g. library__area_tolerance=0.3 (repeatable)",
    )


def _add_unknown(p) -> None:
    from ._library import UNKNOWN_THRESHOLD

    p.add_argument(
        "--unknown-threshold",
        type=float,
        nargs="?",
        const=UNKNOWN_THRESHOLD,
        default=None,
        metavar="P",
        help="answer 'unknown' where the best candidate's probability is below P or "
        "the object's size fits none of the library's (the option alone: "
        f"P = {UNKNOWN_THRESHOLD:g}; default: always name an object)",
    )


def _add_camera(p) -> None:
    p.add_argument(
        "--intrinsics",
        type=float,
        nargs=4,
        metavar=("FX", "FY", "CX", "CY"),
        help="camera intrinsics in pixels (default: OCID's 570.3 570.3 319.5 239.5)",
    )


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, unless it is None or a flag's False."""

    def _get_help_string(self, action):
        flag = action.nargs == 0 and not isinstance(action, argparse.BooleanOptionalAction)
        if action.default is None or action.required or flag:
            return action.help
        return super()._get_help_string(action)


def _subparser(sub, name, func, help, description, **kw):
    p = sub.add_parser(name, help=help, description=description, formatter_class=_Help, **kw)
    p.set_defaults(func=func)
    return p


def build_parser() -> argparse.ArgumentParser:
    """Return the command's argument parser."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="skslice",
        description="Recognise objects, occluded ones too, from depth images with slicing-based "
        "topological descriptors (Samani & Banerjee).",
    )
    parser.add_argument("--version", action="version", version=f"skslice {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = _subparser(
        sub,
        "demo",
        cmd_demo,
        "train on bundled meshes and recognise the objects of cluttered scenes",
        "Train a library on a few bundled meshes, generate "
        "seeded cluttered scenes of them (with sensor noise), recognise every object, "
        "print the accuracy per object and by occlusion, and write a figure of one "
        "scene (skslice_demo.png) and every object (skslice_demo.tsv) to --out.",
    )
    p.add_argument("--out", default=".", metavar="DIR", help="output folder")
    p.add_argument(
        "--objects",
        nargs="+",
        metavar="NAME",
        default=list(DEMO_OBJECTS),
        help="bundled meshes to use",
    )
    p.add_argument("--scenes", type=int, default=DEMO_SCENES, metavar="N", help="scenes")
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="scene seed")
    p.add_argument(
        "--step",
        type=float,
        default=DEMO_STEP,
        metavar="DEG",
        help="viewpoint grid step of the training views (table views: as many "
        "views per object as that grid has viewpoints)",
    )
    _add_common(p)

    p = _subparser(
        sub,
        "train",
        cmd_train,
        "train a library from meshes and save it",
        "Render training views of meshes, fit the slicing pipeline and write a "
        "library file (skops, with the skslice version, objects and training "
        "configuration) for 'skslice recognize'.",
    )
    p.add_argument(
        "--meshes",
        metavar="DIR",
        help="folder of mesh files in metres "
        "(.ply/.obj/.stl/.off; default: the bundled YCB meshes)",
    )
    p.add_argument(
        "--objects",
        nargs="+",
        metavar="NAME",
        help="mesh names (file stems) to train on (default: all in --meshes)",
    )
    p.add_argument("--out", required=True, metavar="LIBRARY.skops", help="library file to write")
    _add_training(p)
    _add_common(p)

    _add_recognize(sub)
    _add_evaluate(sub)
    return parser


def _add_recognize(sub) -> None:
    p = _subparser(
        sub,
        "recognize",
        cmd_recognize,
        "recognise the objects of depth frames",
        "Extract one cloud per instance of labelled depth frames (16-bit PNGs: depth "
        "in millimetres, instance labels; without --labels, what stands on the table "
        "is segmented from the depth first) and recognise each with a library. Prints "
        "one line per instance: frame, id, object (or 'unknown'), probability, "
        "occluded, slice count, view sets consulted, the three best candidates with "
        "their probabilities (tab-separated); --json: one JSON object per line (keys "
        "frame, id, object, probability, candidates, unknown, reason, occluded, "
        "n_slices, observed_slices, view_set, view_sets, error).",
        aliases=["recognise"],
    )
    p.add_argument("--library", required=True, metavar="LIBRARY.skops")
    p.add_argument(
        "--trusted",
        action="store_true",
        help="also load a library holding types "
        "skslice's do not, or an older skslice's joblib library: both can run any "
        "code, so only for a file from a source you trust",
    )
    p.add_argument(
        "--frames",
        metavar="ROOT",
        help="every frame of a folder in OCID's layout (sequences holding depth/ and label/)",
    )
    p.add_argument("--depth", nargs="+", metavar="D.png", help="16-bit depth, millimetres")
    p.add_argument(
        "--labels",
        nargs="+",
        metavar="L.png",
        help="16-bit instance labels, one "
        "per --depth image (default: segment the table top from the depth, "
        "skslice.scene.segment_tabletop)",
    )
    p.add_argument(
        "--save-labels",
        nargs="+",
        metavar="S.png",
        help="write the label image used, one file per --depth image",
    )
    _add_camera(p)
    p.add_argument(
        "--ignore",
        type=int,
        nargs="+",
        metavar="ID",
        help="label ids that are not "
        f"objects (default: {' '.join(map(str, TABLE_IGNORE))}, OCID's table scenes; "
        "with --frames, each sequence's own)",
    )
    _add_unknown(p)
    p.add_argument("--json", action="store_true", help="one JSON object per instance")
    _add_common(p)


def _add_evaluate(sub) -> None:
    from .evaluation import UNMESHED_OBJECTS

    p = _subparser(
        sub,
        "evaluate-ocid",
        cmd_evaluate_ocid,
        "the paper's evaluation on frames in OCID's layout",
        "For each sequence under ROOT (a folder holding depth/ "
        "and label/), train a library on its annotated objects that have a mesh, "
        "recognise every annotated instance, and report per sequence and overall "
        "(skslice.evaluation.evaluate_ocid; --json: OCIDReport.to_dict(): overall "
        "also holds ece, wrong_confident, abstained; with --include-unknown, unknown: "
        "{n, rejected, false_rejects}; with --segment, segmentation: {overall: {n, "
        "found, found_share, mean_iou, merged, split}, sequences}).",
    )
    p.add_argument("root", metavar="ROOT", help="OCID folder (or any folder inside it)")
    p.add_argument(
        "--annotations",
        metavar="TSV",
        help="TSV of frame, label_id, object (default: ROOT/annotations.tsv)",
    )
    p.add_argument("--meshes", metavar="DIR", help="folder of mesh files (default: bundled)")
    p.add_argument(
        "--protocol",
        choices=["sequence", "all"],
        default="sequence",
        help="sequence: a library per sequence of its objects (the paper's); all: one "
        "library of every mesh",
    )
    p.add_argument(
        "--segment",
        action="store_true",
        help="ignore the label images: segment "
        "every frame from its depth, give each annotated instance the answer of the "
        "segment overlapping it most (IoU; none: wrong), report segmentation quality",
    )
    p.add_argument(
        "--skip-objects",
        nargs="+",
        metavar="NAME",
        help="objects known to lack a "
        f"mesh, counted as skipped (besides {', '.join(UNMESHED_OBJECTS)})",
    )
    _add_unknown(p)
    p.add_argument(
        "--include-unknown",
        action="store_true",
        help="also recognise the "
        "instances of objects without a mesh, right when answered unknown (with the "
        "default --unknown-threshold unless one is given)",
    )
    _add_camera(p)
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="also write the report (ocid_<protocol>.json) "
        "and every instance (ocid_<protocol>_instances.tsv) there",
    )
    _add_training(p)
    _add_common(p)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).strip().split())
    if isinstance(exc, KeyError) and text[:1] == text[-1:] == "'":  # the repr of the key
        text = text[1:-1]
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
    >>> main(["recognize", "--library", "no-such.skops", "--depth", "d.png"])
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
