"""The options of the ``skslice`` command, each with its help and its real default.

:func:`skslice.cli.build_parser` builds the parser from these; the commands themselves (what
each option makes happen) are in :mod:`skslice.cli`.
"""

from __future__ import annotations

import argparse

from ._labels import TABLE_IGNORE
from ._sensor import SensorModel
from .evaluation._demo import DEMO_OBJECTS, DEMO_SCENES, DEMO_SEED, DEMO_STEP
from .training import TrainingConfig
from .training._config import VIEWS

#: The training defaults, shown by ``--help``.
DEFAULTS = TrainingConfig()

#: The descriptor options of the command and the pipeline parameters they set.
DESCRIPTOR_OPTIONS = {
    "thickness": "slice__thickness",
    "column_width": "persistence__column_width",
    "pixel_size": "image__pixel_size",
}

#: The training options that set the :class:`~skslice.training.TrainingConfig` field of
#: their name unchanged.
CONFIG_OPTIONS = (
    "azimuth_step",
    "elevation_step",
    "mirror",
    "occluded_copies",
    "views",
    "n_views",
    "focal_jitter",
    "label_band",
    "noise_fraction",
    "occluded_hidden",
)


def _opt(p, flags, help: str, **kw) -> None:
    """Add an option; ``flags`` is one flag or a tuple of them."""
    p.add_argument(*((flags,) if isinstance(flags, str) else flags), help=help, **kw)


def _add_common(p) -> None:
    n_jobs_help = "processes for rendering and fitting (-1: all cores)"
    _opt(p, "--n-jobs", n_jobs_help, type=int, default=-1, metavar="N")
    _opt(p, ("-q", "--quiet"), "no progress bars or notes", action="store_true")


def _add_training(p) -> None:
    d, yes_no, M = DEFAULTS, argparse.BooleanOptionalAction, {"type": float, "metavar": "M"}
    g = p.add_argument_group("training views and descriptor (skslice.training.TrainingConfig)")
    views_help = (
        "grid: the viewpoint sphere alone (the paper's protocol; exact views unless "
        "--noise-fraction); table: table-top frames cut out as real frames are; "
        "table+occluders: a share of them with another mesh in front; "
        "grid+table(+occluders): the grid's views and the table's (the default: the exact "
        "grid and 108 table views per mesh through the sensor model)"
    )
    _opt(g, "--views", views_help, choices=list(VIEWS), default=d.views)
    n_views_help = (
        "table views per mesh (default: as many as the viewpoint grid has viewpoints, two "
        "thirds of that besides the grid: 108 at 20 degrees)"
    )
    _opt(g, "--n-views", n_views_help, type=int, default=d.n_views, metavar="N")
    jitter_help = (
        "grid and table views (both parts of a grid+table union): the focal length of each "
        "render scaled by up to exp(+-F)"
    )
    _opt(g, "--focal-jitter", jitter_help, type=float, default=d.focal_jitter, metavar="F")
    band_help = "table views: object pixels less than M metres above the table are labelled table"
    _opt(g, "--label-band", band_help, default=d.label_band, **M)
    for axis in ("azimuth", "elevation"):
        step = getattr(d, f"{axis}_step")
        _opt(g, f"--{axis}-step", f"viewpoint grid step in {axis}", type=float, default=step)
    _opt(g, "--mirror", "four mirrorings of every training view", action=yes_no, default=d.mirror)
    noise_help = (
        "depth-sensor noise on the table views and the --noise-fraction of the grid views "
        "(the sensor model, or DepthNoise() with --no-sensor-model)"
    )
    _opt(g, "--noise", noise_help, action=yes_no, default=d.noise is not None)
    sensor_help = (
        "the noise is SensorModel(), the sensor and annotation model fitted to the real dev "
        "frames (implies --noise); --no-sensor-model: DepthNoise() (default: "
        f"{'on' if isinstance(d.noise, SensorModel) else 'off'})"
    )
    _opt(g, "--sensor-model", sensor_help, action=yes_no, default=None)
    choices = ["viewpoint", "geometric", "none"]
    _opt(
        g,
        "--view-sets",
        "view set of each training view",
        choices=choices,
        default=d.view_sets or "none",
    )
    fraction_help = (
        "grid views: the share of the viewpoints rendered with the noise, the rest exact "
        "(0: the noise on the table views only; 1: on every grid view)"
    )
    _opt(g, "--noise-fraction", fraction_help, type=float, default=d.noise_fraction, metavar="F")
    copies = d.occluded_copies
    _opt(g, "--occluded-copies", "occluded copies of every view", type=int, default=copies)
    hidden_help = "range of the fraction of points each occluded copy hides"
    hidden = {"nargs": 2, "metavar": ("LO", "HI"), "default": d.occluded_hidden}
    _opt(g, "--occluded-hidden", hidden_help, type=float, **hidden)
    for opt, key in DESCRIPTOR_OPTIONS.items():
        _opt(g, "--" + opt.replace("_", "-"), f"{key} in metres (default: the pipeline's)", **M)
    param_help = "any slicing_pipeline parameter, e.g. library__area_tolerance=0.3 (repeatable)"
    _opt(g, "--param", param_help, action="append", metavar="STEP__NAME=VALUE")


