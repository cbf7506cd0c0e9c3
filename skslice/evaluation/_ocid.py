"""The paper's evaluation on frames in OCID's layout: a library per sequence, or one for all."""

from __future__ import annotations

import json
import os
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..training import TrainingConfig, train_library
from ._recognise import _OneObject, frame_clouds, recognise_clouds
from ._report import accuracy, percent, write_tsv
from ._segmented import recognise_segmented, segmentation_summary

__all__ = ["UNMESHED_OBJECTS", "OCIDReport", "evaluate_ocid", "ocid_sequences"]

#: YCB objects of OCID's scenes that have no usable mesh: known names whose
#: instances :func:`evaluate_ocid` counts as skipped.
UNMESHED_OBJECTS = ("001_chips_can", "076_timer")

PROTOCOLS = ("sequence", "all")

#: A wrong answer at least this probable counts in ``overall.wrong_confident``.
WRONG_CONFIDENT = 0.9


def ocid_sequences(root: str | os.PathLike, annotations: str | os.PathLike) -> dict:
    """Return the frames under ``root`` by sequence folder: ``{Path: [OCIDFrame, ...]}``.

    Parameters
    ----------
    root : path
        A folder in OCID's layout (the dataset root or any folder inside it).
    annotations : path
        The annotation TSV (columns ``frame``, ``label_id``, ``object``), as
        :func:`skslice.datasets.read_ocid` takes it.

    Returns
    -------
    sequences : dict of pathlib.Path to list of OCIDFrame
        Each sequence folder (in sorted path order) with its frames in time order, as
        :func:`skslice.datasets.read_ocid` yields them.

    Raises
    ------
    ValueError
        When there is no sequence under ``root``, or no frame has an annotation (the
        ``frame`` stems of the TSV match no file name).

    Examples
    --------
    >>> import tempfile
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes, write_ocid
    >>> from skslice.evaluation import ocid_sequences
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> root = write_ocid(make_cluttered_scenes(meshes, 2, n_objects=2, random_state=1),
    ...                   tempfile.mkdtemp())
    >>> sequences = ocid_sequences(root, root / "annotations.tsv")
    >>> [(path.name, [frame.stem for frame in frames]) for path, frames in sequences.items()]
    [('seq000', ['result_2000-01-01-00-00-00']), ('seq001', ['result_2000-01-01-00-00-01'])]
    """
    from ..datasets import read_ocid

    sequences: dict[Path, list] = {}
    for frame in read_ocid(root, annotations):
        sequences.setdefault(frame.sequence, []).append(frame)
    if not sequences:
        raise ValueError(f"no OCID sequences (folders holding depth/ and label/) under {root}")
    if not any(f.objects for frames in sequences.values() for f in frames):
        raise ValueError(
            f"no frame under {root} has an annotation in {str(annotations)!r} "
            "(do the 'frame' stems match the file names?)"
        )
    return sequences


