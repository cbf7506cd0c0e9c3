"""How well a segmentation recovers the annotated instances of a frame: IoU, merges, splits."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from .._labels import TABLE_IGNORE

__all__ = ["match_segments"]


def match_segments(
    segments: Any,
    truth: Any,
    *,
    ignore: Iterable[int] = TABLE_IGNORE,
    truth_ignore: Iterable[int] | None = None,
    split_share: float = 0.2,
) -> list[dict]:
    """Match the segments of a label image to the annotated instances of another.

    Every segment (a label of ``segments`` not in ``ignore``) is matched to the
    annotated instance (a label of ``truth`` not in ``truth_ignore``) it has the
    largest intersection over union with. Each instance then takes, of the
    segments matched to it, the one of largest IoU; an instance no segment is
    matched to has ``segment`` None and IoU 0.

    Parameters
    ----------
    segments : ndarray of shape (height, width) of int
        The segmentation (e.g. :func:`segment_tabletop`).
    truth : ndarray of shape (height, width) of int
        The annotated instances.
    ignore : iterable of int, default=(0, 1, 2)
        Labels of ``segments`` that are not objects (OCID's table scenes: no
        depth, background, table).
    truth_ignore : iterable of int, default=None
        Labels of ``truth`` that are not objects; None: ``ignore``.
    split_share : float, default=0.2
        An instance is *split* when two or more segments each hold at least
        this share of its pixels.

    Returns
    -------
    matches : list of dict
        One per annotated instance, in increasing id order: ``id``, ``pixels``
        (its area), ``segment`` (the matched segment id or None), ``iou``,
        ``merged`` (the segment holding most of its pixels also holds most of
        the pixels of another instance: two objects in one segment), ``split``.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.scene import match_segments
    >>> truth = np.array([[3, 3, 4, 4, 2, 5, 5, 5]])
    >>> found = np.array([[7, 7, 7, 7, 2, 8, 9, 9]])   # 3 and 4 merged, 5 split
    >>> [(m["id"], m["segment"], round(m["iou"], 2), m["merged"], m["split"])
    ...  for m in match_segments(found, truth)]
    [(3, 7, 0.5, True, False), (4, None, 0.0, True, False), (5, 9, 0.67, False, True)]
    """
    seg = np.asarray(segments)
    tru = np.asarray(truth)
    if seg.shape != tru.shape or seg.ndim != 2:
        raise ValueError(
            f"segments and truth must be label images of one shape, got {seg.shape} and "
            f"{tru.shape}"
        )
    for name, a in (("segments", seg), ("truth", tru)):
        if not np.issubdtype(a.dtype, np.integer):
            raise TypeError(f"{name} must hold integer labels, got dtype {a.dtype}")
    if not 0 < split_share <= 0.5:
        raise ValueError(f"split_share must lie in (0, 0.5], got {split_share!r}")
    ignore = [int(i) for i in ignore]
    t_ignore = ignore if truth_ignore is None else [int(i) for i in truth_ignore]
    s_obj = ~np.isin(seg, ignore)
    t_obj = ~np.isin(tru, t_ignore)
    s_ids, s_area = np.unique(seg[s_obj], return_counts=True)
    t_ids, t_area = np.unique(tru[t_obj], return_counts=True)
    if t_ids.size == 0:
        return []
    both = s_obj & t_obj
    inter = np.zeros((t_ids.size, s_ids.size), dtype=np.int64)
    if s_ids.size:
        ti = np.searchsorted(t_ids, tru[both])
        si = np.searchsorted(s_ids, seg[both])
        np.add.at(inter, (ti, si), 1)
    iou = inter / np.maximum(t_area[:, None] + s_area[None, :] - inter, 1)
    best_iou = np.zeros(t_ids.size)
    best_seg: list[int | None] = [None] * t_ids.size
    if s_ids.size:
        owner = np.argmax(iou, axis=0)  # the instance each segment is matched to
        for j in range(s_ids.size):
            i = owner[j]
            if iou[i, j] > best_iou[i]:
                best_iou[i], best_seg[i] = iou[i, j], int(s_ids[j])
    out = []
    for i, tid in enumerate(t_ids):
        merged = split = False
        if s_ids.size and inter[i].max() > 0:
            j = int(np.argmax(inter[i]))
            holders = np.nonzero(inter[:, j] * 2 > t_area)[0]  # instances mostly in segment j
            merged = bool(inter[i, j] * 2 > t_area[i] and holders.size >= 2)
            split = bool((inter[i] >= split_share * t_area[i]).sum() >= 2)
        out.append(
            {
                "id": int(tid),
                "pixels": int(t_area[i]),
                "segment": best_seg[i],
                "iou": float(best_iou[i]),
                "merged": merged,
                "split": split,
            }
        )
    return out
