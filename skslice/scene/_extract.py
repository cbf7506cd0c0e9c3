"""From a depth frame and its instance labels to one :class:`~skslice.ObjectCloud` per object."""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from typing import Any, NamedTuple

import numpy as np
from scipy import ndimage

from .._camera import Intrinsics, backproject
from .._cloud import ObjectCloud
from .._labels import TABLE_IGNORE

__all__ = ["check_frame", "extract_objects"]

# The 8-neighbourhood, as (row, column) offsets.
_OFFSETS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
_CROSS = ndimage.generate_binary_structure(2, 1)
_SQUARE = np.ones((3, 3), dtype=bool)


def check_frame(
    depth: Any,
    labels: Any,
    intrinsics: Intrinsics | None = None,
    depth_scale: float | None = None,
) -> tuple[np.ndarray, np.ndarray, Intrinsics]:
    """Validate a depth image and its labels; return depth in metres, labels, intrinsics.

    Integer depth is multiplied by ``depth_scale`` (None: 0.001, millimetres);
    floating-point depth is taken to be in metres already unless ``depth_scale``
    is given. Zero and non-finite depths mean "no reading" and come back as 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.scene._extract import check_frame
    >>> from skslice import Intrinsics
    >>> K = Intrinsics(fx=1.0, fy=1.0, cx=0.0, cy=0.0, width=2, height=1)
    >>> z, lab, _ = check_frame(np.array([[1000, 0]], dtype=np.uint16), [[3, 0]], K)
    >>> z
    array([[1., 0.]])
    """
    if intrinsics is None:
        intrinsics = Intrinsics.ocid()
    if not isinstance(intrinsics, Intrinsics):
        raise TypeError(f"intrinsics must be a skslice.Intrinsics or None, got {intrinsics!r}")
    if depth is None or isinstance(depth, (str, bytes)):
        raise TypeError(f"depth must be a 2-D array of numbers, got {type(depth).__name__}")
    depth = np.asarray(depth)
    if depth.dtype == bool or not np.issubdtype(depth.dtype, np.number):
        raise TypeError(f"depth must hold numbers, got an array of dtype {depth.dtype}")
    if np.issubdtype(depth.dtype, np.complexfloating):
        raise TypeError("depth must hold real numbers, got complex values")
    if depth.ndim != 2:
        raise ValueError(
            f"depth must be a 2-D image (height, width), got shape {depth.shape}"
            + (" (a multi-channel image?)" if depth.ndim == 3 else "")
        )
    if labels is None or isinstance(labels, (str, bytes)):
        raise TypeError(f"labels must be a 2-D array of integers, got {type(labels).__name__}")
    labels = np.asarray(labels)
    if labels.shape != depth.shape:
        raise ValueError(f"labels have shape {labels.shape} but depth has shape {depth.shape}")
    if labels.dtype == bool or not np.issubdtype(labels.dtype, np.integer):
        if np.issubdtype(labels.dtype, np.floating) and np.all(labels == np.round(labels)):
            labels = labels.astype(np.int64)
        else:
            raise TypeError(f"labels must hold integer instance ids, got dtype {labels.dtype}")
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"depth has shape {depth.shape} but the intrinsics describe a "
            f"{intrinsics.width}x{intrinsics.height} image, i.e. shape "
            f"{(intrinsics.height, intrinsics.width)}"
        )
    if depth_scale is None:
        depth_scale = 0.001 if np.issubdtype(depth.dtype, np.integer) else 1.0
    if not np.isfinite(depth_scale) or depth_scale <= 0:
        raise ValueError(f"depth_scale must be a positive number, got {depth_scale!r}")
    z = depth.astype(np.float64) * float(depth_scale)
    z[~np.isfinite(z) | (z < 0)] = 0.0
    valid = z > 0
    if valid.any():
        med = float(np.median(z[valid]))
        if med > 50.0:
            warnings.warn(
                f"the median depth is {med:.1f} m after scaling by depth_scale={depth_scale}: "
                "is the depth in millimetres with a depth_scale meant for metres?",
                UserWarning,
                stacklevel=3,
            )
    return z, labels.astype(np.int64, copy=False), intrinsics


def _flying_pixels(z: np.ndarray, mask: np.ndarray, depth_jump: float) -> np.ndarray:
    """Pixels of ``mask`` whose depth departs from the median of their in-mask neighbours.

    The test is ``|z - median(z of in-mask 8-neighbours)| > depth_jump * z``; a
    pixel with no in-mask neighbour is isolated and counts as flying too.
    """
    h, w = z.shape
    zp = np.pad(np.where(mask, z, np.nan), 1, constant_values=np.nan)
    nb = np.stack([zp[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w] for dr, dc in _OFFSETS])
    has_nb = np.isfinite(nb).any(axis=0)
    med = np.full(z.shape, np.nan)
    sel = mask & has_nb
    med[sel] = np.nanmedian(nb[:, sel], axis=0)
    flying = mask & ~has_nb
    flying[sel] = np.abs(z[sel] - med[sel]) > depth_jump * z[sel]
    return flying