@dataclass(frozen=True, eq=False)
class OCIDReport:
    """The result of :func:`evaluate_ocid`.

    Parameters
    ----------
    sequences : list of dict
        Per sequence: ``path``, ``n`` (instances recognised), ``correct``,
        ``accuracy``, ``skipped`` (no mesh), ``missed`` (not extracted,
        counted wrong), ``absent`` (annotated but not in the label image),
        ``objects`` (of its library), ``unknown_threshold`` (the threshold its
        library answered unknown below, ``"auto"`` resolved to the number the
        library chose at fit; None when every instance is named).
    overall : dict
        The same counts over all sequences, ``mean_sequence_accuracy``, and
        how far the answers' probabilities can be trusted: ``ece`` (expected
        calibration error, 10 bins, of the best candidate of every instance of
        an object with a mesh and its probability), ``wrong_confident``
        (wrong answers with probability at least 0.9) and ``abstained``
        (instances answered unknown).
    per_object : dict
        Per annotated object: ``n``, ``correct``, ``accuracy``, ``skipped``.
    by_occlusion : dict
        ``flag``: accuracy of the instances extraction flags occluded and
        not; ``annotation``: by the annotations' occlusion level.
    config : dict
        What was run: protocol, paths, training configuration, seconds.
    instances : list of dict
        One record per instance recognised.
    unknown : dict or None, default=None
        With ``include_unknown``: ``n`` (instances of objects without a
        mesh), ``rejected`` (of those, answered unknown) and
        ``false_rejects`` (instances of objects with a mesh answered
        unknown); else None.
    segmentation : dict or None, default=None
        With ``segment=True``: the quality of the frames' own segmentation
        against their label images, ``overall`` and per sequence path
        (:func:`segmentation_summary`); None otherwise.

    Examples
    --------
    >>> import os, tempfile
    >>> import open3d as o3d
    >>> from skslice.datasets import load_meshes, make_cluttered_scenes, write_ocid
    >>> from skslice.evaluation import evaluate_ocid
    >>> from skslice.training import TrainingConfig
    >>> folder = tempfile.mkdtemp()
    >>> for name, mesh in [("box", o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05)),
    ...                    ("can", o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12))]:
    ...     _ = o3d.io.write_triangle_mesh(os.path.join(folder, f"{name}.ply"), mesh)
    >>> scenes = make_cluttered_scenes(load_meshes(path=folder), 2, n_objects=2, random_state=1)
    >>> root = write_ocid(scenes, os.path.join(folder, "ocid"))
    >>> report = evaluate_ocid(root, meshes=folder, protocol="all",
    ...                        config=TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> print(report.format())  # doctest: +ELLIPSIS
    protocol: all (one library of all)
    sequence                          instances  correct  accuracy  skipped
    synthetic/table/top/mixed/seq000          2        2    100.0%        0
    synthetic/table/top/mixed/seq001          2        2    100.0%        0
    overall                                   4        4    100.0%        0
    mean over sequences: 100.0%
    probabilities: ECE ..., 0 wrong answer(s) with probability >= 0.9, 0 answered unknown
    by occlusion flag: occluded 1/1 (100.0%), not occluded 3/3 (100.0%)
    per object:
      box                            2/2   100.0%
      can                            2/2   100.0%
    time: ... s
    >>> sorted(report.to_dict())
    ['by_occlusion', 'config', 'overall', 'per_object', 'sequences']
    >>> [path.name for path in report.write(os.path.join(folder, "results"))]
    ['ocid_all.json', 'ocid_all_instances.tsv']
    """

    sequences: list
    overall: dict
    per_object: dict
    by_occlusion: dict
    config: dict
    instances: list = field(repr=False)
    unknown: dict | None = None
    segmentation: dict | None = None

    def to_dict(self) -> dict:
        """Return the report as plain JSON data (what ``skslice evaluate-ocid --json`` prints).

        Returns
        -------
        report : dict
            ``sequences``, ``overall``, ``per_object``, ``by_occlusion`` and ``config``,
            and ``unknown`` and ``segmentation`` when the report has them (not the
            per-instance records, which :meth:`write` puts in a TSV); only lists, dicts,
            strings, numbers, booleans and None.
        """
        out = {
            "sequences": self.sequences,
            "overall": self.overall,
            "per_object": self.per_object,
            "by_occlusion": self.by_occlusion,
            "config": self.config,
        }
        if self.unknown is not None:
            out["unknown"] = self.unknown
        if self.segmentation is not None:
            out["segmentation"] = self.segmentation
        return out

    def to_json(self, indent: int | None = 2) -> str:
        """Return :meth:`to_dict` as a JSON string.

        Parameters
        ----------
        indent : int or None, default=2
            Spaces per indentation level, as for :func:`json.dumps`; None writes one line.

        Returns
        -------
        text : str
            The JSON text (no trailing newline).
        """
        return json.dumps(self.to_dict(), indent=indent)

    def write(self, folder: str | os.PathLike) -> tuple[Path, Path]:
        """Write ``ocid_<protocol>.json`` and ``ocid_<protocol>_instances.tsv`` to ``folder``.

        Parameters
        ----------
        folder : path
            The output folder (created if missing; existing files of the same protocol are
            replaced).

        Returns
        -------
        report, instances : pathlib.Path
            The JSON file of :meth:`to_json` and the TSV of the per-instance records (one
            row per instance, ``sequence`` first).
        """
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        protocol = self.config["protocol"]
        report = out / f"ocid_{protocol}.json"
        report.write_text(self.to_json() + "\n")
        tsv = write_tsv(self.instances, out / f"ocid_{protocol}_instances.tsv", "sequence")
        return report, tsv

    def format(self) -> str:
        """Return the tables the command prints: per sequence, by occlusion, per object.

        Returns
        -------
        text : str
            Lines separated by newlines (no trailing newline): the protocol, a table of
            instances, correct answers, accuracy and skipped instances per sequence and
            overall, the probabilities' calibration, the accuracy by occlusion flag and
            per object, the segmentation quality when there is one, and the run time.
        """
        cfg, o = self.config, self.overall
        what = {"sequence": "one library per sequence", "all": "one library of all"}
        what = what[cfg["protocol"]]
        lines = [
            f"protocol: {cfg['protocol']} ({what})"
            + (", own segmentation of every frame" if self.segmentation else "")
        ]
        width = max([len("overall")] + [len(s["path"]) for s in self.sequences])
        lines.append(f"{'sequence':<{width}}  instances  correct  accuracy  skipped")
        for s in [*self.sequences, {**o, "path": "overall"}]:
            lines.append(
                f"{s['path']:<{width}}  {s['n']:9d}  {s['correct']:7d}  "
                f"{percent(s['accuracy']):>8}  {s['skipped']:7d}"
            )
        if len(self.sequences) > 1:
            lines.append(f"mean over sequences: {percent(o['mean_sequence_accuracy']).strip()}")
        if o["missed"]:
            lines.append(
                f"{o['missed']} annotated instance(s) could not be extracted (counted wrong)"
            )
        if o["absent"]:
            lines.append(
                f"{o['absent']} annotated id(s) absent from their label image (not counted)"
            )
        lines.append(
            f"probabilities: ECE {o['ece']}, {o['wrong_confident']} wrong answer(s) "
            f"with probability >= {WRONG_CONFIDENT}, {o['abstained']} answered unknown"
        )
        if self.unknown is not None:
            u = self.unknown
            lines.append(
                f"objects without a mesh: {u['rejected']}/{u['n']} answered unknown; "
                f"{u['false_rejects']} known object(s) answered unknown"
            )
        flag = self.by_occlusion["flag"]
        lines.append(
            "by occlusion flag: "
            + ", ".join(
                f"{k.replace('_', ' ')} {v['correct']}/{v['n']} ({percent(v['accuracy']).strip()})"
                for k, v in flag.items()
            )
        )
        lines.append("per object:")
        for name, c in self.per_object.items():
            if c["n"]:
                lines.append(
                    f"  {name:<28} {c['correct']:3d}/{c['n']:<3d} {percent(c['accuracy'])}"
                )
            else:
                lines.append(f"  {name:<28}   skipped {c['skipped']} (no mesh)")
        if self.segmentation is not None:
            lines.append("segmentation (annotated instances found with IoU >= 0.7):")
            for key, q in [
                *self.segmentation["sequences"].items(),
                ("overall", self.segmentation["overall"]),
            ]:
                lines.append(
                    f"  {key:<{width}}  {q['found']}/{q['n']} "
                    f"({percent(q['found_share']).strip()}), mean IoU "
                    f"{q['mean_iou'] or 0:.3f}, merged {q['merged']}, split {q['split']}"
                )
        lines.append(f"time: {cfg['seconds']:.0f} s")
        return "\n".join(lines)


