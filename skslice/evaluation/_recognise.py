"""Recognising the objects of a depth frame: one record per object instance."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .._camera import Intrinsics
from .._labels import TABLE_IGNORE

__all__ = ["frame_clouds", "frame_intrinsics", "recognise_clouds", "recognise_frame"]


def frame_intrinsics(
    shape: tuple[int, int], intrinsics: Intrinsics | Sequence[float] | None = None
) -> Intrinsics:
    """Return the camera of a frame of ``shape`` (height, width).

    Parameters
    ----------
    shape : (int, int)
        The image's height and width.
    intrinsics : Intrinsics or (fx, fy, cx, cy), default=None
        The camera; None: OCID's, or for another image size OCID's focal
        length with the principal point at the image centre.

    Returns
    -------
    intrinsics : Intrinsics
        ``intrinsics`` itself when it is an :class:`~skslice.Intrinsics` (checked against
        ``shape``), else a camera of that image size.

    Examples
    --------
    >>> from skslice.evaluation import frame_intrinsics
    >>> frame_intrinsics((480, 640)).cx, frame_intrinsics((100, 200)).cx
    (319.5, 99.5)
    """
    h, w = (int(v) for v in shape)
    if isinstance(intrinsics, Intrinsics):
        if (intrinsics.height, intrinsics.width) != (h, w):
            raise ValueError(
                f"intrinsics are for {intrinsics.width}x{intrinsics.height} images, the frame "
                f"is {w}x{h}"
            )
        return intrinsics
    if intrinsics is None:
        base = Intrinsics.ocid()
        if (base.height, base.width) == (h, w):
            return base
        return Intrinsics(base.fx, base.fy, (w - 1) / 2, (h - 1) / 2, w, h)
    fx, fy, cx, cy = intrinsics
    return Intrinsics(fx, fy, cx, cy, w, h)


def frame_clouds(
    depth: Any,
    labels: Any,
    intrinsics: Intrinsics | Sequence[float] | None = None,
    ignore: Iterable[int] = TABLE_IGNORE,
) -> tuple[dict, list[str]]:
    """Return the object clouds of a frame by instance id, and the extraction's notes.

    :func:`skslice.scene.extract_objects` with its warnings (instances too
    small, a table plane not found, ...) collected as one-line notes instead of
    shown.

    Parameters
    ----------
    depth : array-like of shape (height, width)
        Depth in millimetres (uint16, 0 = no reading), as OCID stores it.
    labels : array-like of shape (height, width)
        Instance ids.
    intrinsics : Intrinsics or (fx, fy, cx, cy), default=None
        The camera (:func:`frame_intrinsics`).
    ignore : iterable of int, default=(0, 1, 2)
        Label ids that are not objects (OCID's table-top scenes).

    Returns
    -------
    clouds : dict of int to ObjectCloud
        The extracted object clouds (camera-frame points in metres, with ``boundary`` and
        ``occluded`` set), by instance id; an instance too small to describe is missing.
    notes : list of str
        The first line of each warning of the extraction, in the order issued.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import frame_clouds
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=1)
    >>> clouds, notes = frame_clouds(scene.depth, scene.labels, ignore=scene.ignore)
    >>> sorted(clouds), notes
    ([3, 4], [])

    An object of a small image is too small to describe:

    >>> K = Intrinsics(fx=80.0, fy=80.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> small_box = o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04)
    >>> small, = make_cluttered_scenes({"box": small_box}, 1, n_objects=1, random_state=0,
    ...                                intrinsics=K)
    >>> frame_clouds(small.depth, small.labels, K)
    ({}, ['instance 3: only 30 pixels with depth (min_points=50); skipped'])
    """
    from ..scene import extract_objects

    depth = np.asarray(depth)
    K = frame_intrinsics(depth.shape, intrinsics)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        clouds = extract_objects(depth, labels, K, ignore=tuple(ignore))
    notes = [str(w.message).splitlines()[0] for w in caught]
    return {c.instance_id: c for c in clouds}, notes


def _record(cloud, i: int, **fields: Any) -> dict:
    out = {
        "id": int(cloud.instance_id) if cloud.instance_id is not None else i,
        "object": None,
        "probability": 0.0,
        "occluded": None if cloud.occluded is None else bool(cloud.occluded),
        "n_slices": None,
        "observed_slices": None,
        "view_set": None,
        "view_sets": [],
        "candidates": [],
        "unknown": False,
        "reason": "",
        "error": None,
    }
    out.update(fields)
    return out


@contextlib.contextmanager
def _threshold(pipeline, unknown_threshold):
    """Return the library of ``pipeline`` with ``unknown_threshold`` set for a while (if given)."""
    lib = pipeline[-1]
    if unknown_threshold is None:
        yield
        return
    before = lib.unknown_threshold
    lib.set_params(unknown_threshold=unknown_threshold)
    try:
        yield
    finally:
        lib.set_params(unknown_threshold=before)


class _OneObject:
    """Stands in for a library when there is a single object to recognise."""

    def __init__(self, name):
        self.classes_ = np.array([name])


def recognise_clouds(
    pipeline,
    clouds: list,
    *,
    unknown_threshold: float | str | None = None,
    n_candidates: int = 3,
) -> list[dict]:
    """Recognise object clouds with a fitted pipeline: one record per cloud, same order.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted :func:`~skslice.slicing_pipeline`.
    clouds : list of ObjectCloud
        Camera-frame object clouds (:func:`skslice.scene.extract_objects`).
    unknown_threshold : float, "auto" or None, default=None
        When given, the library's ``unknown_threshold`` for this call: a cloud
        whose best candidate is less probable, or whose size fits no object,
        is answered with the library's unknown label; "auto": the threshold
        the library chose at fit (``auto_threshold_``). None: the library's own.
    n_candidates : int, default=3
        Candidates listed per cloud.

    Returns
    -------
    records : list of dict
        Keys ``id`` (the instance id, else the position), ``object`` (the
        answer: a class, or the unknown label), ``probability`` (the
        combined probability of the best candidate,
        :meth:`~skslice.ObjectUnityLibrary.predict_confidence`),
        ``candidates`` (the ``n_candidates`` most probable ``[class,
        probability]``), ``unknown`` (True where the library abstains),
        ``reason`` (why, or why the size check changed the answer),
        ``occluded``, ``n_slices`` (the slice count of the model whose answer
        was taken), ``observed_slices``, ``view_set`` (of that model),
        ``view_sets`` (all consulted) and ``error`` (None, or why the cloud
        could not be described; ``object`` is then None).

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import frame_clouds, recognise_clouds
    >>> from skslice.training import TrainingConfig, train_library
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> pipe = train_library(meshes, TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=1)
    >>> clouds, _ = frame_clouds(scene.depth, scene.labels, ignore=scene.ignore)
    >>> records = recognise_clouds(pipe, list(clouds.values()))
    >>> [(r["id"], r["object"], r["unknown"]) for r in records]
    [(3, 'box', False), (4, 'can', False)]
    """
    if not clouds:
        return []
    if isinstance(pipeline, _OneObject):
        name = str(pipeline.classes_[0])
        return [
            _record(c, i, object=name, probability=1.0, candidates=[[name, 1.0]])
            for i, c in enumerate(clouds)
        ]
    try:
        with warnings.catch_warnings(), _threshold(pipeline, unknown_threshold):
            warnings.simplefilter("ignore")
            batch = pipeline[:-1].transform(clouds)
            consulted = pipeline[-1].explain(batch)
            unknown_label = pipeline[-1].unknown_label_
    except ValueError:
        if len(clouds) == 1:
            raise
        out = []
        for c in clouds:
            try:
                out.extend(
                    recognise_clouds(
                        pipeline,
                        [c],
                        unknown_threshold=unknown_threshold,
                        n_candidates=n_candidates,
                    )
                )
            except ValueError as exc:
                out.append(_record(c, len(out), error=str(exc).splitlines()[0]))
        return out
    out = []
    for i, (cloud, entries) in enumerate(zip(clouds, consulted)):
        best = next(e for e in entries if e["chosen"])
        answer = best["answer"]
        out.append(
            _record(
                cloud,
                i,
                object=str(answer),
                probability=round(float(best["confidence"]), 4),
                candidates=[[str(n), round(p, 4)] for n, p in best["candidates"][:n_candidates]],
                unknown=bool(answer == unknown_label),
                reason=best["reason"],
                n_slices=int(best["n_slices"]),
                observed_slices=int(batch.n_observed_slices[i]),
                view_set=str(best["view_set"]),
                view_sets=[str(e["view_set"]) for e in entries],
            )
        )
    return out


def recognise_frame(
    pipeline,
    depth: Any,
    labels: Any,
    intrinsics: Intrinsics | Sequence[float] | None = None,
    *,
    ignore: Iterable[int] = TABLE_IGNORE,
    unknown_threshold: float | str | None = None,
) -> list[dict]:
    """Extract the objects of a labelled depth frame and recognise each.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted :func:`~skslice.slicing_pipeline`.
    depth : array-like of shape (height, width)
        Depth in millimetres (uint16, 0 = no reading), as OCID stores it.
    labels : array-like of shape (height, width)
        Instance ids.
    intrinsics : Intrinsics or (fx, fy, cx, cy), default=None
        The camera (:func:`frame_intrinsics`).
    ignore : iterable of int, default=(0, 1, 2)
        Label ids that are not objects (OCID's table-top scenes).
    unknown_threshold : float, "auto" or None, default=None
        As for :func:`recognise_clouds`.

    Returns
    -------
    records : list of dict
        One per extracted instance, as :func:`recognise_clouds` gives them.
        The extraction's warnings (e.g. instances too small to describe) are
        issued as warnings.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import recognise_frame
    >>> from skslice.training import TrainingConfig, train_library
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> pipe = train_library(meshes, TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=1)
    >>> records = recognise_frame(pipe, scene.depth, scene.labels, ignore=scene.ignore)
    >>> sorted(r["id"] for r in records), sorted(records[0])[:3]
    ([3, 4], ['candidates', 'error', 'id'])
    """
    from ..scene import extract_objects

    depth = np.asarray(depth)
    K = frame_intrinsics(depth.shape, intrinsics)
    clouds = extract_objects(depth, labels, K, ignore=tuple(ignore))
    return recognise_clouds(pipeline, clouds, unknown_threshold=unknown_threshold)