def _main_depth_cluster(zvals: np.ndarray, depth_gap: float) -> np.ndarray:
    """Boolean mask of the values in the largest cluster of sorted depths split at gaps."""
    order = np.argsort(zvals, kind="stable")
    zs = zvals[order]
    cuts = np.nonzero(np.diff(zs) > depth_gap)[0] + 1
    if cuts.size == 0:
        return np.ones(zvals.shape, dtype=bool)
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, zs.size]
    k = int(np.argmax(ends - starts))
    keep = np.zeros(zvals.shape, dtype=bool)
    keep[order[starts[k] : ends[k]]] = True
    return keep


def _check_counts(**values) -> None:
    for name, value in values.items():
        if int(value) != value or value < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {value!r}")


def _check_amounts(**values) -> None:
    for name, value in values.items():
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a non-negative number, got {value!r}")


def _clean(zc, m, depth_jump, min_component, depth_gap) -> np.ndarray:
    """Return the instance's pixels without flying pixels, small components and stray depths."""
    keep = m & ~_flying_pixels(zc, m, depth_jump)
    if min_component > 1 and keep.any():
        comp, n_comp = ndimage.label(keep, structure=np.ones((3, 3), dtype=bool))
        sizes = np.bincount(comp.ravel(), minlength=n_comp + 1)
        small = sizes < min_component
        small[0] = False
        keep &= ~small[comp]
    if keep.any():
        in_cluster = _main_depth_cluster(zc[keep], depth_gap)
        idx = np.nonzero(keep)
        keep[idx[0][~in_cluster], idx[1][~in_cluster]] = False
    return keep


def _occluders(zc, lc, m, cand, occlusion_margin) -> np.ndarray:
    """Return the candidate ring pixels of other instances that lie in front of this one.

    ``m`` is the instance's cleaned mask: each candidate is compared with the
    nearest pixel kept, not with a stray pixel of the neighbour's depth that
    the annotation gave to this instance.
    """
    occluding = np.zeros_like(cand)
    if cand.any():
        _, (ir, ic) = ndimage.distance_transform_edt(~m, return_indices=True)
        diff = zc[ir, ic] - zc  # > 0 where the neighbour is closer than the instance
        closer = cand & (diff > occlusion_margin)
        for other in np.unique(lc[cand]):
            shared = cand & (lc == other)
            if np.median(diff[shared]) > occlusion_margin:
                occluding |= shared & closer
    return occluding


def _occlusion(
    m_lab, m, vc, occluding, window, shape, struct, min_boundary_fraction, min_occluder_pixels
) -> tuple[np.ndarray, bool]:
    """Return an instance's boundary pixels (by an occluder or the image edge) and its flag."""
    (r0, r1, c0, c1), (h, w) = window, shape
    r = struct.shape[0] // 2
    n_occ = int(occluding.sum())
    gr = np.arange(r0, r1)[:, None]
    gc = np.arange(c0, c1)[None, :]
    near_edge = (gr < r) | (gr >= h - r) | (gc < r) | (gc >= w - r)
    on_edge = m_lab & ((gr == 0) | (gr == h - 1) | (gc == 0) | (gc == w - 1))
    boundary_px = m_lab & near_edge if on_edge.any() else np.zeros_like(m)
    if n_occ > 0:
        boundary_px |= m_lab & ndimage.binary_dilation(occluding, structure=struct)
    # the share of the mask's outer contour that borders an occluder or the image edge
    # (holes of dropped readings inside the mask are not part of the outline)
    filled = ndimage.binary_fill_holes(m_lab)
    contour = filled & ~ndimage.binary_erosion(filled, structure=_CROSS, border_value=0)
    # no-depth pixels (sensor shadow) next to an occluder do not separate it from the mask
    bridged = occluding | (~vc & ~m_lab & ndimage.binary_dilation(occluding, structure=struct))
    cut = on_edge | ndimage.binary_dilation(bridged, structure=_SQUARE)
    share = float((contour & cut).sum()) / max(int(contour.sum()), 1)
    occluded = share >= min_boundary_fraction and (
        n_occ >= min_occluder_pixels or bool(on_edge.any())
    )
    return boundary_px, bool(occluded)