def _log(verbose: bool, message: str) -> None:
    if verbose:
        print(message, file=sys.stderr, flush=True)


def _check_objects(annotations: dict, available: set, known: set, ann_path, meshes) -> None:
    named = sorted({r["object"] for rows in annotations.values() for r in rows})
    unknown = [n for n in named if n not in known]
    if unknown:
        raise ValueError(
            f"annotations file {str(ann_path)!r} names object(s) with no mesh in "
            f"{meshes or 'the bundled meshes'} and not known to lack one: "
            f"{', '.join(unknown)} (a typo? skip_objects, or --skip-objects, counts them as "
            "skipped)"
        )


class _Libraries:
    """The library of each sequence: trained once per set of objects, in memory only."""

    def __init__(self, meshes, available, config, protocol, n_jobs, verbose):
        self.meshes, self.available, self.config = meshes, available, config
        self.n_jobs, self.verbose = n_jobs, verbose
        self.trained: dict = {}
        self.shared = None
        self.any_trained = False
        if protocol == "all":
            _log(verbose, f"training one library of all {len(available)} objects")
            self.shared = self._train(sorted(available))

    def _train(self, names):
        from ..datasets import load_meshes

        self.any_trained = True
        return train_library(
            load_meshes(names, path=self.meshes),
            self.config,
            n_jobs=self.n_jobs,
            verbose=self.verbose,
        )

    def objects(self, meshed: list) -> list:
        return meshed if self.shared is None else sorted(self.available)

    def get(self, rel: str, meshed: list):
        if self.shared is not None:
            return self.shared
        if tuple(meshed) in self.trained:
            return self.trained[tuple(meshed)]  # the same objects as an earlier sequence
        if len(meshed) >= 2:
            _log(self.verbose, f"{rel}: training a library of {len(meshed)} objects")
            pipe = self._train(meshed)
            self.trained[tuple(meshed)] = pipe
            return pipe
        if len(meshed) == 1:
            _log(
                self.verbose,
                f"{rel}: a single object with a mesh, {meshed[0]}: nothing to tell apart",
            )
            return _OneObject(meshed[0])
        return None


