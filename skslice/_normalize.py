"""View normalisation: each view into the frame of its bounding box."""

from __future__ import annotations

import functools
from numbers import Integral, Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from . import _kernels
from ._base import RecordTransformer
from ._cloud import ObjectCloud, as_object_cloud, check_batch
from ._parallel import chunked_map

__all__ = ["ViewNormalizer", "normalize_cloud", "normalize_clouds"]

#: Clouds are normalised in groups of about this many points, so that the
#: temporaries of a group stay in the processor's cache.
GROUP_POINTS = 1 << 15

#: With the compiled kernels (which pass over one cloud at a time) groups are
#: this many times larger, to spread the per-group work over more clouds.
COMPILED_GROUPS = 16


def _mat3(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Multiply (``A @ B``) stacks of 3x3 matrices element by element (same bits anywhere)."""
    return (
        A[:, :, 0, None] * B[:, None, 0, :]
        + A[:, :, 1, None] * B[:, None, 1, :]
        + (A[:, :, 2, None] * B[:, None, 2, :])
    )


def _matvec3(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Multiply (``A @ v``) a stack of 3x3 matrices and of 3-vectors, element by element."""
    return A[:, :, 0] * v[:, 0, None] + A[:, :, 1] * v[:, 1, None] + A[:, :, 2] * v[:, 2, None]


class _Segments:
    """The points of a group of clouds in one (3, N) array, cloud after cloud.

    Per-cloud sums are *exact*: each value is first rounded to a grid
    ``2**-g`` of its cloud, with ``g`` chosen from the cloud's point count and
    a bound on the values so that every partial sum is an integer multiple of
    the grid below 2**53. A sum then does not depend on the order of the
    points, which makes the normalised frame a function of the point set.
    """

    def __init__(self, sizes: np.ndarray):
        self.sizes = sizes
        self.starts = np.zeros(sizes.size, dtype=np.int64)
        np.cumsum(sizes[:-1], out=self.starts[1:])
        # bits of an exact sum of n values: n * 2**bits <= 2**52
        self.bits = 52 - np.ceil(np.log2(sizes + 1.0)).astype(np.int64)
        self.tmp = np.empty(int(sizes.sum()))

    def spread(self, per_cloud: np.ndarray) -> np.ndarray:
        """Return a per-cloud value repeated for each point of the cloud."""
        return np.repeat(per_cloud, self.sizes)

    def grid(self, bound_exp: np.ndarray) -> np.ndarray:
        """Per cloud, the exponent ``g`` of the summation grid of values up to ``2**bound_exp``."""
        return self.bits - bound_exp

    def rounded_sums(self, scaled: np.ndarray) -> np.ndarray:
        """Per-cloud sums of ``rint(scaled)`` (in place): exact for values scaled to a grid."""
        np.rint(scaled, out=scaled)
        return np.add.reduceat(scaled, self.starts)

    def min(self, values: np.ndarray) -> np.ndarray:
        return np.minimum.reduceat(values, self.starts, axis=-1)

    def max(self, values: np.ndarray) -> np.ndarray:
        return np.maximum.reduceat(values, self.starts, axis=-1)

    def combine(self, coef: np.ndarray, rows: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``sum_k coef[:, k] * rows[k]`` per point, for per-cloud coefficients (m, 3)."""
        t = self.tmp
        np.multiply(self.spread(coef[:, 0]), rows[0], out=out)
        for k in (1, 2):
            np.multiply(self.spread(coef[:, k]), rows[k], out=t)
            out += t
        return out


def _magnitude_exp(values: np.ndarray) -> np.ndarray:
    """Return the smallest integers ``e`` with ``values <= 2**e`` (0 for zero)."""
    return np.frexp(values)[1].astype(np.int64)


def _means(P: np.ndarray, seg: _Segments) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-cloud means (m, 3) by exact sums, and the per-cloud minima and maxima (3, m)."""
    lo, hi = seg.min(P), seg.max(P)
    grid = seg.grid(_magnitude_exp(np.maximum(hi, -lo).max(axis=0)))
    scale = seg.spread(np.ldexp(1.0, grid))
    mean = np.empty((seg.sizes.size, 3))
    for k in range(3):
        np.multiply(P[k], scale, out=seg.tmp)
        mean[:, k] = np.ldexp(seg.rounded_sums(seg.tmp), -grid) / seg.sizes
    return mean, lo, hi


def _covariances(c: np.ndarray, radius_exp: np.ndarray, seg: _Segments, work: np.ndarray):
    """Covariance matrices (m, 3, 3) of centred points ``c`` with ``|c| <= 2**radius_exp``."""
    # c scaled by 2**h, h = floor(g / 2): the products fall on the grid 2**-g or coarser
    half = seg.grid(2 * radius_exp) // 2
    np.multiply(c, seg.spread(np.ldexp(1.0, half)), out=work)
    cov = np.empty((seg.sizes.size, 3, 3))
    for i in range(3):
        for j in range(i, 3):
            np.multiply(work[i], work[j], out=seg.tmp)
            cov[:, i, j] = cov[:, j, i] = (
                np.ldexp(seg.rounded_sums(seg.tmp), -2 * half) / seg.sizes
            )
    return cov


def _third_moments(x: np.ndarray, radius_exp: np.ndarray, seg: _Segments) -> np.ndarray:
    """Per-cloud sums of ``x**3`` by exact sums, for ``|x| <= 2**(radius_exp + 1)``."""
    grid = seg.grid(3 * (radius_exp + 1))
    t = seg.tmp
    np.multiply(x, x, out=t)
    t *= x
    t *= seg.spread(np.ldexp(1.0, grid))
    return np.ldexp(seg.rounded_sums(t), -grid)


def _minimal_axes(points: np.ndarray, centred: np.ndarray, pca: np.ndarray, cov: np.ndarray):
    """Axes of open3d's minimal oriented box, ordered by the variance along them.

    ``points`` is (n, 3), ``centred`` the same points centred, (3, n); ``pca``
    the principal axes (rows) and ``cov`` the covariance matrix. The principal
    axes are returned for flat or tiny clouds, where qhull fails.
    """
    import open3d as o3d

    spread = np.ptp(centred, axis=1)
    scale = float(np.max(spread)) if spread.size else 0.0
    thickness = np.ptp(pca[2] @ centred)
    if points.shape[0] < 4 or scale == 0.0 or thickness <= 1e-9 * scale:
        return pca
    try:
        box = o3d.geometry.OrientedBoundingBox.create_from_points_minimal(
            o3d.utility.Vector3dVector(np.array(points))  # open3d needs a writeable array
        )
    except RuntimeError:
        return pca
    # open3d's rotation is orthonormal only to about 1e-8: make it exact (polar factor)
    u, _, vt = np.linalg.svd(np.asarray(box.R).T)
    axes = u @ vt
    var = np.einsum("ij,jk,ik->i", axes, cov, axes)
    return axes[np.argsort(-var, kind="stable")]


def _rot_y(alpha_deg: float) -> np.ndarray:
    """Rotation about y with z' = x sin(alpha) + z cos(alpha)."""
    a = np.deg2rad(alpha_deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _occluded_end_flips(clouds: list, x: np.ndarray, seg: _Segments, occlusion_end: float):
    """Per cloud, whether its occluded end lies at -x (more boundary points there)."""
    occ, b = _boundaries(clouds, seg)
    if not occ.any():
        return occ
    lo, hi = seg.min(x), seg.max(x)
    band = occlusion_end * (hi - lo)
    at_start = np.add.reduceat(b & (x <= seg.spread(lo + band)), seg.starts)
    at_end = np.add.reduceat(b & (x >= seg.spread(hi - band)), seg.starts)
    return occ & (at_start > at_end)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (m, 3) arrays."""
    return np.stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ],
        axis=1,
    )


def _box_axes(clouds, centred, seg, mean, cov, bounding_box: str, scale: float):
    """Return the box axes (m, 3, 3) as rows (z away from the camera, y = z x x) and the camera.

    ``centred(i)`` gives the centred points of cloud ``i`` as a (3, n) array.
    """
    axes = np.linalg.eigh(cov)[1][:, :, ::-1].transpose(0, 2, 1).copy()  # largest first
    if bounding_box == "minimal":
        for i, c in enumerate(clouds):
            pts = c.points * scale if scale != 1.0 else c.points
            axes[i] = _minimal_axes(pts, centred(i), axes[i], cov[i])

    # Deterministic signs. z: the camera on the negative side (the authors'
    # "camera at the bottom"); x: positive third moment, or towards the
    # occluded end; y completes a right-handed frame (a proper rotation).
    cam_c = np.stack([c.camera for c in clouds]) * scale - mean
    axes[(cam_c * axes[:, 2]).sum(axis=1) > 0, 2] *= -1.0
    # y = z x x flips with x, exactly: project on all three axes at once, then
    # negate the x and y rows of the clouds whose x turns out to point backwards
    axes[:, 1] = _cross(axes[:, 2], axes[:, 0])
    return axes, cam_c


def _frames(
    clouds: list,
    P: np.ndarray,
    seg: _Segments,
    bounding_box: str,
    scale: float,
    occlusion_end: float,
    proj: np.ndarray,
):
    """Return each cloud's box frame: axes (m, 3, 3) as rows, means (m, 3), ``proj`` coordinates.

    ``P`` holds the (scaled) points and is centred in place.
    """
    mean, lo, hi = _means(P, seg)
    for k in range(3):
        P[k] -= seg.spread(mean[:, k])
    # |P - mean| <= max(hi - mean, mean - lo), with a margin for rounding
    radius = np.maximum(hi - mean.T, mean.T - lo).max(axis=0) * (1.0 + 2.0**-40)
    radius_exp = _magnitude_exp(radius)
    cov = _covariances(P, radius_exp, seg, proj)

    def centred(i):
        return P[:, seg.starts[i] : seg.starts[i] + seg.sizes[i]]

    axes, cam_c = _box_axes(clouds, centred, seg, mean, cov, bounding_box, scale)
    _project(axes, P, seg, proj)
    x = proj[0]
    flip_x = _third_moments(x, radius_exp, seg) < 0
    if flip_x.any():
        np.multiply(x, seg.spread(np.where(flip_x, -1.0, 1.0)), out=x)  # exact negation
    towards_end = _occluded_end_flips(clouds, x, seg, occlusion_end)
    if towards_end.any():
        np.multiply(x, seg.spread(np.where(towards_end, -1.0, 1.0)), out=x)
    flip = flip_x ^ towards_end
    axes[flip, :2] *= -1.0
    if flip.any():
        proj[1] *= seg.spread(np.where(flip, -1.0, 1.0))
    return axes, mean, cam_c


#: The six distinct entries of a symmetric 3x3 matrix, in the kernels' order.
PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _boundaries(clouds: list, seg: _Segments) -> tuple[np.ndarray, np.ndarray]:
    """Return which clouds are occluded with boundary points, and their boundary masks joined."""
    occ = np.array(
        [c.boundary is not None and bool(c.occluded) and bool(c.boundary.any()) for c in clouds]
    )
    if not occ.any():
        return occ, np.zeros(0, dtype=bool)
    b = np.concatenate(
        [c.boundary if o else np.zeros(c.n_points, dtype=bool) for c, o in zip(clouds, occ)]
    )
    return occ, b


def _frames_compiled(
    clouds: list,
    P: np.ndarray,
    seg: _Segments,
    alpha: float,
    bounding_box: str,
    scale: float,
    end: float,
):
    """Compute :func:`_frames` and the rest of the map with the point passes compiled.

    Two compiled passes over the clouds, one cloud at a time (its points stay
    in the cache): the moments, then, after the batched ``eigh``, the box
    coordinates, the sign rules and the finished points, written over ``P``
    (N, 3). Returns the axes, means, camera offsets and the extremes and
    shift of the box coordinates: the values of :func:`_frames` and
    :func:`_normalize_group`, bit for bit.
    """
    starts, sizes = seg.starts, seg.sizes
    lo, hi, mean, radius_exp, half, sums = _kernels.moments(P, starts, sizes, seg.bits)
    cov = np.empty((sizes.size, 3, 3))
    for col, (i, j) in enumerate(PAIRS):
        cov[:, i, j] = cov[:, j, i] = np.ldexp(sums[:, col], -2 * half) / sizes

    def centred(i):
        return np.ascontiguousarray((P[starts[i] : starts[i] + sizes[i]] - mean[i]).T)

    axes, cam_c = _box_axes(clouds, centred, seg, mean, cov, bounding_box, scale)
    grid3 = seg.grid(3 * (radius_exp + 1))
    mode = _kernels.projection_mode() if _pointwise_products() else _kernels.PLAIN
    occ, boundary = _boundaries(clouds, seg)
    mirror, rot = _mirror_signs(clouds), _rot_y(alpha)
    box = _kernels.box_points(
        P,
        starts,
        sizes,
        mean,
        axes,
        grid3,
        mode,
        occ,
        boundary,
        end,
        mirror[:, 0].copy(),
        mirror[:, 1].copy(),
        rot,
    )
    lo, hi, shift, _, flip = box
    axes[flip, :2] *= -1.0
    return axes, mean, cam_c, lo, hi, shift, mirror, rot


#: Columns per matrix product of the projection (one BLAS thread: 3 * 3 * 16384
#: multiplications are below OpenBLAS's threading threshold).
PRODUCT_COLUMNS = 1 << 14


@functools.cache
def _pointwise_products() -> bool:
    """Whether ``A @ P`` (3x3 times 3xn) rounds every column the same wherever it sits.

    True of the usual BLAS kernels (each column is one dot product of length
    3): checked once on random data for columns permuted, shifted in memory,
    taken alone and in short runs. When it holds, the projection is one
    matrix product per cloud; otherwise it is written out element by element.
    """
    rng = np.random.default_rng(0)
    A, P = rng.normal(size=(3, 3)), rng.normal(size=(3, 1031))
    full = A @ P
    perm = rng.permutation(P.shape[1])
    wide = np.zeros((3, P.shape[1] + 3))
    wide[:, 3:] = P
    out = np.empty_like(wide)
    np.matmul(A, wide[:, 3:], out=out[:, 3:])
    same = np.array_equal(A @ P[:, perm], full[:, perm]) and np.array_equal(out[:, 3:], full)
    for n in (1, 2, 3, 5, 8, 13, 100):
        same = same and np.array_equal(A @ P[:, 7 : 7 + n], full[:, 7 : 7 + n])
    return bool(same)


def _project(axes: np.ndarray, c: np.ndarray, seg: _Segments, out: np.ndarray) -> None:
    """``out = axes[i] @ c`` on the columns of each cloud ``i``: the box-frame coordinates."""
    if not _pointwise_products():
        for k in range(3):
            seg.combine(axes[:, k], c, out[k])
        return
    for i, (start, n) in enumerate(zip(seg.starts.tolist(), seg.sizes.tolist())):
        for a in range(start, start + n, PRODUCT_COLUMNS):
            b = min(start + n, a + PRODUCT_COLUMNS)
            np.matmul(axes[i], c[:, a:b], out=out[:, a:b])


def _viewed_faces(extent: np.ndarray, cam_box: np.ndarray) -> np.ndarray:
    """Return the face of each box (extents (m, 3)) seen by a camera at ``cam_box`` (centre 0)."""
    big = extent.max(axis=1, keepdims=True)
    half = np.maximum(extent / 2, 1e-12 * big)
    # a single (repeated) point has no box: the camera's direction decides
    ratio = np.where(big > 0, np.abs(cam_box) / np.where(half > 0, half, 1.0), np.abs(cam_box))
    return np.argmax(ratio, axis=1)


def _compiled() -> bool:
    """Return whether the compiled kernels reproduce this numpy path here (see _kernels)."""
    if not _kernels.enabled():
        return False
    return not _pointwise_products() or _kernels.projection_mode() is not None


def _mirror_signs(clouds: list) -> np.ndarray:
    """Return the signs (m, 3) of each cloud's mirror augmentation (x and/or y negated)."""
    mirror = np.fromiter((c.mirror for c in clouds), dtype=np.int64, count=len(clouds))
    flip = np.ones((len(clouds), 3))
    flip[mirror & 1 == 1, 0] = -1.0
    flip[mirror & 2 == 2, 1] = -1.0
    return flip


def _normalize_group(
    clouds: list,
    alpha: float,
    bounding_box: str,
    scale: float,
    occlusion_end: float,
    extent_quantile: float = 0.0,
) -> list[ObjectCloud]:
    """Normalise clouds together: every step over all their points at once."""
    m = len(clouds)
    seg = _Segments(np.fromiter((c.n_points for c in clouds), dtype=np.int64, count=m))
    if _kernels.enabled() and (
        _kernels.projection_mode() is not None or not _pointwise_products()
    ):
        return _normalize_group_compiled(
            clouds, seg, alpha, bounding_box, scale, occlusion_end, extent_quantile
        )
    P = np.concatenate([c.points.T for c in clouds], axis=1)  # (3, N): contiguous rows
    if scale != 1.0:
        P *= scale
    proj = np.empty_like(P)
    axes, mean, cam_c = _frames(clouds, P, seg, bounding_box, scale, occlusion_end, proj)
    lo, hi = seg.min(proj), seg.max(proj)  # (3, m)

    # The rest of the map in one step: mirror (x and/or y negated), the turn by
    # alpha about y, then the shift that puts the minimum at 0. In the box frame
    # q = R proj - shift, so the whole map is p -> A p + t with A = R axes scale.
    flip = _mirror_signs(clouds)
    for k in (0, 1):
        if (flip[:, k] < 0).any():
            proj[k] *= seg.spread(flip[:, k])  # exact negation
    rot = _rot_y(alpha)
    q, t = P, seg.tmp  # the centred points are no longer needed
    np.multiply(proj[0], rot[0, 0], out=q[0])
    np.multiply(proj[2], rot[0, 2], out=t)
    q[0] += t
    q[1] = proj[1]
    np.multiply(proj[0], rot[2, 0], out=q[2])
    np.multiply(proj[2], rot[2, 2], out=t)
    q[2] += t
    shift = seg.min(q)  # (3, m)
    for k in range(3):
        q[k] -= seg.spread(shift[k])
    np.maximum(q, 0.0, out=q)  # no -0.0 or rounding below zero
    q.setflags(write=False)
    frame = (axes, mean, cam_c, lo, hi, shift, flip, rot, scale)
    return _records(clouds, seg, q.T, frame, extent_quantile)


def _normalize_group_compiled(
    clouds: list,
    seg: _Segments,
    alpha: float,
    bounding_box: str,
    scale: float,
    end: float,
    extent_quantile: float = 0.0,
) -> list[ObjectCloud]:
    """Run :func:`_normalize_group` with the point passes compiled: the same records, bitwise."""
    P = np.concatenate([c.points for c in clouds])  # (N, 3)
    if scale != 1.0:
        P *= scale
    frame = _frames_compiled(clouds, P, seg, alpha, bounding_box, scale, end)
    axes, mean, cam_c, lo, hi, shift, flip, rot = frame
    q = P  # the finished points, written over the scaled ones
    q.setflags(write=False)
    frame = (axes, mean, cam_c, lo, hi, shift, flip, rot, scale)
    return _records(clouds, seg, q, frame, extent_quantile)


def _quantile_extents(points: np.ndarray, seg: _Segments, rot: np.ndarray, q: float):
    """Return per cloud the range between the ``q`` and ``1 - q`` quantiles along each box axis.

    The finished points (N, 3) are the box-frame coordinates, signs flipped,
    turned by ``rot`` and shifted; no range sees the signs or the shift, so the
    coordinates along the box axes are ``rot``'s transpose times the points,
    written out element by element (the same bits whatever the batch).
    """
    c, s = rot[0, 0], rot[2, 0]
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    box = np.column_stack([x * c + z * s, y, z * c - x * s])
    out = np.empty((seg.sizes.size, 3))
    for i, (a, n) in enumerate(zip(seg.starts.tolist(), seg.sizes.tolist())):
        lo, hi = np.quantile(box[a : a + n], [q, 1.0 - q], axis=0)
        out[i] = hi - lo
    return out


def _records(
    clouds: list, seg: _Segments, points: np.ndarray, frame: tuple, extent_quantile: float = 0.0
) -> list:
    """Make the normalised records: the group's points (N, 3), the map, the camera, the box.

    ``extent_quantile`` > 0: ``box_extent`` is the range between that quantile
    and its complement along each box axis (the face seen is the whole box's).
    """
    axes, mean, cam_c, lo, hi, shift, flip, rot, scale = frame
    extent = (hi - lo).T
    viewed_face = _viewed_faces(extent, _matvec3(axes, cam_c) - ((lo + hi) / 2).T)
    if extent_quantile > 0:
        extent = _quantile_extents(points, seg, rot, extent_quantile)
    R = rot[None] * flip[:, None, :]  # R_y(alpha) @ diag(flip): x, z mix only
    A = _mat3(R, axes) * scale
    tvec = -_matvec3(R, _matvec3(axes, mean)) - shift.T
    camera = _matvec3(A, np.stack([c.camera for c in clouds])) + tvec
    transform = np.zeros((len(clouds), 4, 4))
    transform[:, :3, :3], transform[:, :3, 3], transform[:, 3, 3] = A, tvec, 1.0
    for arr in (camera, transform, extent):
        arr.setflags(write=False)
    out = []
    for i, c in enumerate(clouds):
        a = seg.starts[i]
        out.append(
            c._evolve(
                points=points[a : a + seg.sizes[i]],  # (n, 3), a view of the group's array
                camera=camera[i],
                transform=transform[i],
                box_extent=extent[i],
                viewed_face=int(viewed_face[i]),
                slices=None,
                diagrams=None,
                turned=None,
            )
        )
    return out


def normalize_clouds(
    clouds: list,
    *,
    alpha: float = 45.0,
    bounding_box: str = "pca",
    scale: float = 1.0,
    occlusion_end: float = 0.2,
    extent_quantile: float = 0.0,
) -> list[ObjectCloud]:
    """Normalise many views at once; see :class:`ViewNormalizer` for the steps.

    The clouds are processed in groups of about :data:`GROUP_POINTS` points;
    a cloud's result does not depend on the group it falls in (per-cloud sums
    are exact, every other step is element by element).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> from skslice._normalize import normalize_clouds
    >>> rng = np.random.default_rng(0)
    >>> clouds = [ObjectCloud(rng.normal(size=(50, 3)) * [0.1, 0.05, 0.01] + [0, 0, 1])
    ...           for _ in range(3)]
    >>> out = normalize_clouds(clouds)
    >>> [float(c.points.min()) for c in out], [c.viewed_face for c in out]
    ([0.0, 0.0, 0.0], [2, 2, 2])
    """
    out: list = []
    group: list = []
    n = 0
    limit = GROUP_POINTS * (COMPILED_GROUPS if _compiled() else 1)
    q = float(extent_quantile)
    for c in clouds:
        if group and n + c.n_points > limit:
            out.extend(_normalize_group(group, alpha, bounding_box, scale, occlusion_end, q))
            group, n = [], 0
        group.append(c)
        n += c.n_points
    if group:
        out.extend(_normalize_group(group, alpha, bounding_box, scale, occlusion_end, q))
    return out


def normalize_cloud(cloud: ObjectCloud, **params) -> ObjectCloud:
    """Normalise one view; see :class:`ViewNormalizer` for the steps.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> from skslice._normalize import normalize_cloud
    >>> rng = np.random.default_rng(0)
    >>> cloud = ObjectCloud(rng.normal(size=(50, 3)) * [0.1, 0.05, 0.01] + [0, 0, 1])
    >>> out = normalize_cloud(cloud)
    >>> bool(out.points.min() == 0.0), out.viewed_face
    (True, 2)
    """
    return normalize_clouds([cloud], **params)[0]


class ViewNormalizer(RecordTransformer):
    """Rotate each view into the frame of its bounding box (view normalisation).

    For each cloud, in order:

    1. multiply coordinates by ``scale`` (2.5 reproduces the authors' code);
    2. rotate into the frame of the view's bounding box — the principal axes
       (``bounding_box="pca"``) or open3d's minimal oriented box
       (``"minimal"``) — with the axes ordered by the variance of the points
       along them, largest first (x), smallest last (z);
    3. fix the axis signs deterministically: z points away from the camera
       (the camera lies on the box's negative-z side); x has a positive third
       moment of the points, or, for an occluded object with boundary points,
       points towards the occluded end (the end holding more boundary points
       within ``occlusion_end`` of the x extent), so that the occluded end
       comes last in the slices; y = z × x;
    4. translate into the first octant; apply the record's ``mirror``
       augmentation (mirror x, y or both, then back into the first octant);
    5. rotate by ``alpha`` degrees about y (``z' = x sin(alpha) + z cos(alpha)``)
       and translate into the first octant again.

    The camera position goes through the same map, the face of the box that the
    camera views is recorded (``viewed_face``, with ``box_extent`` giving the
    face areas), and the whole map is kept in ``transform``.

    Parameters
    ----------
    alpha : float, default=45.0
        Rotation about y, in degrees, before slicing along z.
    bounding_box : {"pca", "minimal"}, default="pca"
        The view box: principal axes, or open3d's minimal oriented bounding box
        (falling back to the principal axes for flat or tiny clouds, where the
        minimal box is undefined).
    scale : float, default=1.0
        Factor applied to all coordinates first.
    occlusion_end : float, default=0.2
        Fraction of the x extent at each end in which occlusion-boundary points
        are counted to decide which end is occluded.
    extent_quantile : float, default=0.02
        The recorded box (``box_extent``, and the face areas the library's
        size check compares) spans, along each box axis, the points between
        this quantile and its complement, not the extreme points: a few
        pixels of a neighbour or of the background labelled as the object (a
        sensor's mask bleeds across depth edges) stretch the extreme range
        of a flat face's thin side several times. 0: the extreme points
        (the box of every point). The frame, the points and ``viewed_face``
        do not depend on it.
    occluded_end : {"both", "last"}, default="both"
        "last": each view in the frame of step 3 only. "both": an occluded
        view (``occluded`` True) also carries, as its ``turned`` record, the
        view turned the other way round: step 3's x and y negated (a half turn
        about z, so the end that came last comes first), then steps 4 and 5 as
        before. The later steps describe both and :class:`ObjectUnityLibrary`
        consults the models for both orientations (and, by default, averages
        their answers; measured in :doc:`/method`, "Occluded objects of
        cluttered scenes"). Views not occluded are unchanged. Only :meth:`transform` adds
        the turned records: :meth:`fit_transform` (a pipeline's training)
        returns the views as with "last", whose mirrorings already hold both
        orientations.
    n_jobs : int, default=None
        Number of joblib workers; clouds are handed over in chunks.

    Notes
    -----
    The result does not depend on the order of the points, nor on the other
    clouds of the batch, to the bit: the clouds are normalised together in
    groups of points, with the per-cloud means, covariances and third moments
    as exact sums of values rounded to a grid fine enough for 39 significant
    bits at 5,000 points (so the statistics are a function of the point set),
    a batched ``eigh`` of the 3x3 covariances, and every other step point by
    point. Up to rounding it does not depend on a translation of the cloud or
    on a rigid rotation of cloud and camera together: the sign rules above
    replace the arbitrary signs of the principal axes. Principal axes of a
    cloud whose spread is equal along two axes (a sphere, a square) are not
    unique, and neither is the normalised frame.

    The passes over the points run as compiled loops (numba) that perform the
    numpy steps' arithmetic value by value, so both give the same bits; the
    numpy code is the reference (``SKSLICE_COMPILED=0`` in the environment,
    or numba missing, runs it).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud, ViewNormalizer
    >>> rng = np.random.default_rng(0)
    >>> pts = rng.uniform(size=(200, 3)) * [0.2, 0.1, 0.02] + [0.0, 0.0, 1.0]
    >>> out = ViewNormalizer().fit_transform([ObjectCloud(pts)])
    >>> out[0].box_extent.round(2)  # the central 96 % of the points along each axis
    array([0.19, 0.09, 0.02])
    >>> ViewNormalizer(extent_quantile=0).fit_transform([ObjectCloud(pts)])[0].box_extent.round(2)
    array([0.2 , 0.1 , 0.02])
    >>> float(out[0].points.min())
    0.0
    """

    _parameter_constraints: dict = {
        "alpha": [Interval(Real, -360, 360, closed="both")],
        "bounding_box": [StrOptions({"pca", "minimal"})],
        "scale": [Interval(Real, 0, None, closed="neither")],
        "occlusion_end": [Interval(Real, 0, 0.5, closed="right")],
        "extent_quantile": [Interval(Real, 0, 0.5, closed="left")],
        "occluded_end": [StrOptions({"last", "both"})],
        "n_jobs": [None, Integral],
    }

    def __init__(
        self,
        alpha: float = 45.0,
        bounding_box: str = "pca",
        scale: float = 1.0,
        occlusion_end: float = 0.2,
        extent_quantile: float = 0.02,
        occluded_end: str = "both",
        n_jobs: int | None = None,
    ):
        self.alpha = alpha
        self.bounding_box = bounding_box
        self.scale = scale
        self.occlusion_end = occlusion_end
        self.extent_quantile = extent_quantile
        self.occluded_end = occluded_end
        self.n_jobs = n_jobs

    def __setstate__(self, state):
        if "extent_quantile" not in state:
            # written before ``extent_quantile`` existed: measure the box as then
            state = {**state, "extent_quantile": 0.0}
        super().__setstate__(state)

    def transform(self, X) -> list[ObjectCloud]:
        """Normalise each view.

        Parameters
        ----------
        X : list of ObjectCloud or of array-like of shape (n_points, 3)
            The views; plain arrays are taken as points in the camera frame.

        Returns
        -------
        clouds : list of ObjectCloud
            The normalised views, in input order.
        """
        return self._normalize(X, turned=None)

    def fit_transform(self, X, y=None, **fit_params) -> list[ObjectCloud]:
        """Normalise each view, without the turned records of ``occluded_end="both"``.

        Parameters
        ----------
        X : list of ObjectCloud or of array-like of shape (n_points, 3)
            The views; plain arrays are taken as points in the camera frame.
        y : None
            Ignored.
        **fit_params : dict
            Ignored.

        Returns
        -------
        clouds : list of ObjectCloud
            The normalised views, in input order, as :meth:`transform` makes them
            with ``occluded_end="last"``.
        """
        return self.fit(X, y)._normalize(X, turned=False)

    def _normalize(self, X, turned: bool | None) -> list[ObjectCloud]:
        self._validate_params()
        clouds = [as_object_cloud(c, i) for i, c in enumerate(check_batch(X))]
        params = dict(
            alpha=float(self.alpha),
            bounding_box=self.bounding_box,
            scale=float(self.scale),
            occlusion_end=float(self.occlusion_end),
            extent_quantile=float(self.extent_quantile),
        )
        if turned is None:
            turned = self.occluded_end == "both"
        return chunked_map(_Normalize(params, turned), clouds, self.n_jobs)


def _with_turned(clouds: list, out: list, params: dict) -> list[ObjectCloud]:
    """Attach to each occluded view's record the view normalised the other way round.

    The other way round is step 3's frame turned half a turn about z (x and y
    negated), which is what the mirroring ``3`` does before the ``alpha``
    rotation: normalising the view with its ``mirror`` xor 3 gives it.
    """
    at = [i for i, c in enumerate(clouds) if c.occluded is True]
    if not at:
        return out
    other = normalize_clouds(
        [clouds[i]._evolve(mirror=clouds[i].mirror ^ 3) for i in at], **params
    )
    out = list(out)
    for i, t in zip(at, other):
        out[i] = out[i]._evolve(turned=t)
    return out


class _Normalize:
    """Picklable chunk worker."""

    def __init__(self, params: dict, turned: bool = False):
        self.params, self.turned = params, turned

    def __call__(self, clouds: list) -> list:
        out = normalize_clouds(clouds, **self.params)
        return _with_turned(clouds, out, self.params) if self.turned else out
