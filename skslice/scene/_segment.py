"""Table-top segmentation of a depth image: the table plane, what stands on it, the objects."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse import csgraph
from scipy.spatial import ConvexHull, QhullError
from sklearn.utils import check_random_state

from .._camera import Intrinsics
from .._labels import BACKGROUND_LABEL as BACKGROUND
from .._labels import FIRST_OBJECT_LABEL as FIRST_OBJECT
from .._labels import TABLE_LABEL as TABLE
from ._extract import check_frame
from ._table import TablePlane, plane_from_points

__all__ = ["segment_tabletop"]

_METHODS = ("components", "dbscan")
_INTEGERS = (
    "min_pixels",
    "dbscan_min_points",
    "n_iter",
    "max_points",
    "crease_length",
    "crease_offset",
)
_KINDS = {
    "table_margin": "a non-negative number",
    "crease_quantile": "a number in [0, 1]",
    "crease_strong": "a number >= 1",
}
# right, down, down-right, down-left neighbours: each pixel pair of the 8-neighbourhood once
_PAIRS = [(0, 1), (1, 0), (1, 1), (1, -1)]
_SQUARE = np.ones((3, 3), dtype=bool)
# table pixels this far around the objects (pixels) measure the frame's noise for the crease test
_TABLE_RING = 24


def _hull_inside(points: np.ndarray, hull_pts: np.ndarray, margin: float) -> np.ndarray:
    """Whether 2-D ``points`` lie inside the convex hull of ``hull_pts`` grown by ``margin``."""
    try:
        eq = ConvexHull(hull_pts).equations
    except (QhullError, ValueError):
        return np.zeros(points.shape[0], dtype=bool)
    return np.all(points @ eq[:, :2].T + eq[:, 2] <= margin, axis=1)


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the plane of ``normal``, shape (3, 2)."""
    e1 = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.1:
        e1 = np.cross(normal, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(normal, e1)], axis=1)