def _score_frame(
    frame,
    rel,
    pipe,
    available,
    intrinsics,
    counts,
    per_object,
    instances,
    unknowns: dict,
    segmented=None,
):
    """Recognise the annotated instances of one frame and record every answer.

    ``unknowns``: ``unknown_threshold`` and ``include`` (also the instances of
    objects without a mesh, right when answered unknown). ``segmented``: a list
    to extend with the instances' segmentation matches when the frame is
    segmented from its depth (None: the frame's label images are used).
    """
    present = set(frame.instance_ids)
    counts["absent"] += sum(i not in present for i in frame.objects)
    here = {i: o for i, o in frame.objects.items() if i in present}
    known = {i: o for i, o in here.items() if o in available}
    can_abstain = pipe is not None and not isinstance(pipe, _OneObject)
    include = unknowns["include"] and can_abstain
    wanted = here if include else known
    counts["skipped"] += len(here) - len(wanted)
    for o in here.values():
        if o not in available and not include:
            per_object[o]["skipped"] += 1
    threshold = unknowns["threshold"] if can_abstain else None
    matches = None
    if segmented is not None:  # own segmentation: each instance gets its matched segment's
        _, _, matches = recognise_segmented(
            pipe if wanted else None,
            frame.depth,
            frame.labels,
            intrinsics,
            truth_ignore=frame.ignore,
            unknown_threshold=threshold,
        )
        segmented.extend({**matches[i], "sequence": rel} for i in here if i in matches)
        found = {i: m["record"] for i, m in matches.items() if m["record"] is not None}
    if not wanted or pipe is None:
        return
    if matches is None:
        clouds, _ = frame_clouds(frame.depth, frame.labels, intrinsics, frame.ignore)
        found = {
            r["id"]: r
            for r in recognise_clouds(
                pipe, [c for i, c in clouds.items() if i in wanted], unknown_threshold=threshold
            )
        }
    occl = {int(r["label_id"]): r.get("occlusion") for r in frame.annotations}
    for i, truth in sorted(wanted.items()):
        r = found.get(i)
        pred = None if r is None else r["object"]
        is_known = truth in available
        abstained = r is not None and r["unknown"]
        ok = pred == truth if is_known else abstained
        counts["n"] += 1
        counts["correct"] += ok
        counts["missed"] += r is None
        per_object[truth]["n"] += 1
        per_object[truth]["correct"] += ok
        row = {"sequence": rel, "frame": frame.stem, "label_id": int(i), "object": truth}
        row.update(_answer_fields(r, is_known, ok, abstained, occl.get(int(i))))
        if matches is not None:
            row.update(segment=matches[i]["segment"], iou=round(matches[i]["iou"], 4))
        instances.append(row)


