"""The table plane of a frame, by RANSAC, and the camera's pose relative to it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.utils import check_random_state

from .._camera import Intrinsics, backproject
from ._extract import check_frame

__all__ = ["TablePlane", "fit_table_plane"]


@dataclass(frozen=True)
class TablePlane:
    """A plane ``normal @ p + offset = 0`` in the camera frame (metres).

    Parameters
    ----------
    normal : ndarray of shape (3,)
        Unit normal, pointing towards the camera's side of the plane.
    offset : float
        Plane offset; equal to ``height`` since the camera is at the origin.
    n_inliers : int
        Points within the RANSAC threshold of the plane (of those sampled).
    height : float
        Distance of the camera from the plane, metres.
    tilt : float
        Angle between the optical axis and the plane normal, degrees
        (0: looking straight down onto the table).
    rms : float
        Root-mean-square distance of the inliers from the plane, metres.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.scene import TablePlane
    >>> plane = TablePlane(np.array([0.0, 0.0, -1.0]), 1.0, n_inliers=0, height=1.0,
    ...                    tilt=0.0, rms=0.0)
    >>> plane.distance([[0.0, 0.0, 0.9], [0.0, 0.0, 1.0]])
    array([0.1, 0. ])
    """

    normal: np.ndarray
    offset: float
    n_inliers: int
    height: float
    tilt: float
    rms: float

    def distance(self, points: Any) -> np.ndarray:
        """Return the signed distances of camera-frame points from the plane.

        Parameters
        ----------
        points : array-like of shape (n, 3)
            Points in the camera frame, metres.

        Returns
        -------
        distance : ndarray of shape (n,)
            ``points @ normal + offset``, in metres: positive on the camera's side of the
            plane (above the table), negative beyond it.

        Examples
        --------
        >>> import numpy as np
        >>> from skslice.scene import TablePlane
        >>> plane = TablePlane(np.array([0.0, 0.0, -1.0]), 1.0, 0, 1.0, 0.0, 0.0)
        >>> plane.distance([[0.0, 0.0, 0.9]])
        array([0.1])
        """
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset


def fit_table_plane(
    depth: Any,
    labels: Any = None,
    intrinsics: Intrinsics | None = None,
    *,
    table_label: int | None = 2,
    depth_scale: float | None = None,
    threshold: float = 0.01,
    n_iter: int = 200,
    max_points: int = 20000,
    random_state: Any = 0,
) -> TablePlane:
    """Fit the table plane of a depth frame by RANSAC, then refine it by least squares.

    Parameters
    ----------
    depth : ndarray of shape (height, width)
        Integer (millimetres by default) or float (metres) depth; 0 = no reading.
    labels : ndarray of shape (height, width) of int, default=None
        Instance labels; with ``table_label`` set, only the table's pixels are
        used. None: all pixels with depth (the plane found is the dominant one).
    intrinsics : Intrinsics, default=None
        The camera; None means OCID's.
    table_label : int or None, default=2
        The table's label id (OCID: 2 in table scenes, 1 = floor in floor scenes).
        Ignored when ``labels`` is None; None uses all labelled pixels.
    depth_scale : float, default=None
        Metres per depth unit; None: 0.001 for integer depth, 1 for float depth.
    threshold : float, default=0.01
        Inlier distance for RANSAC, metres.
    n_iter : int, default=200
        RANSAC iterations.
    max_points : int, default=20000
        Points sampled from the frame for the fit.
    random_state : int, RandomState or None, default=0
        Seed of the RANSAC sampling.

    Returns
    -------
    plane : TablePlane
        The refined plane (unit normal towards the camera), with the camera's height above
        it, its tilt, and the inlier count and RMS distance of the fit.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Intrinsics
    >>> from skslice.scene import fit_table_plane
    >>> K = Intrinsics(fx=50.0, fy=50.0, cx=15.5, cy=11.5, width=32, height=24)
    >>> plane = fit_table_plane(np.ones((24, 32)), intrinsics=K)  # a floor 1 m below
    >>> round(plane.height, 3), round(plane.tilt, 1)
    (1.0, 0.0)
    """
    if labels is None:
        z, _, K = check_frame(
            depth, np.zeros(np.shape(depth), dtype=np.int64), intrinsics, depth_scale
        )
        mask = None
        what = "the frame"
    else:
        z, lab, K = check_frame(depth, labels, intrinsics, depth_scale)
        mask = None if table_label is None else lab == int(table_label)
        what = "the frame" if table_label is None else f"label {table_label}"
    pts = backproject(z, mask, K)
    return plane_from_points(
        pts,
        threshold=threshold,
        n_iter=n_iter,
        max_points=max_points,
        random_state=random_state,
        what=what,
    )


def plane_from_points(
    pts: np.ndarray,
    *,
    threshold: float = 0.01,
    n_iter: int = 200,
    max_points: int = 20000,
    random_state: Any = 0,
    what: str = "the frame",
) -> TablePlane:
    """RANSAC plane of camera-frame points, refined by least squares (see :func:`fit_table_plane`).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.scene._table import plane_from_points
    >>> xy = np.random.default_rng(0).uniform(-1, 1, (100, 2))
    >>> plane = plane_from_points(np.c_[xy, np.full(100, 2.0)])
    >>> round(plane.height, 6), round(plane.tilt, 6)
    (2.0, 0.0)
    """
    if pts.shape[0] < 3:
        raise ValueError(f"{what} has {pts.shape[0]} pixels with depth; a plane needs 3")
    if not (np.isfinite(threshold) and threshold > 0):
        raise ValueError(f"threshold must be a positive number of metres, got {threshold!r}")
    rng = check_random_state(random_state)
    if pts.shape[0] > max_points:
        pts = pts[rng.choice(pts.shape[0], max_points, replace=False)]
    # all hypotheses at once: planes through random triples, scored by their inlier counts
    n_pts = pts.shape[0]
    tri = rng.randint(0, n_pts, size=(int(n_iter), 3))
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    best_n, best = -1, None
    if ok.any():
        normals = normals[ok] / norms[ok, None]
        offsets = -np.einsum("ij,ij->i", normals, a[ok])
        counts = np.zeros(normals.shape[0], dtype=np.int64)
        for start in range(0, normals.shape[0], 64):  # bounded memory: 64 x n_pts at a time
            part = slice(start, start + 64)
            counts[part] = (np.abs(pts @ normals[part].T + offsets[part]) < threshold).sum(0)
        k = int(np.argmax(counts))
        best_n = int(counts[k])
        best = np.abs(pts @ normals[k] + offsets[k]) < threshold
    if best is None or best_n < 3:
        raise ValueError(f"no plane found in {what}: its points are (nearly) collinear")
    # least-squares refinement, twice (the inlier set may change once)
    for _ in range(2):
        q = pts[best]
        centre = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
        n = vt[-1]
        d = -float(n @ centre)
        if d < 0:  # orient the normal towards the camera at the origin
            n, d = -n, -d
        best = np.abs(pts @ n + d) < threshold
    dist = pts[best] @ n + d
    tilt = float(np.degrees(np.arccos(min(abs(n[2]), 1.0))))
    return TablePlane(
        normal=n,
        offset=d,
        n_inliers=int(best.sum()),
        height=d,
        tilt=tilt,
        rms=float(np.sqrt(np.mean(dist**2))),
    )