#: ``--unknown-threshold`` given alone, and the default of ``skslice recognize`` (and of
#: ``skslice evaluate-ocid --include-unknown``): the threshold each library chose at fit, the
#: one that rejects at most 5 % of every kind of its held-out views, whole and occluded (the
#: default library of 10 objects: 96.5 % of the known objects' clouds of synthetic cluttered
#: scenes answered, 84 % through the sensor model; see the calibration page of the docs).
UNKNOWN_DEFAULT = "auto"


def unknown_threshold(text: str) -> float | str | None:
    """Parse ``--unknown-threshold``: ``auto``, ``none`` or a probability in [0, 1]."""
    word = text.strip().lower()
    if word in ("auto", "none"):
        return None if word == "none" else "auto"
    try:
        value = float(word)
    except ValueError:
        value = -1.0
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(
            f"expected auto, none or a probability in [0, 1], got {text!r}"
        )
    return value


def _add_unknown(p, default) -> None:
    help = (
        "answer 'unknown' where the best candidate's probability is below P or the object's "
        "size fits none of the library's; auto: the threshold the library chose at fit "
        "(rejects at most 5 %% of every kind of its held-out views, whole and occluded; "
        "measured: 96.5 %% of the known objects answered on synthetic cluttered scenes, 84 %% "
        "through the sensor model); none: always name an object (the option alone: auto)"
    )
    _opt(
        p,
        "--unknown-threshold",
        help,
        type=unknown_threshold,
        nargs="?",
        const=UNKNOWN_DEFAULT,
        default=default,
        metavar="auto|none|P",
    )