def _answer_fields(r: dict | None, is_known: bool, ok: bool, abstained: bool, occlusion) -> dict:
    """Return an instance row's fields of the answer ``r`` (None: no cloud was found)."""
    return {
        "known": is_known,
        "predicted": None if r is None else r["object"],
        "correct": bool(ok),
        "probability": None if r is None else r["probability"],
        "candidates": [] if r is None else r["candidates"],
        "abstained": abstained,
        "occluded": None if r is None else r["occluded"],
        "occlusion": occlusion,
        "n_slices": None if r is None else r["n_slices"],
        "view_sets": [] if r is None else r["view_sets"],
    }


def _summary(seq_rows: list, instances: list, per_object: dict) -> tuple[dict, dict, dict]:
    n = sum(s["n"] for s in seq_rows)
    correct = sum(s["correct"] for s in seq_rows)
    accs = [s["accuracy"] for s in seq_rows if s["accuracy"] is not None]
    overall = {
        "n": n,
        "correct": int(correct),
        "accuracy": accuracy(correct, n),
        "skipped": sum(s["skipped"] for s in seq_rows),
        "missed": sum(s["missed"] for s in seq_rows),
        "absent": sum(s["absent"] for s in seq_rows),
        "mean_sequence_accuracy": round(float(np.mean(accs)), 4) if accs else None,
        **_confidence_summary(instances),
    }
    split = {}
    for key, flag in (("occluded", True), ("not_occluded", False)):
        rows = [r for r in instances if r["occluded"] is flag]
        k = sum(r["correct"] for r in rows)
        split[key] = {"n": len(rows), "correct": k, "accuracy": accuracy(k, len(rows))}
    by_level = defaultdict(list)
    for r in instances:
        if r["occlusion"]:
            by_level[r["occlusion"]].append(r["correct"])
    objects = {
        name: {
            "n": c["n"],
            "correct": c["correct"],
            "accuracy": accuracy(c["correct"], c["n"]),
            "skipped": c["skipped"],
        }
        for name, c in sorted(per_object.items())
    }
    by_occlusion = {
        "flag": split,
        "annotation": {
            lvl: {"n": len(v), "correct": int(sum(v)), "accuracy": accuracy(sum(v), len(v))}
            for lvl, v in sorted(by_level.items())
        },
    }
    return overall, objects, by_occlusion


def _confidence_summary(instances: list) -> dict:
    """``ece``, ``wrong_confident`` and ``abstained`` over the recorded answers."""
    from .._calibration import expected_calibration_error

    # calibration of the best candidate of every instance of a known object
    rated = [r for r in instances if r["known"] and r["candidates"]]
    ece = (
        expected_calibration_error(
            [r["candidates"][0][0] == r["object"] for r in rated],
            [r["probability"] for r in rated],
        )
        if rated
        else None
    )
    return {
        "ece": None if ece is None else round(ece, 4),
        "wrong_confident": sum(
            1
            for r in instances
            if r["predicted"] is not None
            and not r["correct"]
            and not r["abstained"]
            and r["probability"] >= WRONG_CONFIDENT
        ),
        "abstained": sum(1 for r in instances if r["abstained"]),
    }


def _unknown_summary(instances: list) -> dict:
    strangers = [r for r in instances if not r["known"]]
    return {
        "n": len(strangers),
        "rejected": sum(1 for r in strangers if r["abstained"]),
        "false_rejects": sum(1 for r in instances if r["known"] and r["abstained"]),
    }


