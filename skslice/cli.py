"""The ``skslice`` command: ``demo``, ``train``, ``recognize`` and ``evaluate-ocid``.

The command parses its arguments, calls :mod:`skslice.training` and
:mod:`skslice.evaluation`, and prints. Errors a user can make (missing files,
an 8-bit depth image, an annotations file naming unknown objects, a library
from another skslice version or holding unexpected types) end the command with
one line on stderr and a non-zero exit code.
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
DEMO_OBJECTS = ("003_cracker_box", "005_tomato_soup_can", "006_mustard_bottle", "025_mug",
                "035_power_drill", "077_rubiks_cube")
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


def _config(args) -> TrainingConfig:
    """The training configuration of the command line's options."""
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


# ---------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------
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


def _print_record(r: dict, as_json: bool) -> None:
    occluded = {None: "?", True: "yes", False: "no"}[r["occluded"]]
    if as_json:
        print(json.dumps(r))
    elif r["error"] is not None:
        print(f"{r['id']}\t-\t0.000\toccluded={occluded}\t-\t-\t({r['error']})")
    else:
        print(f"{r['id']}\t{r['object']}\t{r['probability']:.3f}\toccluded={occluded}\t"
              f"slices={r['n_slices']}\tview_sets={','.join(r['view_sets'])}")


def _read_image(path, kind):
    from .datasets import read_png

    path = Path(path)
    if not path.is_file():
        raise CLIError(f"{kind} image {str(path)!r} does not exist")
    return read_png(path, kind)


