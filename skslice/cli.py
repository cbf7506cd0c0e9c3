"""The ``skslice`` command (demo, train, recognize, evaluate-ocid): it parses, calls and prints.

The work is :mod:`skslice.training`'s and :mod:`skslice.evaluation`'s. A user's error (a missing
file, an 8-bit depth, an unknown object, a library of another version) ends in one line on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

from . import _cli_options
from ._cli_options import DEFAULTS, DESCRIPTOR_OPTIONS
from .training import TrainingConfig

__all__ = ["main"]

EXIT_ERROR = 1


class CLIError(Exception):
    """An error reported to the user in one line, without a traceback."""


def _say(args, *parts) -> None:
    if not getattr(args, "quiet", False):
        print(*parts, file=sys.stderr, flush=True)


def _names(values) -> list[str] | None:
    """``--objects a b,c`` -> ``["a", "b", "c"]``."""
    out = [n.strip() for v in values or () for n in v.split(",") if n.strip()]
    return out or None


def _pipeline_params(args) -> dict:
    from .training import parse_pipeline_params

    given = {key: getattr(args, opt) for opt, key in DESCRIPTOR_OPTIONS.items()}
    return parse_pipeline_params(
        args.param or [], **{k: v for k, v in given.items() if v is not None}
    )


def _noise(args):
    """Return the noise of ``--noise`` and ``--sensor-model`` (the latter None when not given)."""
    from . import DepthNoise, SensorModel

    if args.sensor_model:  # --sensor-model implies --noise
        return SensorModel()
    if not args.noise:
        return None
    if args.sensor_model is False:
        return DepthNoise()
    return TrainingConfig().noise or DepthNoise()  # a fresh instance of the default's


def _config(args) -> TrainingConfig:
    """Return the training configuration of the command line's options."""
    return DEFAULTS.replace(
        **{name: getattr(args, name) for name in _cli_options.CONFIG_OPTIONS},
        noise=_noise(args),
        view_sets=None if args.view_sets == "none" else args.view_sets,
        pipeline_params=_pipeline_params(args),
    )


def cmd_train(args) -> int:
    """Render training views of meshes, fit the slicing pipeline and write a library file.

    The file (skops, with the skslice version, objects and training configuration) is for
    'skslice recognize'.
    """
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


def _frames(args):
    """Return the frames that the options ask for (an iterator of InputFrame)."""
    from .evaluation import read_frames

    depths, labels, saves = args.depth or [], args.labels or [], args.save_labels or []
    if args.frames is None and (not depths or (labels and len(depths) != len(labels))):
        raise CLIError(
            f"give --frames ROOT, or --depth images with as many --labels, or none "
            f"to segment (got {len(depths)} depth and {len(labels)} label images)"
        )
    if saves and len(saves) != len(depths):
        raise CLIError(
            f"give one --save-labels file per --depth image (got {len(saves)} for {len(depths)})"
        )
    return read_frames(
        args.frames,
        depths,
        labels,
        save_labels=saves,
        intrinsics=args.intrinsics,
        notify=lambda note: _say(args, note),
    )


def cmd_recognize(args) -> int:
    """Extract one cloud per instance of labelled depth frames and recognise each with a library.

    Frames are 16-bit PNGs: depth in millimetres, instance labels; without --labels, what
    stands on the table is segmented from the depth first. An instance is answered 'unknown'
    below the library's own threshold (--unknown-threshold auto, the default) or the one
    given. Prints one line per instance:
    frame, id, object (or 'unknown'), probability, occluded, slice count, view sets consulted,
    the three best candidates with their probabilities (tab-separated); --json: one JSON
    object per line (keys frame, id, object, probability, candidates, unknown, reason,
    occluded, n_slices, observed_slices, view_set, view_sets, error).
    """
    from .evaluation import format_record, frame_clouds, recognise_clouds
    from .training import load_library

    lib = load_library(args.library, trusted=args.trusted)
    found = 0
    for f in _frames(args):
        clouds, notes = frame_clouds(f.depth, f.labels, args.intrinsics, args.ignore or f.ignore)
        for note in notes:
            _say(args, f"note: {f.name}: {note}")
        for r in recognise_clouds(
            lib.pipeline, list(clouds.values()), unknown_threshold=args.unknown_threshold
        ):
            found += 1
            print(format_record(f.name, r, args.json))
    if not found:
        _say(args, "no object instances found")
    return 0


def cmd_evaluate_ocid(args) -> int:
    """Run the paper's evaluation on every sequence under ROOT (folders of depth/ and label/).

    For each sequence, train a library on its annotated objects that have a mesh, recognise
    every annotated instance, and report per sequence and overall; every instance gets an
    object unless --unknown-threshold or --include-unknown is given (the paper's protocol)
    (skslice.evaluation.evaluate_ocid; --json: OCIDReport.to_dict(): overall also holds ece,
    wrong_confident, abstained; with --include-unknown, unknown: {n, rejected,
    false_rejects}; each sequence's unknown_threshold, auto resolved; with --segment,
    segmentation: {overall: {n, found, found_share, mean_iou, merged, split}, sequences}).
    """
    from .evaluation import evaluate_ocid

    threshold = args.unknown_threshold
    if args.include_unknown and threshold is None:
        threshold = _cli_options.UNKNOWN_DEFAULT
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
    """Train a library on a few bundled meshes and recognise the objects of cluttered scenes.

    The scenes are seeded and rendered with sensor noise; prints the accuracy per object and
    by occlusion, and writes a figure of one scene (skslice_demo.png) and every object
    (skslice_demo.tsv) to --out.
    """
    from .evaluation import run_demo

    result = run_demo(
        _names(args.objects),
        n_scenes=args.scenes,
        seed=args.seed,
        step=args.step,
        out=args.out,
        n_jobs=args.n_jobs,
        verbose=not args.quiet,
        progress=lambda note: _say(args, note),
    )
    print(result.format())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the command's argument parser (each command's description is its docstring)."""
    commands = (cmd_demo, cmd_train, cmd_recognize, cmd_evaluate_ocid)
    return _cli_options.build_parser(commands)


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