def evaluate_ocid(
    root: str | os.PathLike,
    annotations: str | os.PathLike | None = None,
    meshes: str | os.PathLike | None = None,
    *,
    protocol: str = "sequence",
    config: TrainingConfig | None = None,
    skip_objects: Iterable[str] = (),
    intrinsics: Sequence[float] | None = None,
    unknown_threshold: float | str | None = None,
    include_unknown: bool = False,
    segment: bool = False,
    n_jobs: int | None = None,
    verbose: bool = False,
) -> OCIDReport:
    """Return the paper's evaluation on frames in OCID's layout.

    For each sequence under ``root`` (a folder holding ``depth/`` and
    ``label/``), train a library on the annotated objects of that sequence
    that have a mesh (``protocol="sequence"``, the paper's; sequences of the
    same objects share one), or one library of every mesh (``"all"``), and
    recognise every annotated instance of every frame. Instances of objects
    without a mesh are counted as skipped; instances that extraction does not
    return count as wrong.

    Parameters
    ----------
    root : str or path-like
        The OCID folder (or any folder inside it).
    annotations : str or path-like, default=None
        TSV with columns frame, label_id, object; None: ``root/annotations.tsv``.
    meshes : str or path-like, default=None
        A folder of mesh files; None: the bundled YCB meshes.
    protocol : {"sequence", "all"}, default="sequence"
    config : TrainingConfig, default=None
        How every library is trained; None: ``TrainingConfig()``.
    skip_objects : iterable of str, default=()
        Objects known to lack a mesh, counted as skipped (besides
        :data:`UNMESHED_OBJECTS`); any other object without a mesh is an error.
    intrinsics : (fx, fy, cx, cy), default=None
        The camera; None: OCID's (:func:`frame_intrinsics`).
    unknown_threshold : float, "auto" or None, default=None
        The libraries' ``unknown_threshold``
        (:class:`~skslice.ObjectUnityLibrary`): an instance whose best
        candidate is less probable, or whose size fits no object, is answered
        unknown (wrong for an object with a mesh); "auto": the threshold each
        library chose at fit. None: always an object.
    include_unknown : bool, default=False
        Also recognise the instances of annotated objects without a mesh,
        right when answered unknown (they are no longer skipped), and report
        ``unknown``.
    segment : bool, default=False
        Find the objects by segmenting the depth, not from the label images.
    n_jobs : int, default=None
        Processes for training.
    verbose : bool, default=False
        Progress on stderr.

    Returns
    -------
    report : OCIDReport
        The counts and accuracies per sequence, overall, per object and by occlusion, the
        configuration that was run and one record per recognised instance.

    Examples
    --------
    >>> import os, tempfile
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes, write_ocid
    >>> from skslice.evaluation import evaluate_ocid
    >>> from skslice.training import TrainingConfig
    >>> folder = tempfile.mkdtemp()
    >>> o3d.io.write_triangle_mesh(os.path.join(folder, "box.ply"),
    ...     o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05))
    True
    >>> o3d.io.write_triangle_mesh(os.path.join(folder, "can.ply"),
    ...     o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12))
    True
    >>> from skslice.datasets import load_meshes
    >>> scenes = make_cluttered_scenes(load_meshes(path=folder), 2, n_objects=2, random_state=1)
    >>> root = write_ocid(scenes, os.path.join(folder, "ocid"))
    >>> report = evaluate_ocid(root, meshes=folder,
    ...                        config=TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> report.overall["n"], len(report.sequences), report.config["protocol"]
    (4, 2, 'sequence')
    """
    config = TrainingConfig() if config is None else config
    root, ann_path, available = _checked_inputs(root, annotations, meshes, protocol, skip_objects)
    sequences = ocid_sequences(root, ann_path)

    t0 = time.perf_counter()
    libraries = _Libraries(meshes, available, config, protocol, n_jobs, verbose)
    seq_rows, instances = [], []
    segmented: list | None = [] if segment else None
    per_object: dict = defaultdict(Counter)
    for seq, frames in sequences.items():
        rel = seq.relative_to(root).as_posix() if seq != root else "."
        names = sorted({n for f in frames for n in f.objects.values()})
        meshed = [n for n in names if n in available]
        pipe = libraries.get(rel, meshed)
        counts = Counter(n=0, correct=0, skipped=0, missed=0, absent=0)
        annotated = [f for f in frames if f.objects]
        for frame in _progress(annotated, verbose, f"recognising {rel}"):
            _score_frame(
                frame,
                rel,
                pipe,
                available,
                intrinsics,
                counts,
                per_object,
                instances,
                {"threshold": unknown_threshold, "include": include_unknown},
                segmented,
            )
        seq_rows.append(
            {
                "path": rel,
                **_counts_row(counts),
                "objects": libraries.objects(meshed),
                "unknown_threshold": _threshold_used(pipe, unknown_threshold),
            }
        )
    overall, objects, by_occlusion = _summary(seq_rows, instances, per_object)
    training = config.to_dict()
    training.pop("pipeline_params", None)
    run = {
        "protocol": protocol,
        "root": str(root),
        "annotations": str(ann_path),
        "meshes": str(meshes) if meshes else "bundled",
        "intrinsics": list(intrinsics) if intrinsics is not None else "ocid",
        "unknown_threshold": unknown_threshold,
        "include_unknown": bool(include_unknown),
        "segment": bool(segment),
        "training": training if libraries.any_trained else None,
        "pipeline_params": {k: repr(v) for k, v in config.pipeline_params.items()},
        "seconds": round(time.perf_counter() - t0, 1),
    }
    quality = None if segmented is None else _segmentation_quality(segmented, seq_rows)
    return OCIDReport(
        seq_rows,
        overall,
        objects,
        by_occlusion,
        run,
        instances,
        _unknown_summary(instances) if include_unknown else None,
        quality,
    )