def cmd_recognize(args) -> int:
    from .evaluation import recognise_frame
    from .training import load_library

    lib = load_library(args.library, trusted=args.trusted)
    depth = _read_image(args.depth, "depth")
    labels = _read_image(args.labels, "label")
    if depth.shape != labels.shape:
        raise CLIError(
            f"depth image {depth.shape[1]}x{depth.shape[0]} and label image "
            f"{labels.shape[1]}x{labels.shape[0]} differ in size"
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = recognise_frame(lib.pipeline, depth, labels, args.intrinsics,
                                  ignore=args.ignore)
    for w in caught:
        _say(args, f"note: {str(w.message).splitlines()[0]}")
    for r in results:
        _print_record(r, args.json)
    if not results:
        _say(args, "no object instances found in the label image")
    return 0


def cmd_evaluate_ocid(args) -> int:
    from .evaluation import evaluate_ocid

    report = evaluate_ocid(args.root, args.annotations, args.meshes, protocol=args.protocol,
                           config=_config(args), skip_objects=_names(args.skip_objects) or (),
                           intrinsics=args.intrinsics, n_jobs=args.n_jobs, verbose=not args.quiet)
    if args.out:
        report.write(args.out)
    print(report.to_json() if args.json else report.format())
    return 0


def cmd_demo(args) -> int:
    from . import DepthNoise
    from .datasets import load_meshes, make_cluttered_scenes
    from .evaluation import percent, scene_figure, scene_scores, score_scenes, write_tsv
    from .training import train_library

    t0 = time.perf_counter()
    names = _names(args.objects)
    meshes = load_meshes(names)
    if len(meshes) < 2:
        raise CLIError(f"the demo needs at least two objects, got {names}")
    what = (f"{args.step:g} degree viewpoint grid" if DEFAULTS.views == "grid"
            else f"{DEFAULTS.views} views, as many per object as the {args.step:g} degree grid "
            "has viewpoints")
    _say(args, f"1/3 training a library of {len(meshes)} objects ({what})")
    config = DEFAULTS.replace(azimuth_step=args.step, elevation_step=args.step)
    pipe = train_library(meshes, config, n_jobs=args.n_jobs, verbose=not args.quiet)
    t_train = time.perf_counter() - t0
    _say(args, f"2/3 generating {args.scenes} cluttered scenes (seed {args.seed})")
    scenes = make_cluttered_scenes(meshes, args.scenes, n_objects=(min(4, len(meshes)),
                                   len(meshes)), random_state=args.seed, noise=DepthNoise())
    _say(args, "3/3 extracting and recognising the objects")
    rows = score_scenes(pipe, scenes, verbose=not args.quiet)
    elapsed = time.perf_counter() - t0
    s = scene_scores(rows, list(meshes))
    print(f"demo: {len(meshes)} objects, {len(scenes)} scenes, {s['overall']['n']} objects "
          "recognised")
    print(f"{'object':<24} correct  accuracy")
    table = [*s["per_object"].items(), ("overall", s["overall"]),
             ("occluded (>10% hidden)", s["occluded"]), ("not occluded", s["not_occluded"])]
    for label, c in table:
        print(f"{label:<24} {c['correct']:3d}/{c['n']:<3d} {percent(c['accuracy'])}")
    if s["not_extracted"]:
        print(f"{s['not_extracted']} visible object(s) too small to extract (not counted)")
    out = Path(args.out)
    count = [sum(r["extracted"] for r in rows if r["scene"] == i) for i in range(len(scenes))]
    best = max(range(len(scenes)), key=lambda i: (count[i], -i))
    fig = scene_figure(scenes[best], [r for r in rows if r["scene"] == best],
                       out / "skslice_demo.png", f"scene {best}")
    write_tsv(rows, out / "skslice_demo.tsv", "scene")
    print(f"figure: {fig}")
    print(f"time: {elapsed:.0f} s (training {t_train:.0f} s)")
    return 0


# ---------------------------------------------------------------------------
# argument parsing (every option's help ends with its real default)
# ---------------------------------------------------------------------------
def _add_common(p) -> None:
    p.add_argument("--n-jobs", type=int, default=-1, metavar="N",
                   help="processes for rendering and fitting (-1: all cores)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or notes")


def _add_training(p) -> None:
    d, bool_opt = DEFAULTS, argparse.BooleanOptionalAction
    g = p.add_argument_group("training views and descriptor (skslice.training.TrainingConfig)")
    g.add_argument("--views", choices=["grid", "table", "table+occluders"], default=d.views,
                   help="grid: the viewpoint sphere (the paper's protocol); table: table-top "
                   "frames cut out as real frames are; table+occluders: a share of them with "
                   "another mesh in front")
    g.add_argument("--n-views", type=int, default=d.n_views, metavar="N",
                   help="table views per mesh (default: as many as the viewpoint grid has "
                   "viewpoints)")
    g.add_argument("--focal-jitter", type=float, default=d.focal_jitter, metavar="F",
                   help="table views: the focal length of each render scaled by up to exp(+-F)")
    g.add_argument("--label-band", type=float, default=d.label_band, metavar="M",
                   help="table views: object pixels less than M metres above the table are "
                   "labelled table")
    g.add_argument("--azimuth-step", type=float, default=d.azimuth_step, metavar="DEG",
                   help="viewpoint grid step in azimuth")
    g.add_argument("--elevation-step", type=float, default=d.elevation_step, metavar="DEG",
                   help="viewpoint grid step in elevation")
    g.add_argument("--mirror", action=bool_opt, default=d.mirror,
                   help="four mirrorings of every training view")
    g.add_argument("--noise", action=bool_opt, default=d.noise is not None,
                   help="depth-sensor noise on the training views (DepthNoise())")
    g.add_argument("--view-sets", choices=["viewpoint", "geometric", "none"],
                   default=d.view_sets or "none", help="view set of each training view")
    g.add_argument("--occluded-copies", type=int, default=d.occluded_copies, metavar="N",
                   help="occluded copies of every training view")
    for flag, key in (("--thickness", "slice__thickness"),
                      ("--column-width", "persistence__column_width"),
                      ("--pixel-size", "image__pixel_size")):
        g.add_argument(flag, type=float, default=None, metavar="M",
                       help=f"{key} in metres (default: the pipeline's)")
    g.add_argument("--param", action="append", metavar="STEP__NAME=VALUE",
                   help="any slicing_pipeline parameter, e.g. library__area_tolerance=0.3 "
                   "(repeatable)")


def _add_camera(p) -> None:
    p.add_argument("--intrinsics", type=float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                   help="camera intrinsics in pixels (default: OCID's 570.3 570.3 319.5 239.5)")


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, unless it is None (its help says what None means)."""

    def _get_help_string(self, action):
        if action.default is None or action.required or isinstance(action.default, bool) and (
                action.nargs == 0 and not isinstance(action, argparse.BooleanOptionalAction)):
            return action.help
        return super()._get_help_string(action)


def _subparser(sub, name, func, help, description, **kw):
    p = sub.add_parser(name, help=help, description=description, formatter_class=_Help, **kw)
    p.set_defaults(func=func)
    return p


def build_parser() -> argparse.ArgumentParser:
    """The command's argument parser."""
    from . import __version__
    from .evaluation import UNMESHED_OBJECTS

    parser = argparse.ArgumentParser(
        prog="skslice",
        description="Recognise objects, occluded ones too, from depth images with slicing-based "
        "topological descriptors (Samani & Banerjee).",
    )
    parser.add_argument("--version", action="version", version=f"skslice {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = _subparser(sub, "demo", cmd_demo, "train on bundled meshes and recognise the objects "
                   "of cluttered scenes", "Train a library on a few bundled meshes, generate "
                   "seeded cluttered scenes of them (with sensor noise), recognise every object, "
                   "print the accuracy per object and by occlusion, and write a figure of one "
                   "scene (skslice_demo.png) and every object (skslice_demo.tsv) to --out.")
    p.add_argument("--out", default=".", metavar="DIR", help="output folder")
    p.add_argument("--objects", nargs="+", metavar="NAME", default=list(DEMO_OBJECTS),
                   help="bundled meshes to use")
    p.add_argument("--scenes", type=int, default=DEMO_SCENES, metavar="N", help="scenes")
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="scene seed")
    p.add_argument("--step", type=float, default=DEMO_STEP, metavar="DEG",
                   help="viewpoint grid step of the training views (table views: as many "
                   "views per object as that grid has viewpoints)")
    _add_common(p)

    p = _subparser(sub, "train", cmd_train, "train a library from meshes and save it",
                   "Render training views of meshes, fit the slicing pipeline and write a "
                   "library file (skops, with the skslice version, objects and training "
                   "configuration) for 'skslice recognize'.")
    p.add_argument("--meshes", metavar="DIR", help="folder of mesh files in metres "
                   "(.ply/.obj/.stl/.off; default: the bundled YCB meshes)")
    p.add_argument("--objects", nargs="+", metavar="NAME",
                   help="mesh names (file stems) to train on (default: all in --meshes)")
    p.add_argument("--out", required=True, metavar="LIBRARY.skops", help="library file to write")
    _add_training(p)
    _add_common(p)

    p = _subparser(sub, "recognize", cmd_recognize, "recognise the objects of depth frames",
                   "Extract one cloud per instance of labelled depth frames (16-bit PNGs: depth "
                   "in millimetres, instance labels) and recognise each with a library. Prints "
                   "one line per instance: id, object, probability, occluded, slice count, view "
                   "sets consulted (tab-separated); --json: one JSON object per line (keys id, "
                   "object, probability, occluded, n_slices, observed_slices, view_set, "
                   "view_sets, error).", aliases=["recognise"])
    p.add_argument("--library", required=True, metavar="LIBRARY.skops")
    p.add_argument("--trusted", action="store_true", help="also load a library holding types "
                   "skslice's do not, or an older skslice's joblib library: both can run any "
                   "code, so only for a file from a source you trust")
    p.add_argument("--depth", required=True, metavar="D.png", help="16-bit depth, millimetres")
    p.add_argument("--labels", required=True, metavar="L.png", help="16-bit instance labels")
    _add_camera(p)
    p.add_argument("--ignore", type=int, nargs="+", default=list(TABLE_IGNORE), metavar="ID",
                   help="label ids that are not objects (OCID's table scenes)")
    p.add_argument("--json", action="store_true", help="one JSON object per instance")
    _add_common(p)

    p = _subparser(sub, "evaluate-ocid", cmd_evaluate_ocid, "the paper's evaluation on frames "
                   "in OCID's layout", "For each sequence under ROOT (a folder holding depth/ "
                   "and label/), train a library on the annotated objects of that sequence that "
                   "have a mesh, recognise every annotated instance, and report per sequence and "
                   "overall (skslice.evaluation.evaluate_ocid). --json prints one JSON object: "
                   "{sequences: [{path, n, correct, accuracy, skipped, ...}], overall: {...}, "
                   "per_object: {...}, by_occlusion: {...}, config: {...}}.")
    p.add_argument("root", metavar="ROOT", help="OCID folder (or any folder inside it)")
    p.add_argument("--annotations", metavar="TSV", help="TSV with columns frame, label_id, "
                   "object (default: ROOT/annotations.tsv)")
    p.add_argument("--meshes", metavar="DIR", help="folder of mesh files (default: the "
                   "bundled YCB meshes)")
    p.add_argument("--protocol", choices=["sequence", "all"], default="sequence",
                   help="sequence: a library per sequence of its objects (the paper's); all: one "
                   "library of every mesh")
    p.add_argument("--skip-objects", nargs="+", metavar="NAME", help="objects known to lack a "
                   f"mesh, counted as skipped (besides {', '.join(UNMESHED_OBJECTS)})")
    _add_camera(p)
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument("--out", metavar="DIR", help="also write the report (ocid_<protocol>.json) "
                   "and every instance (ocid_<protocol>_instances.tsv) there")
    _add_training(p)
    _add_common(p)
    return parser


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).strip().split())
    # a KeyError's text is the repr of its key
    if isinstance(exc, KeyError) and len(text) > 1 and text[0] == text[-1] and text[0] in "'\"":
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
    >>> main(["recognize", "--library", "no-such.skops", "--depth", "d.png",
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