def extract_objects(
    depth: Any,
    labels: Any,
    intrinsics: Intrinsics | None = None,
    *,
    depth_scale: float | None = None,
    ignore: Iterable[int] = TABLE_IGNORE,
    min_points: int = 50,
    depth_jump: float = 0.02,
    depth_gap: float = 0.03,
    min_component: int = 10,
    boundary_width: int = 2,
    occlusion_margin: float = 0.005,
    min_occluder_pixels: int = 3,
    min_boundary_fraction: float = 0.2,
) -> list[ObjectCloud]:
    """Return one :class:`~skslice.ObjectCloud` per instance of a labelled depth frame.

    Every label id not in ``ignore`` is an object instance. Its pixels with a
    depth reading are cleaned without eating into the object (no mask erosion,
    no statistical outlier removal: both shrink the cloud, and the slicing
    descriptor is metric), then back-projected into the camera frame (metres,
    camera at the origin looking along +z):

    1. *flying pixels*: a pixel is dropped when its depth departs from the
       median depth of its 8-neighbours of the same instance by more than
       ``depth_jump * z`` (2 cm at 1 m by default). Interior pixels of a
       surface, even a steep one, pass; pixels interpolated across a depth edge
       and isolated pixels do not.
    2. *stray pieces*: 8-connected pieces of the remaining mask smaller than
       ``min_component`` pixels are dropped.
    3. *off-cluster points*: the depths are split into clusters wherever the
       sorted depths jump by more than ``depth_gap`` (3 cm); only the largest
       cluster is kept (label bleeding onto a far background goes).

    Occlusion: a pixel of another *object* (a label not in ``ignore``) within
    ``boundary_width`` pixels of the instance's mask occludes it when it is
    closer to the camera, by more than ``occlusion_margin``, than the nearest
    pixel of the instance kept by the cleaning above, and the median of that
    difference over all the pixels of that object along the shared border
    exceeds the margin too (two objects side by side at equal depth,
    touching, do not occlude each other through sensor noise). Ignored labels
    (no depth, background, table) never occlude. ``boundary`` marks the
    instance's points within ``boundary_width`` pixels of an occluding pixel
    or of the image border (when the mask touches it). The instance is
    ``occluded`` when at least ``min_boundary_fraction`` of its outline (the
    contour of its mask with the holes of dropped readings filled) borders an
    occluding pixel (directly, or across pixels without depth: sensor shadow)
    or lies on the image border: an object whose outline is only grazed by a
    neighbour keeps ``occluded=False`` (its few boundary points stay marked).
    The default 0.2 was chosen on synthetic scenes
    (:func:`~skslice.datasets.make_cluttered_scenes`, seeds 0 and 1, 90
    scenes), where it agrees best with "more than 10 % of the object hidden"
    (about 95 % of objects). Comparing with the kept pixels and counting
    the outline without holes make the flag hold on frames through
    :class:`~skslice.SensorModel`, whose eroded silhouettes give an
    instance a rim of its neighbour's depth and whose drop-outs punch holes
    in its mask (objects 10-30 % hidden flagged: 0.00 before, 0.75 after;
    40 scenes, seed 12; see :doc:`/method`).

    Parameters
    ----------
    depth : ndarray of shape (height, width)
        Depth along the optical axis: integers (e.g. uint16 millimetres) or
        floats in metres; 0 or non-finite means no reading.
    labels : ndarray of shape (height, width) of int
        Instance ids.
    intrinsics : Intrinsics, default=None
        The camera; None means OCID's (:meth:`skslice.Intrinsics.ocid`).
    depth_scale : float, default=None
        Metres per depth unit. None: 0.001 for integer depth (millimetres), 1 for
        floating-point depth (metres).
    ignore : iterable of int, default=(0, 1, 2)
        Label ids that are not objects. OCID's table scenes: 0 no depth,
        1 background, 2 table; its floor scenes: ``(0, 1)``.
    min_points : int, default=50
        Instances with fewer cleaned points are skipped with a warning.
    depth_jump : float, default=0.02
        Flying-pixel threshold, as a fraction of the pixel's depth.
    depth_gap : float, default=0.03
        Gap in metres between depth clusters of one instance.
    min_component : int, default=10
        Smallest 8-connected piece of an instance's mask kept, in pixels.
    boundary_width : int, default=2
        Reach of the occlusion test and width of the boundary, in pixels.
    occlusion_margin : float, default=0.005
        How much closer (metres) a neighbouring object must be to occlude.
    min_occluder_pixels : int, default=3
        Occluding pixels needed to flag an instance occluded by other objects.
    min_boundary_fraction : float, default=0.2
        Share of the contour that must be cut (by closer objects or the image
        border) for ``occluded`` to be True; 0 flags any contact.

    Returns
    -------
    clouds : list of ObjectCloud
        In increasing label order, each with ``instance_id``, ``boundary`` and
        ``occluded`` set.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Intrinsics
    >>> from skslice.scene import extract_objects
    >>> K = Intrinsics(fx=100.0, fy=100.0, cx=19.5, cy=14.5, width=40, height=30)
    >>> depth = np.full((30, 40), 1000, dtype=np.uint16)
    >>> labels = np.full((30, 40), 2, dtype=np.uint16)
    >>> labels[5:15, 5:25], depth[5:15, 5:25] = 3, 900      # rear box
    >>> labels[10:20, 10:25], depth[10:20, 10:25] = 4, 800  # front box, hiding half of it
    >>> rear, front = extract_objects(depth, labels, K, min_points=10)
    >>> rear.instance_id, rear.occluded, front.occluded
    (3, True, False)
    """
    z, lab, K = check_frame(depth, labels, intrinsics, depth_scale)
    ignore = {int(i) for i in ignore}
    _check_counts(
        min_points=min_points,
        min_component=min_component,
        boundary_width=boundary_width,
        min_occluder_pixels=min_occluder_pixels,
    )
    _check_amounts(
        depth_jump=depth_jump,
        depth_gap=depth_gap,
        occlusion_margin=occlusion_margin,
        min_boundary_fraction=min_boundary_fraction,
    )
    valid = z > 0
    is_object = ~np.isin(lab, list(ignore)) if ignore else np.ones(lab.shape, dtype=bool)
    r = int(boundary_width)
    frame = _Frame(z, lab, valid, is_object, K, np.ones((2 * r + 1, 2 * r + 1), dtype=bool))
    clouds: list[ObjectCloud] = []
    for iid in np.unique(lab[is_object]):
        cloud = _instance_cloud(
            frame,
            int(iid),
            min_points=min_points,
            depth_jump=depth_jump,
            depth_gap=depth_gap,
            min_component=min_component,
            occlusion_margin=occlusion_margin,
            min_occluder_pixels=min_occluder_pixels,
            min_boundary_fraction=min_boundary_fraction,
        )
        if cloud is not None:
            clouds.append(cloud)
    return clouds