def _on_table(
    pts: np.ndarray,
    rc: np.ndarray,
    table_pts: np.ndarray,
    table_rc: np.ndarray,
    plane: TablePlane,
    margin: float,
    n_hull: int = 2000,
) -> np.ndarray:
    """Which of ``pts`` (pixels ``rc``) lie within the table's extent.

    A point does when its foot on the plane lies inside the convex hull of the
    table's points (objects near the table's far edge, seen from above) or when
    its pixel lies inside the convex hull of the table's pixels (objects cut by
    the image border, whose feet may fall outside the part of the table in view).
    """
    step = max(1, table_pts.shape[0] // n_hull)
    basis = _plane_basis(plane.normal)
    inside = _hull_inside(pts @ basis, table_pts[::step] @ basis, margin)
    out = ~inside
    if out.any():
        inside[out] = _hull_inside(
            rc[out].astype(np.float64), table_rc[::step].astype(np.float64), 0.5
        )
    return inside


def _links(rc: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Return the pairs of 8-neighbouring pixels among ``rc`` (rows, columns), each once."""
    h, w = shape
    index = np.full(shape, -1, dtype=np.int64)
    index[rc[:, 0], rc[:, 1]] = np.arange(rc.shape[0])
    src, dst = [], []
    for dr, dc in _PAIRS:
        r2, c2 = rc[:, 0] + dr, rc[:, 1] + dc
        ok = (r2 < h) & (c2 >= 0) & (c2 < w)
        j = np.full(rc.shape[0], -1, dtype=np.int64)
        j[ok] = index[r2[ok], c2[ok]]
        i = np.nonzero(j >= 0)[0]
        src.append(i)
        dst.append(j[i])
    return np.concatenate(src), np.concatenate(dst)


def _components(
    pts: np.ndarray, rc: np.ndarray, shape: tuple[int, int], max_distance: float
) -> np.ndarray:
    """Return connected components of pixels with 8-neighbours within ``max_distance`` in 3-D."""
    src, dst = _links(rc, shape)
    near = np.sum((pts[src] - pts[dst]) ** 2, axis=1) <= max_distance**2
    src, dst = src[near], dst[near]
    n = rc.shape[0]
    graph = sparse.coo_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(n, n))
    _, comp = csgraph.connected_components(graph, directed=False)
    return comp


def _dbscan(pts: np.ndarray, max_distance: float, min_points: int) -> np.ndarray:
    """open3d's DBSCAN of ``pts`` (``eps=max_distance``); noise gets -1."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        return np.asarray(
            cloud.cluster_dbscan(eps=max_distance, min_points=min_points, print_progress=False),
            dtype=np.int64,
        )


def _check_params(**params: Any) -> None:
    for name, value in params.items():
        ok = isinstance(value, (int, float, np.number)) and np.isfinite(value)
        if name in _INTEGERS:
            ok = ok and int(value) == value and value >= 1
        elif name == "table_margin":
            ok = ok and value >= 0
        elif name == "crease_quantile":
            ok = ok and 0 <= value <= 1
        elif name == "crease_strong":
            ok = ok and value >= 1
        else:
            ok = ok and value > 0
        if not ok:
            kind = _KINDS.get(
                name, "a positive integer" if name in _INTEGERS else "a positive number"
            )
            raise ValueError(f"{name} must be {kind}, got {value!r}")


def segment_tabletop(
    depth: Any,
    intrinsics: Intrinsics | None = None,
    *,
    depth_scale: float | None = None,
    plane_threshold: float = 0.01,
    min_height: float = 0.012,
    max_height: float = 0.5,
    table_margin: float = 0.02,
    max_distance: float = 0.01,
    min_pixels: int = 200,
    min_table_pixels: int = 1000,
    crease_depth: float | None = 0.0015,
    crease_length: int = 7,
    crease_offset: int = 2,
    crease_quantile: float = 0.9,
    crease_strong: float = 2.0,
    method: str = "components",
    dbscan_min_points: int = 10,
    n_iter: int = 100,
    max_points: int = 5000,
    random_state: Any = 0,
) -> np.ndarray:
    """Segment the objects standing on a table from a depth image alone.

    The label image follows OCID's convention for table scenes: 0 no depth,
    1 background, 2 table, objects from 3. The steps:

    1. *table plane*: RANSAC over the pixels with depth (every second pixel of
       every second row) finds the dominant plane of the frame, as
       :func:`fit_table_plane` does without a table label. It can be the
       floor around the table, or the top of a large object, so a plane
       parallel to it (within 10 degrees) holding at least a quarter as many
       points is looked for above it and, failing that, below it. Of two such
       planes the upper one is the table when it lies ``max_height`` or more
       above the lower (the floor), the lower one otherwise (the upper one is
       an object's top). The table is the largest connected piece of the plane's
       inliers (within ``plane_threshold``) in the image; table pixels (label
       2) lie between ``plane_threshold`` below and ``min_height`` above the
       plane.
    2. *standing on the table*: pixels between ``min_height`` and
       ``max_height`` above the plane, within the table's extent: their foot
       on the plane lies inside the convex hull of the table's points grown by
       ``table_margin``, or their pixel inside the convex hull of the table's
       pixels (an object cut by the image border). Walls and people beyond the
       table fall outside both; the floor lies below the plane.
    3. *creases*: where two objects touch, the surface folds away from the
       camera (a concave crease, a groove between two boxes standing flush, or
       the far side of a depth jump). For each pixel and each of four
       orientations (rows, columns, both diagonals), the mean depth along a
       line of ``crease_length`` pixels through it is compared with the mean
       of the two parallel lines ``crease_offset`` pixels to either side (all
       means over the pixels of step 2 only); the pixel's *valley depth* is
       the largest excess over the orientations. The threshold is
       ``crease_depth`` or, when the frame is noisier, the
       ``crease_quantile`` of the same measure over the table's pixels within
       24 pixels of the objects (a plane, whose valleys are noise). Pixels above the
       threshold are kept when 8-connected through such pixels to one above
       ``crease_strong`` times it (hysteresis: a weak groove continuing a
       strong one); these, grown by one pixel, are set aside (their
       neighbours' links are cut). Convex edges and curved surfaces bulge
       towards the camera and are never set aside.
    4. *objects*: the remaining pixels split into pieces by connectivity.
       ``method="components"``: two 8-neighbouring pixels belong to one object
       when their points lie within ``max_distance`` of each other in 3-D, so a
       depth jump (one object in front of another) separates them;
       ``method="dbscan"``: open3d's DBSCAN of the points (``eps=max_distance``,
       ``dbscan_min_points``), connectivity in 3-D only. Pieces of fewer than
       ``min_pixels`` pixels are dropped. The crease pixels and the dropped
       pieces then join the objects again: each joins the object nearest to it
       along the surface, the shortest path through 8-neighbours whose points
       lie within ``max_distance`` of each other (so the far side of a depth
       jump, where one object stands in front of another, joins the surface it
       continues, not the object in front). What no object reaches splits
       into connected pieces as above: those of ``min_pixels`` or more become
       objects too (a sliver of an object seen behind another lies all within
       the crease test's reach of the depth jump), the rest stays background.

    Objects get ids 3, 4, ... in raster order of their first pixel (those made of
    pixels no object reached after the others). The result
    is deterministic: the RANSAC sampling is seeded by ``random_state``.

    Parameters
    ----------
    depth : ndarray of shape (height, width)
        Depth along the optical axis: integers (e.g. uint16 millimetres) or
        floats in metres; 0 or non-finite means no reading.
    intrinsics : Intrinsics, default=None
        The camera; None means OCID's (:meth:`skslice.Intrinsics.ocid`).
    depth_scale : float, default=None
        Metres per depth unit. None: 0.001 for integer depth, 1 for float depth.
    plane_threshold : float, default=0.01
        RANSAC inlier distance, and how far below the plane a table pixel may
        lie, metres.
    min_height : float, default=0.012
        Height above the plane, metres, from which a pixel belongs to an object.
        Below it: table (sensor noise, and the lowest millimetres of every
        object, which real annotations such as OCID's leave out too).
    max_height : float, default=0.5
        Pixels higher above the plane are background, metres. Also the least
        height of a table above the floor: of two parallel planes closer than
        this, the lower one is the table.
    table_margin : float, default=0.02
        How far outside the hull of the table's points an object point's foot
        may lie, metres.
    max_distance : float, default=0.01
        Largest 3-D distance between two neighbouring points of one object
        (``method="components"``), or DBSCAN's ``eps`` (``method="dbscan"``),
        metres.
    min_pixels : int, default=200
        Smallest object kept, pixels.
    min_table_pixels : int, default=1000
        Fewer inliers of the dominant plane than this: no table in view, an error.
    crease_depth : float or None, default=0.0015
        How much deeper than the lines beside it a pixel must lie, at least,
        to be a crease between two objects, metres; None: no crease test.
    crease_length : int, default=7
        Length of the lines of the crease test, pixels.
    crease_offset : int, default=2
        Distance of the side lines from the pixel's line, pixels.
    crease_quantile : float, default=0.9
        Quantile of the valley depths of the table's pixels that the crease
        threshold is raised to in noisy frames, in [0, 1].
    crease_strong : float, default=2.0
        A connected run of crease pixels is kept only when one of them lies
        this many times the threshold deep (at least 1).
    method : {"components", "dbscan"}, default="components"
        How the points on the table are split into objects.
    dbscan_min_points : int, default=10
        DBSCAN's ``min_points`` (``method="dbscan"`` only).
    n_iter : int, default=100
        RANSAC iterations.
    max_points : int, default=5000
        Points sampled for the RANSAC fit.
    random_state : int, RandomState or None, default=0
        Seed of the RANSAC sampling.

    Returns
    -------
    labels : ndarray of shape (height, width), uint16
        The label image. A frame without any depth reading gives all zeros.

    Raises
    ------
    ValueError
        When the frame has depth but no plane with ``min_table_pixels``
        inliers (no table in view), or for invalid parameters.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Intrinsics
    >>> from skslice.scene import segment_tabletop
    >>> K = Intrinsics(fx=100.0, fy=100.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> depth = np.full((60, 80), 1000, dtype=np.uint16)  # a table 1 m below the camera
    >>> depth[10:25, 10:30] = 900                        # a box 10 cm high
    >>> depth[30:50, 45:70] = 950                        # a flat one, 5 cm high
    >>> labels = segment_tabletop(depth, K, min_pixels=50)
    >>> sorted(np.unique(labels).tolist())
    [2, 3, 4]
    >>> int((labels == 3).sum()), int((labels == 4).sum())
    (300, 500)
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    _check_params(
        plane_threshold=plane_threshold,
        min_height=min_height,
        max_height=max_height,
        table_margin=table_margin,
        max_distance=max_distance,
        min_pixels=min_pixels,
        min_table_pixels=min_table_pixels,
        dbscan_min_points=dbscan_min_points,
        n_iter=n_iter,
        max_points=max_points,
        crease_length=crease_length,
        crease_offset=crease_offset,
        crease_quantile=crease_quantile,
        crease_strong=crease_strong,
    )
    if crease_depth is not None:
        _check_params(crease_depth=crease_depth)
    if not max_height > min_height:
        raise ValueError(f"max_height ({max_height}) must exceed min_height ({min_height})")
    z, _, K = check_frame(
        depth, np.zeros(np.shape(depth), dtype=np.int64), intrinsics, depth_scale
    )
    labels = np.zeros(z.shape, dtype=np.uint16)
    valid = z > 0
    n_valid = int(valid.sum())
    if n_valid == 0:
        return labels
    labels[valid] = BACKGROUND
    if n_valid < min_table_pixels:
        raise ValueError(
            f"no table in view: the frame has {n_valid} pixels with depth, fewer than "
            f"min_table_pixels={min_table_pixels}"
        )
    ransac = (plane_threshold, n_iter, max_points, random_state)
    plane, height, table = _table(z, valid, K, ransac, max_height, min_table_pixels)
    labels[valid & (height > -plane_threshold) & (height < min_height)] = TABLE
    cand = valid & (height >= min_height) & (height < max_height)
    if cand.any():
        cand = _within_table(z, K, cand, table, plane, table_margin)
    if not cand.any():
        return labels
    crease = None
    if crease_depth is not None:
        crease = (int(crease_length), int(crease_offset), float(crease_depth))
        crease = (crease, crease_quantile, crease_strong)
    split = (method, float(max_distance), int(min_pixels), int(dbscan_min_points))
    _label_objects(labels, z, K, cand, table, crease, split)
    return labels


def _label_objects(labels, z, K, cand, table, crease, split) -> None:
    """Label the objects among the candidate pixels ``cand``, in place.

    Crease pixels (``crease``: the line test's length, offset and depth, its quantile and its
    strong factor; None: no crease test) are left out, the rest split into connected pieces
    (``split``: the method, ``max_distance``, ``min_pixels`` and DBSCAN's ``min_points``),
    and the crease pixels and pieces under ``min_pixels`` grow back into the objects.
    """
    method, max_distance, min_pixels, dbscan_min_points = split
    core = cand
    if crease is not None:
        line, quantile, strong = crease
        core = cand & ~_crease_mask(z, cand, table, line, quantile, strong, min_pixels)
    rc = np.argwhere(core)
    pts = _points(z, core, K)
    if method == "components":
        comp = _components(pts, rc, z.shape, max_distance)
    else:
        comp = _dbscan(pts, max_distance, dbscan_min_points)
    obj = _number_objects(comp, min_pixels)
    sel = obj >= 0
    labels[rc[sel, 0], rc[sel, 1]] = obj[sel].astype(np.uint16)
    rest = cand & (labels < FIRST_OBJECT)  # crease pixels and pieces under min_pixels
    if rest.any() and sel.any():
        _grow(labels, rest, z, K, max_distance)
    _leftover_objects(labels, cand & (labels < FIRST_OBJECT), z, K, max_distance, min_pixels)


def _leftover_objects(labels, rest, z, K, max_distance: float, min_pixels: int) -> None:
    """Make objects of the pieces of ``rest`` (pixels no object reached) of ``min_pixels`` or more.

    A sliver of an object seen behind another lies all within reach of the crease test
    at the depth jump: set aside, it leaves no piece to grow from. Its connected pieces
    (8-neighbours within ``max_distance`` in 3-D) take the ids after the other objects'.
    """
    if int(rest.sum()) < min_pixels:
        return
    rc = np.argwhere(rest)
    obj = _number_objects(_components(_points(z, rest, K), rc, z.shape, max_distance), min_pixels)
    sel = obj >= 0
    first = int(labels.max()) + 1 - FIRST_OBJECT if (labels >= FIRST_OBJECT).any() else 0
    labels[rc[sel, 0], rc[sel, 1]] = (obj[sel] + first).astype(np.uint16)


def _table(z, valid, K, ransac, max_height: float, min_table_pixels: int) -> tuple:
    """Return the table plane, each pixel's height above it and the table's pixels.

    ``ransac`` is (inlier distance, iterations, points sampled, seed). The plane comes from
    every 2nd pixel of every 2nd row: a quarter of the work, the same plane. The table is the
    plane's inliers in their largest connected piece of the image; fewer than
    ``min_table_pixels`` of them: no table in view, an error.
    """
    threshold = ransac[0]
    sub = np.zeros_like(valid)
    sub[::2, ::2] = valid[::2, ::2]
    plane = _table_plane(_points(z, sub, K), *ransac, max_height=max_height)
    ray = (
        (plane.normal[0] * (np.arange(z.shape[1]) - K.cx) / K.fx)[None, :]
        + (plane.normal[1] * (np.arange(z.shape[0]) - K.cy) / K.fy)[:, None]
        + plane.normal[2]
    )
    height = np.where(valid, z * ray + plane.offset, np.nan)
    table = _main_table(valid & (np.abs(height) < threshold))
    if int(table.sum()) < min_table_pixels:
        raise ValueError(
            f"no table in view: the table plane of the frame has {int(table.sum())} "
            f"connected pixels within {threshold} m, fewer than "
            f"min_table_pixels={min_table_pixels}"
        )
    return plane, height, table


def _within_table(z, K, cand, table, plane, margin: float) -> np.ndarray:
    """Return the pixels of ``cand`` whose points stand within the table's extent."""
    rc = np.argwhere(cand)
    inside = _on_table(
        _points(z, cand, K), rc, _points(z, table, K), np.argwhere(table), plane, margin
    )
    out = cand.copy()
    out[rc[~inside, 0], rc[~inside, 1]] = False
    return out


def _points(z: np.ndarray, mask: np.ndarray, K: Intrinsics) -> np.ndarray:
    """Camera-frame points of the pixels of ``mask``, in raster order."""
    r, c = np.nonzero(mask)
    zv = z[r, c]
    return np.stack([(c - K.cx) * zv / K.fx, (r - K.cy) * zv / K.fy, zv], axis=1)


def _table_plane(
    pts: np.ndarray,
    threshold: float,
    n_iter: int,
    max_points: int,
    random_state: Any,
    *,
    max_height: float,
    min_share: float = 0.25,
) -> TablePlane:
    """Return the table's plane: the dominant plane of ``pts`` or one parallel to it.

    The dominant plane (RANSAC) may be the table, the floor around a table, or the top
    of a large object on the table. A second RANSAC over the points above it (nearer the
    camera) and, when that finds no plane, one over the points below it look for a plane
    parallel to it (within 10 degrees) holding at least ``min_share`` as many points.
    Of two such planes the upper is the table when it lies ``max_height`` or more above
    the lower (no object is that tall: the lower is the floor); otherwise the lower is
    (the upper is an object's top).
    """
    rng = check_random_state(random_state)
    plane = plane_from_points(
        pts, threshold=threshold, n_iter=n_iter, max_points=max_points, random_state=rng
    )
    dist = plane.distance(pts)
    n_plane = int((np.abs(dist) < threshold).sum())
    for side in (1.0, -1.0):
        off = pts[side * dist > 2 * threshold]
        if off.shape[0] < max(min_share * n_plane, 3):
            continue
        other = plane_from_points(
            off, threshold=threshold, n_iter=n_iter, max_points=max_points, random_state=rng
        )
        inliers = np.abs(other.distance(off)) < threshold
        parallel = float(other.normal @ plane.normal) > np.cos(np.radians(10.0))
        if not (parallel and int(inliers.sum()) >= min_share * n_plane):
            continue
        gap = abs(float(np.median(plane.distance(off[inliers]))))
        # above: the table over the floor, or an object's top; below: the reverse
        return other if (gap >= max_height) == (side > 0) else plane
    return plane


def _main_table(near: np.ndarray) -> np.ndarray:
    """Return the pixels of ``near`` (plane inliers) in its largest 8-connected image piece."""
    comp, n = ndimage.label(near, structure=np.ones((3, 3), dtype=bool))
    if n <= 1:
        return near
    return comp == int(np.argmax(np.bincount(comp.ravel())[1:])) + 1


def _crease_mask(
    z: np.ndarray,
    cand: np.ndarray,
    table: np.ndarray,
    crease: tuple[int, int, float],
    quantile: float,
    strong: float,
    min_pixels: int,
) -> np.ndarray:
    """Return the crease pixels of ``cand``.

    ``crease`` is (line length, side-line offset, least threshold). The test runs
    in boxes around the pieces of ``cand`` (8-connected in the image) of at least
    ``min_pixels``, the only ones that can hold an object; the threshold rises to
    the ``quantile`` of the valley depths of the ``table`` pixels in the boxes when
    that is larger. Runs of crease pixels without one ``strong`` times the
    threshold deep are dropped; the rest is grown by one pixel.
    """
    length, offset, depth = crease
    boxes = _piece_boxes(cand, min_pixels, length // 2 + offset + 1 + _TABLE_RING)
    noise = [_valleys(z[b], table[b], length, offset)[table[b]] for b in boxes]
    noise = np.concatenate(noise) if noise else np.zeros(0)
    noise = noise[np.isfinite(noise)]
    threshold = depth
    if noise.size >= 100:
        threshold = max(threshold, float(np.quantile(noise, quantile)))
    out = np.zeros_like(cand)
    for box in boxes:
        mb = cand[box]
        v = _valleys(z[box], mb, length, offset)
        with np.errstate(invalid="ignore"):
            weak = mb & (v > threshold)
            deep = weak & (v > strong * threshold)
        runs, n = ndimage.label(weak, structure=_SQUARE)
        keep = np.zeros(n + 1, dtype=bool)
        keep[runs[deep]] = True
        keep[0] = False
        out[box] |= mb & ndimage.binary_dilation(keep[runs], structure=_SQUARE)
    return out


def _piece_boxes(mask: np.ndarray, min_pixels: int, pad: int) -> list[tuple[slice, slice]]:
    """Return the boxes around the 8-connected pieces of ``mask`` of ``min_pixels`` or more.

    Each bounding box is grown by ``pad`` pixels; overlapping boxes are merged into one.
    """
    h, w = mask.shape
    pieces, _ = ndimage.label(mask, structure=_SQUARE)
    sizes = np.bincount(pieces.ravel())
    boxes = [
        [max(r.start - pad, 0), min(r.stop + pad, h), max(c.start - pad, 0), min(c.stop + pad, w)]
        for k, (r, c) in enumerate(ndimage.find_objects(pieces), start=1)
        if sizes[k] >= min_pixels
    ]
    merged = True
    while merged:
        merged = False
        for i, j in itertools.combinations(range(len(boxes)), 2):
            a, b = boxes[i], boxes[j]
            if a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]:
                boxes[i] = [min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])]
                del boxes[j]
                merged = True
                break
    return [(slice(r0, r1), slice(c0, c1)) for r0, r1, c0, c1 in boxes]