def _add_camera(p) -> None:
    help = "camera intrinsics in pixels (default: OCID's 570.3 570.3 319.5 239.5)"
    _opt(p, "--intrinsics", help, type=float, nargs=4, metavar=("FX", "FY", "CX", "CY"))


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Show each option's default, unless it is None or a flag's False."""

    def _get_help_string(self, action):
        flag = action.nargs == 0 and not isinstance(action, argparse.BooleanOptionalAction)
        if action.default is None or action.required or flag:
            return action.help
        return super()._get_help_string(action)


def _subparser(sub, func, help: str, **kw):
    """Add the command of ``func`` (``cmd_evaluate_ocid``: evaluate-ocid) with its docstring."""
    name = func.__name__.removeprefix("cmd_").replace("_", "-")
    description = " ".join(func.__doc__.split())
    p = sub.add_parser(name, help=help, description=description, formatter_class=_Help, **kw)
    p.set_defaults(func=func)
    return p


def build_parser(commands) -> argparse.ArgumentParser:
    """Return the parser of the commands ``commands`` (``cmd_demo``, ..., in order)."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="skslice",
        description="Recognise objects, occluded ones too, from depth images with slicing-based "
        "topological descriptors (Samani & Banerjee).",
    )
    parser.add_argument("--version", action="version", version=f"skslice {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    demo, train, recognize, evaluate = commands
    _add_demo(sub, demo)
    _add_train(sub, train)
    _add_recognize(sub, recognize)
    _add_evaluate(sub, evaluate)
    return parser


def _add_demo(sub, command) -> None:
    p = _subparser(sub, command, "train on bundled meshes and recognise the objects of scenes")
    _opt(p, "--out", "output folder", default=".", metavar="DIR")
    objects = list(DEMO_OBJECTS)
    _opt(p, "--objects", "bundled meshes to use", nargs="+", metavar="NAME", default=objects)
    _opt(p, "--scenes", "scenes", type=int, default=DEMO_SCENES, metavar="N")
    _opt(p, "--seed", "scene seed", type=int, default=DEMO_SEED)
    step_help = (
        "viewpoint grid step of the training views (and two thirds as many table views per "
        "object as that grid has viewpoints)"
    )
    _opt(p, "--step", step_help, type=float, default=DEMO_STEP, metavar="DEG")
    _add_common(p)


def _add_train(sub, command) -> None:
    p = _subparser(sub, command, "train a library from meshes and save it")
    meshes_help = "folder of mesh files in metres (.ply/.obj/.stl/.off; default: the bundled YCB)"
    _opt(p, "--meshes", meshes_help, metavar="DIR")
    objects_help = "mesh names (file stems) to train on (default: all in --meshes)"
    _opt(p, "--objects", objects_help, nargs="+", metavar="NAME")
    _opt(p, "--out", "library file to write", required=True, metavar="LIBRARY.skops")
    _add_training(p)
    _add_common(p)


def _add_recognize(sub, command) -> None:
    help = "recognise the objects of depth frames"
    p = _subparser(sub, command, help, aliases=["recognise"])
    p.add_argument("--library", required=True, metavar="LIBRARY.skops")
    trusted_help = (
        "also load a library holding types skslice's do not, or an older skslice's joblib "
        "library: both can run any code, so only for a file from a source you trust"
    )
    _opt(p, "--trusted", trusted_help, action="store_true")
    frames_help = "every frame of a folder in OCID's layout (sequences holding depth/ and label/)"
    _opt(p, "--frames", frames_help, metavar="ROOT")
    _opt(p, "--depth", "16-bit depth, millimetres", nargs="+", metavar="D.png")
    labels_help = (
        "16-bit instance labels, one per --depth image (default: segment the table top from "
        "the depth, skslice.scene.segment_tabletop)"
    )
    _opt(p, "--labels", labels_help, nargs="+", metavar="L.png")
    save_help = "write the label image used, one file per --depth image"
    _opt(p, "--save-labels", save_help, nargs="+", metavar="S.png")
    _add_camera(p)
    ignore_help = (
        f"label ids that are not objects (default: {' '.join(map(str, TABLE_IGNORE))}, "
        "OCID's table scenes; with --frames, each sequence's own)"
    )
    _opt(p, "--ignore", ignore_help, type=int, nargs="+", metavar="ID")
    _add_unknown(p, UNKNOWN_DEFAULT)
    _opt(p, "--json", "one JSON object per instance", action="store_true")
    _add_common(p)


def _add_evaluate(sub, command) -> None:
    from .evaluation import UNMESHED_OBJECTS

    p = _subparser(sub, command, "the paper's evaluation on frames in OCID's layout")
    _opt(p, "root", "OCID folder (or any folder inside it)", metavar="ROOT")
    tsv_help = "TSV of frame, label_id, object (default: ROOT/annotations.tsv)"
    _opt(p, "--annotations", tsv_help, metavar="TSV")
    _opt(p, "--meshes", "folder of mesh files (default: bundled)", metavar="DIR")
    protocol_help = (
        "sequence: a library per sequence of its objects (the paper's); all: one library of "
        "every mesh"
    )
    _opt(p, "--protocol", protocol_help, choices=["sequence", "all"], default="sequence")
    segment_help = (
        "ignore the label images: segment every frame from its depth, give each annotated "
        "instance the answer of the segment overlapping it most (IoU; none: wrong), report "
        "segmentation quality"
    )
    _opt(p, "--segment", segment_help, action="store_true")
    skip_help = (
        f"objects known to lack a mesh, counted as skipped (besides {', '.join(UNMESHED_OBJECTS)})"
    )
    _opt(p, "--skip-objects", skip_help, nargs="+", metavar="NAME")
    _add_unknown(p, None)
    unknown_help = (
        "also recognise the instances of objects without a mesh, right when answered unknown "
        "(with --unknown-threshold auto unless one is given)"
    )
    _opt(p, "--include-unknown", unknown_help, action="store_true")
    _add_camera(p)
    _opt(p, "--json", "print the report as one JSON object", action="store_true")
    out_help = (
        "also write the report (ocid_<protocol>.json) and every instance "
        "(ocid_<protocol>_instances.tsv) there"
    )
    _opt(p, "--out", out_help, metavar="DIR")
    _add_training(p)
    _add_common(p)
