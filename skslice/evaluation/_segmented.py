"""Recognising a frame from its own segmentation, and how well that segmentation did."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .._camera import Intrinsics
from .._labels import TABLE_IGNORE
from ._recognise import frame_clouds, frame_intrinsics, recognise_clouds
from ._report import accuracy

__all__ = ["recognise_segmented", "segmentation_summary"]

#: IoU from which an annotated instance counts as found.
FOUND_IOU = 0.7


def recognise_segmented(
    pipeline,
    depth: Any,
    truth: Any = None,
    intrinsics: Intrinsics | Sequence[float] | None = None,
    *,
    truth_ignore: Iterable[int] = TABLE_IGNORE,
    unknown_threshold: float | None = None,
    **segment_params: Any,
) -> tuple[np.ndarray, list[dict], dict]:
    """Segment a depth frame (:func:`skslice.scene.segment_tabletop`), recognise every segment.

    With annotated instances ``truth``, every segment is matched to the
    instance it overlaps most (:func:`skslice.scene.match_segments`), and each
    instance takes the record of the best segment matched to it.

    Parameters
    ----------
    pipeline : Pipeline or None
        A fitted :func:`~skslice.slicing_pipeline`; None: segment (and match)
        only, no records.
    depth : array-like of shape (height, width)
        Depth in millimetres (uint16, 0 = no reading).
    truth : array-like of shape (height, width), default=None
        Annotated instance ids, if any.
    intrinsics : Intrinsics or (fx, fy, cx, cy), default=None
        The camera (:func:`frame_intrinsics`).
    truth_ignore : iterable of int, default=(0, 1, 2)
        Label ids of ``truth`` that are not objects.
    unknown_threshold : float, default=None
        Passed to :func:`recognise_clouds`: a segment whose best candidate is
        less probable is answered unknown.
    **segment_params
        Passed to :func:`~skslice.scene.segment_tabletop`.

    Returns
    -------
    segments : ndarray of shape (height, width), uint16
        The label image used (OCID's table-top convention).
    records : list of dict
        One per segment, as :func:`recognise_clouds` gives them (``id``: the
        segment's label).
    matches : dict of int to dict
        Per annotated instance: :func:`~skslice.scene.match_segments`'s row
        (``segment``, ``iou``, ``merged``, ``split``, ...) and ``record``, the
        matched segment's record or None. Empty without ``truth``.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import recognise_segmented
    >>> from skslice.training import TrainingConfig, train_library
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> pipe = train_library(meshes, TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=1)
    >>> segments, records, matches = recognise_segmented(pipe, scene.depth, scene.labels)
    >>> len(records), sorted(matches), all(m["iou"] > 0.9 for m in matches.values())
    (2, [3, 4], True)
    """
    from ..scene import match_segments, segment_tabletop

    depth = np.asarray(depth)
    K = frame_intrinsics(depth.shape, intrinsics)
    segments = segment_tabletop(depth, K, **segment_params)
    records = []
    if pipeline is not None:
        clouds, _ = frame_clouds(depth, segments, K, TABLE_IGNORE)
        records = recognise_clouds(
            pipeline, list(clouds.values()), unknown_threshold=unknown_threshold
        )
    matches: dict = {}
    if truth is not None:
        by_segment = {r["id"]: r for r in records}
        rows = match_segments(
            segments,
            np.asarray(truth).astype(np.int64),
            ignore=TABLE_IGNORE,
            truth_ignore=truth_ignore,
        )
        matches = {m["id"]: {**m, "record": by_segment.get(m["segment"])} for m in rows}
    return segments, records, matches


def segmentation_summary(rows: Iterable[dict]) -> dict:
    """Return the segmentation quality over per-instance rows with ``iou``, ``merged``, ``split``.

    Parameters
    ----------
    rows : iterable of dict
        One row per annotated instance, as :func:`skslice.scene.match_segments` gives them:
        ``iou`` (float in [0, 1]), ``merged`` and ``split`` (bool).

    Returns
    -------
    summary : dict
        ``n`` (rows), ``found`` (instances with IoU >= 0.7), ``found_share``
        (``found / n``, None without rows), ``mean_iou`` (rounded to 4 decimals, None
        without rows), ``merged`` and ``split`` (counts).

    Examples
    --------
    >>> from skslice.evaluation import segmentation_summary
    >>> segmentation_summary([{"iou": 0.9, "merged": False, "split": False},
    ...                       {"iou": 0.4, "merged": True, "split": False}])
    {'n': 2, 'found': 1, 'found_share': 0.5, 'mean_iou': 0.65, 'merged': 1, 'split': 0}
    """
    rows = list(rows)
    iou = np.array([r["iou"] for r in rows], dtype=np.float64)
    found = int((iou >= FOUND_IOU).sum())
    return {
        "n": len(rows),
        "found": found,
        "found_share": accuracy(found, len(rows)),
        "mean_iou": round(float(iou.mean()), 4) if rows else None,
        "merged": int(sum(bool(r["merged"]) for r in rows)),
        "split": int(sum(bool(r["split"]) for r in rows)),
    }