def _valleys(z: np.ndarray, mask: np.ndarray, length: int, offset: int) -> np.ndarray:
    """Return how far each pixel's line lies behind the two lines beside it, metres.

    For each orientation (rows, columns, both diagonals) the mean depth over the
    ``mask`` pixels of a line of ``length`` pixels through the pixel, less the mean
    of the two parallel lines ``offset`` pixels to either side; a line needs half
    its pixels in ``mask``. The largest over the orientations; NaN where none has
    all three lines.
    """
    half = length // 2
    pad = half + offset
    zm = np.pad(np.where(mask, z, 0.0).astype(np.float32), pad)
    m = np.pad(mask.astype(np.float32), pad)
    h, w = z.shape
    big = (h + 2 * offset, w + 2 * offset)
    best = np.full(z.shape, -np.inf, dtype=np.float32)
    total, count = np.empty(big, dtype=np.float32), np.empty(big, dtype=np.float32)
    for (ar, ac), (dr, dc) in _ORIENTATIONS:
        # sums along the line: pixels k * (ar, ac) for k in -half..half
        total[:], count[:] = 0.0, 0.0
        for k in range(-half, length - half):
            r, c = half + k * ar, half + k * ac
            total += zm[r : r + big[0], c : c + big[1]]
            count += m[r : r + big[0], c : c + big[1]]
        mean = np.divide(
            total, count, out=np.full(big, np.nan, np.float32), where=count >= 0.5 * length
        )
        o = offset
        side = mean[o + o * dr : o + o * dr + h, o + o * dc : o + o * dc + w]
        side = side + mean[o - o * dr : o - o * dr + h, o - o * dc : o - o * dc + w]
        np.fmax(best, mean[o : o + h, o : o + w] - 0.5 * side, out=best)
    best[np.isneginf(best)] = np.nan
    return best