def _checked_inputs(root, annotations, meshes, protocol: str, skip_objects) -> tuple:
    """Return the root, the annotations file and the objects with a mesh, once checked."""
    from ..datasets import mesh_names
    from ..datasets._ocid import _read_annotations

    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"OCID root {str(root)!r} is not a folder")
    ann_path = Path(annotations) if annotations else root / "annotations.tsv"
    if not ann_path.is_file():
        raise ValueError(f"annotations file {str(ann_path)!r} does not exist")
    available = set(mesh_names(meshes))
    allowed = available | set(UNMESHED_OBJECTS) | set(skip_objects)
    _check_objects(_read_annotations(ann_path), available, allowed, ann_path, meshes)
    return root, ann_path, available


def _threshold_used(pipe, unknown_threshold) -> float | None:
    """Return the threshold a sequence's library answered unknown below ("auto" resolved)."""
    if unknown_threshold is None or pipe is None or isinstance(pipe, _OneObject):
        return None
    lib = pipe[-1]
    before = lib.unknown_threshold
    lib.set_params(unknown_threshold=unknown_threshold)
    try:
        return lib.unknown_threshold_
    finally:
        lib.set_params(unknown_threshold=before)


def _counts_row(counts: Counter) -> dict:
    """Return a sequence's counts as its row of the report."""
    return {
        "n": counts["n"],
        "correct": int(counts["correct"]),
        "accuracy": accuracy(counts["correct"], counts["n"]),
        "skipped": counts["skipped"],
        "missed": counts["missed"],
        "absent": counts["absent"],
    }


def _segmentation_quality(segmented: list, seq_rows: list) -> dict:
    """Return the segmentation summary overall and per sequence."""
    per_sequence = {
        s["path"]: segmentation_summary(r for r in segmented if r["sequence"] == s["path"])
        for s in seq_rows
    }
    return {"overall": segmentation_summary(segmented), "sequences": per_sequence}


def _progress(items: list, verbose: bool, desc: str):
    from tqdm.auto import tqdm

    return tqdm(items, disable=not verbose, file=sys.stderr, desc=desc, unit="frame")
