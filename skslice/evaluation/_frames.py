"""Frames to recognise: a folder in OCID's layout, or depth images with or without labels."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._labels import TABLE_IGNORE

__all__ = ["InputFrame", "format_record", "read_frames"]


class InputFrame(NamedTuple):
    """One frame to recognise: its name, depth and label images and the ids that are not objects.

    Parameters
    ----------
    name : str
        The frame's name: its path relative to the OCID root, or the depth file's path.
    depth : ndarray of shape (height, width)
        Depth in millimetres (0: no reading).
    labels : ndarray of shape (height, width)
        Instance labels, given or from :func:`skslice.scene.segment_tabletop`.
    ignore : tuple of int
        Label ids that are not objects.
    segmented : bool
        Whether ``labels`` come from the frame's own segmentation.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.evaluation import InputFrame
    >>> frame = InputFrame("f0.png", np.zeros((2, 3), np.uint16), np.full((2, 3), 2, np.uint16),
    ...                    (0, 1, 2), segmented=False)
    >>> frame.name, frame.depth.shape, frame.segmented
    ('f0.png', (2, 3), False)

    :func:`read_frames` yields them.
    """

    name: str
    depth: np.ndarray
    labels: np.ndarray
    ignore: tuple
    segmented: bool


def _check_counts(depths: Sequence, labels: Sequence, save_labels: Sequence) -> None:
    if not depths or (labels and len(depths) != len(labels)):
        raise ValueError(
            "give a frames folder, or depth images with as many label images, or none to "
            f"segment (got {len(depths)} depth and {len(labels)} label images)"
        )
    if save_labels and len(save_labels) != len(depths):
        raise ValueError(
            f"give one label file to save per depth image (got {len(save_labels)} for "
            f"{len(depths)})"
        )


def read_frames(
    root: str | os.PathLike | None = None,
    depths: Sequence[str | os.PathLike] = (),
    labels: Sequence[str | os.PathLike] = (),
    *,
    save_labels: Sequence[str | os.PathLike] = (),
    intrinsics: Any = None,
    notify: Callable[[str], None] | None = None,
) -> Iterator[InputFrame]:
    """Yield the frames to recognise, one at a time, segmenting those without labels.

    Parameters
    ----------
    root : path, default=None
        A folder in OCID's layout (sequences holding ``depth/`` and ``label/``): every frame
        of it, with each sequence's own ignored ids. When given, the other sources are unused.
    depths : sequence of path, default=()
        16-bit depth PNGs in millimetres.
    labels : sequence of path, default=()
        16-bit instance label PNGs, one per depth image; empty: each depth image is
        segmented by :func:`skslice.scene.segment_tabletop`.
    save_labels : sequence of path, default=()
        Where to write the label image used for each depth image (16-bit PNG), or empty.
    intrinsics : Intrinsics or (fx, fy, cx, cy), default=None
        The camera, for segmentation (None: OCID's; see
        :func:`skslice.evaluation.frame_intrinsics`).
    notify : callable, default=None
        Called with a one-line note when a frame is segmented.

    Yields
    ------
    frame : InputFrame
        The frame's name, depth, labels, ignored ids and whether it was segmented.

    Raises
    ------
    ValueError
        When the counts of depth, label and save files do not match, or a depth and its
        label image differ in size.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from PIL import Image
    >>> from skslice.evaluation import read_frames
    >>> d = tempfile.mkdtemp()
    >>> depth = np.full((48, 64), 1000, np.uint16); labels = np.full((48, 64), 2, np.uint16)
    >>> labels[10:20, 10:20] = 3
    >>> Image.fromarray(depth).save(os.path.join(d, "d.png"))
    >>> Image.fromarray(labels).save(os.path.join(d, "l.png"))
    >>> [(f.segmented, int(f.labels.max())) for f in read_frames(
    ...     None, [os.path.join(d, "d.png")], [os.path.join(d, "l.png")])]
    [(False, 3)]
    """
    from ..datasets import read_ocid, read_png
    from ..scene import segment_tabletop
    from ._recognise import frame_intrinsics

    if root is not None:
        root = Path(root)
        for f in read_ocid(root, annotations=False):
            name = (f.sequence / f.stem).relative_to(root).as_posix()
            yield InputFrame(name, f.depth, f.labels, tuple(f.ignore), False)
        return
    depths, labels, save_labels = list(depths), list(labels), list(save_labels)
    _check_counts(depths, labels, save_labels)
    for i, d in enumerate(depths):
        depth = read_png(d, "depth")
        if labels:
            ids = read_png(labels[i], "label")
        else:
            if notify is not None:
                notify(f"{d}: no labels: segmenting the table top from the depth alone")
            ids = segment_tabletop(depth, frame_intrinsics(depth.shape, intrinsics))
        if depth.shape != ids.shape:
            raise ValueError(
                f"depth image {d} ({depth.shape[1]}x{depth.shape[0]}) and label "
                f"image {labels[i]} ({ids.shape[1]}x{ids.shape[0]}) differ in size"
            )
        if save_labels:
            from PIL import Image

            Image.fromarray(ids.astype("uint16")).save(save_labels[i])
        yield InputFrame(str(d), depth, ids, TABLE_IGNORE, not labels)


def format_record(frame: str, record: dict, as_json: bool = False) -> str:
    """Return one line for a recognised instance, as ``skslice recognize`` prints it.

    Parameters
    ----------
    frame : str
        The frame's name.
    record : dict
        A record of :func:`skslice.evaluation.recognise_clouds`.
    as_json : bool, default=False
        One JSON object (the record with a ``frame`` key) instead of tab-separated fields:
        frame, id, object, probability, occluded, slices, view sets, candidates (and the
        reason of an unknown answer, or the error of an instance that could not be read).

    Returns
    -------
    line : str
        The line, without its newline.

    Examples
    --------
    >>> from skslice.evaluation import format_record
    >>> r = {"id": 3, "object": "mug", "probability": 0.91, "occluded": False,
    ...      "n_slices": 4, "view_sets": ["top"], "candidates": [("mug", 0.91)],
    ...      "unknown": False, "reason": None, "error": None}
    >>> format_record("f0", r).split()[:3]
    ['f0', '3', 'mug']
    """
    occluded = {None: "?", True: "yes", False: "no"}[record["occluded"]]
    if as_json:
        return json.dumps({"frame": frame, **record})
    if record["error"] is not None:
        return (
            f"{frame}\t{record['id']}\t-\t0.000\toccluded={occluded}\t-\t-\t-\t({record['error']})"
        )
    cands = ",".join(f"{n}:{p:.3f}" for n, p in record["candidates"])
    why = f"\t({record['reason']})" if record["unknown"] and record["reason"] else ""
    return (
        f"{frame}\t{record['id']}\t{record['object']}\t{record['probability']:.3f}\t"
        f"occluded={occluded}\tslices={record['n_slices']}\t"
        f"view_sets={','.join(record['view_sets'])}\tcandidates={cands}{why}"
    )