# each orientation: the step along the line, and the step across it
_ORIENTATIONS = [((0, 1), (1, 0)), ((1, 0), (0, 1)), ((1, 1), (1, -1)), ((1, -1), (1, 1))]


def _number_objects(comp: np.ndarray, min_pixels: int) -> np.ndarray:
    """Return object ids from 3 for the pieces of at least ``min_pixels``, -1 for the rest.

    Ids follow the order of each piece's first pixel (``comp`` is in raster order, -1 = noise).
    """
    keep = comp >= 0
    obj = np.full(comp.shape, -1, dtype=np.int64)
    if not keep.any():
        return obj
    sizes = np.bincount(comp[keep])
    big = np.nonzero(sizes >= min_pixels)[0]
    first = np.full(sizes.size, np.iinfo(np.int64).max)
    np.minimum.at(first, comp[keep], np.nonzero(keep)[0])
    order = big[np.argsort(first[big], kind="stable")]
    lut = np.full(sizes.size, -1, dtype=np.int64)
    lut[order] = np.arange(FIRST_OBJECT, FIRST_OBJECT + order.size)
    obj[keep] = lut[comp[keep]]
    return obj


def _grow(
    labels: np.ndarray,
    mask: np.ndarray,
    z: np.ndarray,
    K: Intrinsics,
    max_distance: float,
) -> None:
    """Give each pixel of ``mask`` the label of the object nearest to it along the surface.

    The pixels of ``mask`` and the object pixels next to them are the nodes of a graph
    whose edges link 8-neighbours with points within ``max_distance`` of each other, by
    their 3-D distance (two object pixels are never linked). Each pixel of ``mask`` takes
    the label of the object pixel with the shortest path to it (Dijkstra), so the far side
    of a depth jump joins the surface it continues, not the object in front; pixels no
    object reaches keep their label.
    """
    seeds = ndimage.binary_dilation(mask, structure=_SQUARE) & ~mask & (labels >= FIRST_OBJECT)
    nodes = mask | seeds
    rc = np.argwhere(nodes)
    start = np.nonzero(seeds[rc[:, 0], rc[:, 1]])[0]
    if start.size == 0:
        return
    pts = _points(z, nodes, K)
    src, dst = _links(rc, labels.shape)
    is_rest = mask[rc[:, 0], rc[:, 1]]
    dist = np.sqrt(np.sum((pts[src] - pts[dst]) ** 2, axis=1))
    keep = (is_rest[src] | is_rest[dst]) & (dist <= max_distance)
    n = rc.shape[0]
    # a tiny floor on the weights: coincident points stay linked
    graph = sparse.csr_matrix((dist[keep] + 1e-12, (src[keep], dst[keep])), shape=(n, n))
    length, _, source = csgraph.dijkstra(
        graph, directed=False, indices=start, min_only=True, return_predecessors=True
    )
    grown = is_rest & np.isfinite(length) & (source >= 0)
    labels[rc[grown, 0], rc[grown, 1]] = labels[rc[source[grown], 0], rc[source[grown], 1]]
