"""View normalisation: each view into the frame of its bounding box (DESIGN.md §1.2)."""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from ._base import RecordTransformer
from ._cloud import ObjectCloud, as_object_cloud, check_batch
from ._parallel import chunked_map

__all__ = ["ViewNormalizer", "normalize_cloud"]

def _canonical_order(P: np.ndarray) -> np.ndarray:
    """An order of the columns of ``P`` (3, n) that depends only on the set of points.

    Sorted by x; when two points share an x, lexicographically by (x, y, z).
    Equal points are interchangeable, so sums taken in this order do not
    depend on the order of the input.
    """
    order = np.argsort(P[0])  # unique when the x are distinct; ties are handled below
    xs = P[0][order]
    if np.any(xs[1:] == xs[:-1]):
        order = np.lexsort((P[2], P[1], P[0]))
    return order


def _rows_dot(A: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``A @ P`` for a (3, 3) ``A`` and a (3, n) ``P``, element by element.

    Written out so that each output depends only on its own point (a BLAS
    kernel may round a column differently depending on where it sits).
    """
    return np.stack([A[k, 0] * P[0] + A[k, 1] * P[1] + A[k, 2] * P[2] for k in range(3)])


def _pca_axes(centred: np.ndarray) -> np.ndarray:
    """Principal axes as rows, largest variance first, of canonically ordered (3, n) points."""
    n = centred.shape[1]
    cov = np.empty((3, 3))
    for i in range(3):
        for j in range(i, 3):
            cov[i, j] = cov[j, i] = float((centred[i] * centred[j]).sum()) / n
    evals, evecs = np.linalg.eigh(cov)
    return evecs[:, ::-1].T.copy()


def _minimal_axes(points: np.ndarray, centred: np.ndarray) -> np.ndarray:
    """Axes of open3d's minimal oriented box, ordered by the variance along them.

    ``points`` is (n, 3); ``centred`` the same points centred, (3, n), in
    canonical order.
    """
    import open3d as o3d

    spread = np.ptp(centred, axis=1)
    scale = float(np.max(spread)) if spread.size else 0.0
    pca = _pca_axes(centred)
    # qhull needs a full-dimensional cloud: fall back to the PCA box when flat.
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
    var = np.array([float(((_rows_dot(axes, centred)[k]) ** 2).sum()) for k in range(3)])
    return axes[np.argsort(-var, kind="stable")]


def _rot_y(alpha_deg: float) -> np.ndarray:
    """Rotation about y with z' = x sin(alpha) + z cos(alpha)."""
    a = np.deg2rad(alpha_deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def normalize_cloud(
    cloud: ObjectCloud,
    *,
    alpha: float = 45.0,
    bounding_box: str = "pca",
    scale: float = 1.0,
    occlusion_end: float = 0.2,
) -> ObjectCloud:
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
    # Work on (3, n) rows: reductions along contiguous rows are fast.
    P = np.ascontiguousarray(cloud.points.T)
    if scale != 1.0:
        P = P * scale
    cam = cloud.camera * scale
    n = P.shape[1]
    # Statistics in a canonical point order, so that they do not depend on
    # the order of the input points.
    order = _canonical_order(P)
    S = P[:, order]
    mean = S.sum(axis=1) / n
    S -= mean[:, None]
    if bounding_box == "minimal":
        axes = _minimal_axes(cloud.points * scale if scale != 1.0 else cloud.points, S)
    else:
        axes = _pca_axes(S)
    cam_c = cam - mean

    # Deterministic signs. z: the camera on the negative side (the authors'
    # "camera at the bottom"); x: positive third moment; y completes a
    # right-handed frame, so the map is a proper rotation.
    if cam_c @ axes[2] > 0:
        axes[2] = -axes[2]
    if float(((axes[0] @ S) ** 3).sum()) < 0:
        axes[0] = -axes[0]
    centred = P - mean[:, None]
    # An occluded object: its occluded end (more boundary points) goes to +x,
    # i.e. to the last slices after the alpha rotation (a turn by pi about z).
    if cloud.boundary is not None and cloud.occluded and cloud.boundary.any():
        x = axes[0, 0] * centred[0] + axes[0, 1] * centred[1] + axes[0, 2] * centred[2]
        lo, hi = x.min(), x.max()
        band = occlusion_end * (hi - lo)
        b = cloud.boundary
        at_start = int(np.count_nonzero(b & (x <= lo + band)))
        at_end = int(np.count_nonzero(b & (x >= hi - band)))
        if at_start > at_end:
            axes[0] = -axes[0]
    axes[1] = np.cross(axes[2], axes[0])
    proj = _rows_dot(axes, centred)

    lo, hi = proj.min(axis=1), proj.max(axis=1)
    extent = hi - lo
    cam_box = axes @ cam_c - (lo + hi) / 2
    if extent.max() > 0:
        half = np.maximum(extent / 2, 1e-12 * float(extent.max()))
        viewed_face = int(np.argmax(np.abs(cam_box) / half))
    else:  # a single (repeated) point: no box, the camera's direction decides
        viewed_face = int(np.argmax(np.abs(cam_box)))

    # The rest of the map in one step: mirror (x and/or y negated), the turn by
    # alpha about y, then the shift that puts the minimum at 0. In the box frame
    # q = R proj - shift, so the whole map is p -> A p + t with A = R axes scale.
    flip = np.ones(3)
    if cloud.mirror in (1, 3):
        flip[0] = -1.0
    if cloud.mirror in (2, 3):
        flip[1] = -1.0
    R = _rot_y(alpha) * flip[None, :]  # R_y(alpha) @ diag(flip): rows 0, 2 mix x, z only
    q = np.stack([R[0, 0] * proj[0] + R[0, 2] * proj[2], R[1, 1] * proj[1],
                  R[2, 0] * proj[0] + R[2, 2] * proj[2]])
    shift = q.min(axis=1)
    q -= shift[:, None]
    np.maximum(q, 0.0, out=q)  # no -0.0 or rounding below zero
    q = q.T  # (n, 3), a view of the (3, n) rows
    A = (R @ axes) * scale
    t = -(R @ (axes @ mean)) - shift

    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = A, t
    camera = A @ cloud.camera + t
    for a in (q, camera, transform, extent):
        a.setflags(write=False)
    return cloud._evolve(
        points=q,
        camera=camera,
        transform=transform,
        box_extent=extent,
        viewed_face=viewed_face,
        slices=None,
        diagrams=None,
    )


class ViewNormalizer(RecordTransformer):
    """Rotate each view into the frame of its bounding box (view normalisation).

    For each cloud, in order (DESIGN.md §1.2):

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
    n_jobs : int, default=None
        Number of joblib workers; clouds are handed over in chunks.

    Notes
    -----
    The result does not depend on the order of the points (sums are taken in
    sorted order) and, up to rounding, not on a translation of the cloud or on a
    rigid rotation of cloud and camera together: the sign rules above replace
    the arbitrary signs of the principal axes. Principal axes of a cloud whose
    spread is equal along two axes (a sphere, a square) are not unique, and
    neither is the normalised frame.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud, ViewNormalizer
    >>> rng = np.random.default_rng(0)
    >>> pts = rng.uniform(size=(200, 3)) * [0.2, 0.1, 0.02] + [0.0, 0.0, 1.0]
    >>> out = ViewNormalizer().fit_transform([ObjectCloud(pts)])
    >>> out[0].box_extent.round(2)
    array([0.2 , 0.1 , 0.02])
    >>> float(out[0].points.min())
    0.0
    """

    _parameter_constraints: dict = {
        "alpha": [Interval(Real, -360, 360, closed="both")],
        "bounding_box": [StrOptions({"pca", "minimal"})],
        "scale": [Interval(Real, 0, None, closed="neither")],
        "occlusion_end": [Interval(Real, 0, 0.5, closed="right")],
        "n_jobs": [None, int],
    }

    def __init__(
        self,
        alpha: float = 45.0,
        bounding_box: str = "pca",
        scale: float = 1.0,
        occlusion_end: float = 0.2,
        n_jobs: int | None = None,
    ):
        self.alpha = alpha
        self.bounding_box = bounding_box
        self.scale = scale
        self.occlusion_end = occlusion_end
        self.n_jobs = n_jobs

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
        self._validate_params()
        clouds = [as_object_cloud(c, i) for i, c in enumerate(check_batch(X))]
        params = dict(
            alpha=float(self.alpha),
            bounding_box=self.bounding_box,
            scale=float(self.scale),
            occlusion_end=float(self.occlusion_end),
        )
        return chunked_map(_Normalize(params), clouds, self.n_jobs)


class _Normalize:
    """Picklable chunk worker."""

    def __init__(self, params: dict):
        self.params = params

    def __call__(self, clouds: list) -> list:
        return [normalize_cloud(c, **self.params) for c in clouds]