class _Frame(NamedTuple):
    """A checked frame: depth (m), labels, reading mask, object mask, camera, boundary square."""

    z: np.ndarray
    lab: np.ndarray
    valid: np.ndarray
    is_object: np.ndarray
    K: Intrinsics
    struct: np.ndarray


def _skipped(iid: int, n: int, why: str, min_points: int) -> None:
    warnings.warn(
        f"instance {iid}: only {n} {why} (min_points={min_points}); skipped",
        UserWarning,
        stacklevel=4,  # the caller of extract_objects
    )


def _instance_cloud(frame: _Frame, iid: int, *, min_points: int, **opts) -> ObjectCloud | None:
    """Return the cloud of instance ``iid`` of ``frame``, or None (with a warning) if too small."""
    z, lab, valid, is_object, K, struct = frame
    (h, w), pad = z.shape, struct.shape[0] // 2 + 1
    rows, cols = np.nonzero(lab == iid)
    r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, h)
    c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, w)
    zc, lc, vc = z[r0:r1, c0:c1], lab[r0:r1, c0:c1], valid[r0:r1, c0:c1]
    m_lab = lc == iid
    m = m_lab & vc
    if m.sum() < max(min_points, 1):
        _skipped(iid, int(m.sum()), "pixels with depth", min_points)
        return None
    keep = _clean(zc, m, opts["depth_jump"], opts["min_component"], opts["depth_gap"])
    if keep.sum() < max(min_points, 1):
        why = "points left after removing flying pixels and stray points"
        _skipped(iid, int(keep.sum()), why, min_points)
        return None
    near = ndimage.binary_dilation(m_lab, structure=struct) & ~m_lab & vc
    cand = near & is_object[r0:r1, c0:c1] & (lc != iid)
    occluding = _occluders(zc, lc, keep, cand, opts["occlusion_margin"])
    boundary_px, occluded = _occlusion(
        m_lab,
        m,
        vc,
        occluding,
        (r0, r1, c0, c1),
        (h, w),
        struct,
        opts["min_boundary_fraction"],
        opts["min_occluder_pixels"],
    )
    full = np.zeros((h, w), dtype=bool)
    full[r0:r1, c0:c1] = keep
    bfull = np.zeros((h, w), dtype=bool)
    bfull[r0:r1, c0:c1] = boundary_px
    points = backproject(z, full, K)
    return ObjectCloud(points, boundary=bfull[full], occluded=occluded, instance_id=iid)
