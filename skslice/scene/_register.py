"""A mesh registered to an annotated instance of a real frame, and its render by the same camera.

The object is taken to rest on a horizontal support (the table plane, or the
top of an object below it) in one of the stable poses of its convex hull. The
search runs over those poses, the yaw about the table normal and the position
(two coordinates in the plane and the support height): a coarse grid of yaws
for every pose, each refined by a point-to-plane ICP restricted to these four
degrees of freedom (the table normal stays the object's vertical). The
candidate whose render explains the real points best (smallest trimmed mean
distance from the real points to the rendered *visible* surface) wins.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .._camera import Intrinsics, backproject
from .._labels import TABLE_LABEL
from ._extract import check_frame, extract_objects
from ._table import TablePlane, fit_table_plane

__all__ = ["MeshMatch", "match_mesh", "table_frame"]

#: A real pixel of another object hides the render when it is this much closer (metres).
OCCLUSION_MARGIN = 0.01
#: The sensor seeing this far (metres) behind a rendered surface shows the render is wrong there.
FREE_SPACE = 0.02
#: Weight (metres) of the share of such pixels in the registration cost.
FREE_SPACE_WEIGHT = 0.01
#: Pixels added around the projected mesh to the render window.
WINDOW_PAD = 8


def table_frame(plane: TablePlane) -> np.ndarray:
    """Return the transform from the table frame to the camera frame, as a 4x4 matrix.

    The table frame has its origin at the foot of the perpendicular from the
    camera onto the plane, z along the plane normal (towards the camera) and
    x along the camera's x axis projected onto the plane.

    Parameters
    ----------
    plane : TablePlane
        The table plane in the camera frame.

    Returns
    -------
    transform : ndarray of shape (4, 4)
        The rigid transform taking table-frame points (metres) to camera-frame points;
        its last column is the table-frame origin in the camera frame.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.scene import TablePlane, table_frame
    >>> plane = TablePlane(np.array([0.0, 0.0, -1.0]), 1.0, 0, 1.0, 0.0, 0.0)
    >>> table_frame(plane) @ np.array([0.0, 0.0, 0.1, 1.0])  # 10 cm above the table
    array([0. , 0. , 0.9, 1. ])
    """
    n = np.asarray(plane.normal, dtype=np.float64)
    x = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - n[1] * n
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(n, x), n], axis=1)
    T[:3, 3] = -plane.offset * n
    return T


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _surface_sample(vertices: np.ndarray, triangles: np.ndarray, n: int, seed: int):
    """Area-weighted points and unit normals on a triangle mesh."""
    tri = vertices[triangles]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    ok = area > 0
    tri, cross, area = tri[ok], cross[ok], area[ok]
    rng = np.random.default_rng(seed)
    k = rng.choice(len(tri), n, p=area / area.sum())
    a, b = rng.random((2, n))
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    t = tri[k]
    pts = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])
    return pts, cross[k] / area[k, None]


class _Posed:
    """One resting pose of a mesh: vertices and a surface sample, base centre at the origin."""

    def __init__(self, vertices, triangles, rest, n_sample, seed):
        v = vertices @ rest.T
        lo, hi = v.min(axis=0), v.max(axis=0)
        self.shift = -np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
        self.rest = rest
        self.vertices = v + self.shift
        self.triangles = triangles
        self.points, self.normals = _surface_sample(self.vertices, triangles, n_sample, seed)
        self.tree = cKDTree(self.points)

    def mesh_to_table(self, rot: np.ndarray, t: np.ndarray) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot @ self.rest
        T[:3, 3] = rot @ self.shift + t
        return T


def _exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w``."""
    a = float(np.linalg.norm(w))
    if a < 1e-12:
        return np.eye(3)
    k = w / a
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


def _icp(
    posed: _Posed,
    q: np.ndarray,
    rot: np.ndarray,
    t: np.ndarray,
    n_iter: int,
    reach: tuple[float, float],
    tilt: bool = False,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Point-to-plane ICP of the posed mesh (``table = rot @ local + t``) to table-frame points.

    Without ``tilt`` the rotation stays about the table normal (yaw only): four
    degrees of freedom; with it, all six. The mesh is kept from sinking below
    the table. Returns the rotation, the translation and the trimmed mean
    distance of ``q`` to the surface sample.
    """
    t = np.array(t, dtype=np.float64)
    for limit in np.geomspace(reach[0], reach[1], n_iter):
        ql = (q - t) @ rot  # into the local frame of the posed mesh
        d, j = posed.tree.query(ql)
        use = d < limit
        if use.sum() < 10:
            break
        p, n, qq = posed.points[j[use]], posed.normals[j[use]], ql[use]
        r = ((p - qq) * n).sum(axis=1)
        pxn = np.cross(p, n)
        jac = np.c_[pxn, n] if tilt else np.c_[pxn[:, 2], n]
        delta = np.linalg.lstsq(jac, -r, rcond=None)[0]
        w = delta[:3] if tilt else np.r_[0.0, 0.0, delta[0]]
        step = delta[-3:]
        t = t + rot @ step
        rot = rot @ _exp(w)
        low = float((posed.vertices @ rot.T)[:, 2].min() + t[2])
        if low < 0:  # the object cannot sink into the table
            t[2] -= low
        if np.linalg.norm(w) < 1e-4 and np.linalg.norm(step) < 2e-5:
            break
    d, _ = posed.tree.query((q - t) @ rot)
    return rot, t, float(np.mean(np.minimum(d, 4 * reach[1])))


@dataclass(frozen=True, eq=False)
class MeshMatch:
    """A mesh registered to a real instance and rendered by the frame's camera.

    The image arrays cover the pixel window ``window = (v0, v1, u0, u1)`` of the
    frame (rows ``v0:v1``, columns ``u0:u1``).

    Parameters
    ----------
    instance_id : int
        The instance's label id.
    name : str
        The mesh's name.
    pose : ndarray of shape (4, 4)
        Mesh frame to camera frame.
    support : float
        Height of the posed mesh's lowest point above the table plane, metres
        (0: on the table; more: resting on another object).
    cost : float
        Trimmed mean distance (metres) from the real points to the rendered
        visible surface, plus 1 cm times the share of rendered pixels where
        the sensor sees more than 2 cm behind the rendered surface.
    distance : float
        The first term of ``cost``: the trimmed mean distance (metres) from
        the real points to the rendered visible surface.
    free_space : float
        The share of rendered pixels where the sensor sees more than 2 cm
        behind the rendered surface.
    tilted : bool
        Whether the object was found leaning (not resting flat on a face of
        its hull): a six-degree-of-freedom ICP explained the points clearly
        better than the stable poses.
    rest : ndarray of shape (3, 3)
        The resting pose: the rotation that puts the mesh on the face it rests on.
    axes : ndarray of shape (3, 3)
        Rows: the object's long and short horizontal axes and the table normal,
        in the camera frame.
    plane : TablePlane
        The frame's table plane.
    intrinsics : Intrinsics
        The camera.
    window : tuple of int
        ``(v0, v1, u0, u1)``: the window arrays below have shape
        ``(v1 - v0, u1 - u0)``.
    real : ndarray of bool of shape (v1 - v0, u1 - u0)
        Pixels labelled as the instance that have a depth reading.
    render : ndarray of bool of shape (v1 - v0, u1 - u0)
        Pixels where the render sees the object and no closer real object hides it.
    hidden : ndarray of bool of shape (v1 - v0, u1 - u0)
        Pixels where the render sees the object but a closer real object hides it.
    depth : ndarray of float of shape (v1 - v0, u1 - u0)
        The rendered object's depth (metres), 0 where it is not seen.
    normals : ndarray of shape (v1 - v0, u1 - u0, 3)
        Camera-frame unit normals of the rendered object, 0 where it is not seen.
    frame_depth, frame_labels : ndarray of shape (height, width)
        The whole real frame: depth in metres and labels.
    ignore : tuple of int, default=(0, 1, 2)
        Label ids that are not objects.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.scene import match_mesh
    >>> box = o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05)
    >>> K = Intrinsics(fx=300.0, fy=300.0, cx=159.5, cy=119.5, width=320, height=240)
    >>> scene, = make_cluttered_scenes({"box": box}, 1, n_objects=1, random_state=1,
    ...                                intrinsics=K)
    >>> m = match_mesh(scene.depth, scene.labels, 3, box, K, n_yaw=4, max_poses=3)
    >>> v0, v1, u0, u1 = m.window
    >>> m.render.shape == (v1 - v0, u1 - u0), m.full(m.render).shape
    (True, (240, 320))
    >>> depth, labels = m.frame()  # the instance replaced by its render
    >>> int((labels == 3).sum()) == int(m.render.sum())
    True
    """

    instance_id: int
    name: str
    pose: np.ndarray = field(repr=False)
    support: float
    cost: float
    distance: float
    free_space: float
    tilted: bool
    rest: np.ndarray = field(repr=False)
    axes: np.ndarray = field(repr=False)
    plane: TablePlane = field(repr=False)
    intrinsics: Intrinsics = field(repr=False)
    window: tuple
    real: np.ndarray = field(repr=False)
    render: np.ndarray = field(repr=False)
    hidden: np.ndarray = field(repr=False)
    depth: np.ndarray = field(repr=False)
    normals: np.ndarray = field(repr=False)
    frame_depth: np.ndarray = field(repr=False)
    frame_labels: np.ndarray = field(repr=False)
    ignore: tuple = (0, 1, 2)

    @property
    def support_plane(self) -> TablePlane:
        """The plane the object rests on: the table plane raised by ``support``."""
        p = self.plane
        return TablePlane(
            p.normal, p.offset - self.support, p.n_inliers, p.height - self.support, p.tilt, p.rms
        )

    @property
    def height(self) -> np.ndarray:
        """Height of the rendered surface above the support (metres; 0 where not seen)."""
        v0, v1, u0, u1 = self.window
        rays = self.intrinsics.pixel_rays()[v0:v1, u0:u1]
        return np.where(
            self.depth > 0, self.support_plane.distance(rays * self.depth[..., None]), 0.0
        )

    @property
    def cos_incidence(self) -> np.ndarray:
        """Cosine of the angle between the viewing ray and the rendered normal (0: not seen)."""
        v0, v1, u0, u1 = self.window
        rays = self.intrinsics.pixel_rays()[v0:v1, u0:u1]
        rays = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
        return np.abs((rays * self.normals).sum(-1))

    def full(self, window_array: np.ndarray, fill: Any = 0) -> np.ndarray:
        """Return a window array placed into a whole-frame array filled with ``fill``.

        Parameters
        ----------
        window_array : array-like of shape (v1 - v0, u1 - u0, ...)
            An array over :attr:`window` (e.g. :attr:`render` or :attr:`depth`); trailing
            dimensions are kept.
        fill : scalar, default=0
            The value outside the window.

        Returns
        -------
        frame_array : ndarray of shape (height, width, ...)
            Of the dtype of ``window_array``, ``window_array`` at rows ``v0:v1`` and
            columns ``u0:u1``, ``fill`` elsewhere.
        """
        v0, v1, u0, u1 = self.window
        a = np.asarray(window_array)
        out = np.full(
            (self.intrinsics.height, self.intrinsics.width) + a.shape[2:], fill, dtype=a.dtype
        )
        out[v0:v1, u0:u1] = a
        return out

    def frame(self, model: Any = None, random_state: Any = None) -> tuple:
        """Return the real frame with the instance replaced by its render, optionally modelled.

        The instance's real pixels become table (label 2, the plane's depth);
        the rendered object is drawn wherever no closer real object hides it.
        With ``model`` (a :class:`~skslice.SensorModel` or a
        :class:`~skslice.DepthNoise`), the rendered object's pixels go through
        it (a sensor model gets the support plane for its table band); the
        other pixels stay as the sensor recorded them.

        Parameters
        ----------
        model : SensorModel or DepthNoise, default=None
            The sensor model the rendered pixels go through; None leaves them exact.
        random_state : int, numpy Generator or None, default=None
            Seed of the model.

        Returns
        -------
        depth : ndarray of shape (height, width)
            Metres, 0 = no reading.
        labels : ndarray of shape (height, width) of int64
            The frame's labels, with the instance's id on the rendered object's pixels, the
            table's (2) on the rest of the real instance's pixels, and 0 where the model
            dropped a reading.
        """
        from .._noise import DepthNoise

        z = self.frame_depth.copy()
        lab = self.frame_labels.copy()
        own = lab == self.instance_id
        if own.any():
            z[own] = -self.plane.offset / (self.intrinsics.pixel_rays()[own] @ self.plane.normal)
            lab[own] = TABLE_LABEL
        render = self.full(self.render, False)
        z[render] = self.full(self.depth)[render]
        lab[render] = self.instance_id
        if model is None:
            return z, lab
        if isinstance(model, DepthNoise):
            zn, kept = model(
                np.where(render, z, 0.0),
                render,
                normals=self.full(self.normals),
                intrinsics=self.intrinsics,
                random_state=random_state,
            )
            z[render] = zn[render]
            lab[render & ~kept] = 0
            return z, lab
        return model.apply_frame(
            z,
            lab,
            normals=self.full(self.normals),
            plane=self.support_plane,
            intrinsics=self.intrinsics,
            instances=[self.instance_id],
            table_label=TABLE_LABEL,
            random_state=random_state,
        )

    def clouds(self, model: Any = None, random_state: Any = None, **extract_params: Any):
        """Return the real and the rendered cloud, both through :func:`extract_objects`.

        Parameters
        ----------
        model : SensorModel or DepthNoise, default=None
            As for :meth:`frame`.
        random_state : int, numpy Generator or None, default=None
            As for :meth:`frame`.
        **extract_params
            Passed to :func:`extract_objects`.

        Returns
        -------
        real, render : ObjectCloud or None
            None when extraction skips the instance.
        """
        extract_params.setdefault("ignore", self.ignore)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            real = _find(
                extract_objects(
                    self.frame_depth, self.frame_labels, self.intrinsics, **extract_params
                ),
                self.instance_id,
            )
            d, lab = self.frame(model, random_state)
            render = _find(
                extract_objects(d, lab, self.intrinsics, **extract_params), self.instance_id
            )
        return real, render

    def compare(self, model: Any = None, random_state: Any = None) -> dict:
        """Return the point count, extents, depth range and lowest height of both clouds.

        Both clouds come from :meth:`clouds`. Extents are the ranges between
        the 1st and 99th percentiles of the points along ``axes``
        (``extent_long``, ``extent_short`` in the table plane, ``extent_up``
        along its normal: robust to a few stray pixels); ``depth_range`` the
        same range of the camera z coordinate; ``lowest`` the height above the
        support below which 1 % of the points lie. All in metres.

        Parameters
        ----------
        model : SensorModel or DepthNoise, default=None
            As for :meth:`frame`.
        random_state : int, numpy Generator or None, default=None
            As for :meth:`frame`.

        Returns
        -------
        stats : dict
            ``{"real": {...}, "render": {...}}``, each None when extraction
            skipped the cloud, else a dict with ``n_points``, ``extent_long``,
            ``extent_short``, ``extent_up``, ``depth_range`` and ``lowest``.
        """
        out = {}
        for key, cloud in zip(("real", "render"), self.clouds(model, random_state)):
            if cloud is None:
                out[key] = None
                continue
            p = cloud.points
            lo, hi = np.percentile(p @ self.axes.T, [1, 99], axis=0)
            ext = hi - lo
            zlo, zhi = np.percentile(p[:, 2], [1, 99])
            out[key] = {
                "n_points": len(p),
                "extent_long": float(ext[0]),
                "extent_short": float(ext[1]),
                "extent_up": float(ext[2]),
                "depth_range": float(zhi - zlo),
                "lowest": float(np.percentile(self.support_plane.distance(p), 1)),
            }
        return out


def _find(clouds: list, iid: int):
    return next((c for c in clouds if c.instance_id == iid), None)


def _render(vertices_cam: np.ndarray, triangles: np.ndarray, K: Intrinsics):
    """Depth, normals and window of a mesh given in the camera frame."""
    import open3d as o3d

    z = vertices_cam[:, 2]
    if np.any(z <= 1e-3):
        raise ValueError("the registered mesh reaches behind the camera")
    uv = K.project(vertices_cam)
    u0 = max(int(np.floor(uv[:, 0].min())) - WINDOW_PAD, 0)
    v0 = max(int(np.floor(uv[:, 1].min())) - WINDOW_PAD, 0)
    u1 = min(int(np.ceil(uv[:, 0].max())) + WINDOW_PAD + 1, K.width)
    v1 = min(int(np.ceil(uv[:, 1].max())) + WINDOW_PAD + 1, K.height)
    if u1 <= u0 or v1 <= v0:
        raise ValueError("the registered mesh projects outside the image")
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(vertices_cam.astype(np.float32)),
        o3d.core.Tensor(triangles.astype(np.uint32)),
    )
    rays = K.pixel_rays()[v0:v1, u0:u1].reshape(-1, 3)
    r = np.concatenate([np.zeros_like(rays), rays], axis=1).astype(np.float32)
    out = scene.cast_rays(o3d.core.Tensor(r))
    t = out["t_hit"].numpy().reshape(v1 - v0, u1 - u0).astype(np.float64)
    hit = np.isfinite(t)
    n = out["primitive_normals"].numpy().reshape(v1 - v0, u1 - u0, 3).astype(np.float64)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    # normals facing the camera
    flip = (n * rays.reshape(n.shape)).sum(-1) > 0
    n[flip] *= -1
    n[~hit] = 0.0
    return np.where(hit, t, 0.0), n, (v0, v1, u0, u1)


def _visible_cost(depth, window, K, real_points, real_depth, reach):
    """Trimmed mean distance of real points to the rendered visible surface, plus free space.

    The free-space term: the share of rendered pixels where the sensor saw
    something more than ``FREE_SPACE`` behind the rendered surface (the render
    claims a surface where there is none), weighted by ``FREE_SPACE_WEIGHT``.
    """
    v0, v1, u0, u1 = window
    full = np.zeros((K.height, K.width))
    full[v0:v1, u0:u1] = depth
    pts = backproject(full, None, K)
    if len(pts) < 10:
        return np.inf, np.inf, 1.0
    d, _ = cKDTree(pts).query(real_points)
    zr = real_depth[v0:v1, u0:u1]
    seen = depth > 0
    through = seen & (zr > depth + FREE_SPACE)
    share = float(through.sum() / seen.sum())
    dist = float(np.mean(np.minimum(d, 4 * reach)))
    return dist + FREE_SPACE_WEIGHT * share, dist, share


def _candidates(postures, q, n_yaw, reach, n_iter):
    """Coarse search: every resting pose at ``n_yaw`` yaws, each refined by ICP."""
    centre = np.r_[np.median(q[:, :2], axis=0), 0.0]
    # an object resting on another: start from the height of the lowest real points
    start_z = max(float(np.percentile(q[:, 2], 1)) - 0.02, 0.0)
    out = []
    for k, posed in enumerate(postures):
        for yaw in np.arange(n_yaw) * 2 * np.pi / n_yaw:
            for z0 in sorted({0.0, start_z}):
                rot, t, cost = _icp(posed, q, _rz(yaw), centre + [0, 0, z0], n_iter, reach)
                out.append((cost, k, rot, t))
    out.sort(key=lambda c: c[0])
    return out


def match_mesh(
    depth: Any,
    labels: Any,
    instance_id: int,
    mesh: Any,
    intrinsics: Intrinsics | None = None,
    *,
    plane: TablePlane | None = None,
    ignore: tuple = (0, 1, 2),
    name: str | None = None,
    n_yaw: int = 12,
    max_poses: int = 6,
    n_refine: int = 4,
    max_points: int = 600,
    tilt_gain: float = 0.8,
    init: MeshMatch | None = None,
    random_state: int = 0,
) -> MeshMatch:
    """Register a mesh to an annotated instance of a real frame and render it by the same camera.

    The instance's cloud comes from :func:`extract_objects`; the table plane
    from :func:`fit_table_plane` unless given. The mesh rests in one of its
    stable poses (``skslice.datasets`` resting poses, the ``max_poses``
    likeliest) on a support parallel to the table at a height that is
    searched (0 for the table itself); ``n_yaw`` yaws per pose start a
    point-to-plane ICP over yaw and position on a subsample of ``max_points``
    real points; the ``n_refine`` best are refined on all the points and
    rendered, and the one whose visible surface lies closest to the real
    points wins.

    Parameters
    ----------
    depth : ndarray of shape (height, width)
        Integer (millimetres) or float (metres) depth.
    labels : ndarray of shape (height, width) of int
        Instance labels (OCID's table scenes: 2 is the table).
    instance_id : int
        The instance to register.
    mesh : open3d.geometry.TriangleMesh
        The object's mesh, metres.
    intrinsics : Intrinsics, default=None
        The camera; None: OCID's.
    plane : TablePlane, default=None
        The table plane; None: fitted on the frame's table label.
    ignore : tuple of int, default=(0, 1, 2)
        Label ids that are not objects.
    name : str, default=None
        The mesh's name (for the result and messages).
    n_yaw : int, default=12
        Yaws of the coarse grid, per resting pose.
    max_poses : int, default=6
        Resting poses tried, the likeliest first.
    n_refine : int, default=4
        Coarse candidates refined and rendered.
    max_points : int, default=600
        Real points used by the coarse search.
    tilt_gain : float, default=0.8
        Each refined candidate is also refined with all six degrees of freedom
        (a leaning object); that pose is kept only when its cost is below
        ``tilt_gain`` times the best resting pose's.
    init : MeshMatch, default=None
        A match of the same mesh and instance (e.g. made with other
        intrinsics): the search starts from its pose and resting face and only
        refines (no coarse search), with six degrees of freedom when it was
        tilted.
    random_state : int, default=0
        Seed of the subsampling and of the mesh's surface sample.

    Returns
    -------
    match : MeshMatch
        The best registration: its pose, resting face, support height and cost, and the
        render by the frame's camera (window arrays and the whole real frame).

    Raises
    ------
    ValueError
        When the instance is absent or extraction skips it.

    Examples
    --------
    >>> import numpy as np, open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.scene import match_mesh
    >>> box = o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05)
    >>> K = Intrinsics(fx=300.0, fy=300.0, cx=159.5, cy=119.5, width=320, height=240)
    >>> scene, = make_cluttered_scenes({"box": box}, 1, n_objects=1, random_state=1,
    ...                                intrinsics=K)
    >>> m = match_mesh(scene.depth, scene.labels, 3, box, K, n_yaw=4, max_poses=3)
    >>> bool(m.cost < 0.003), bool(m.support < 0.005)
    (True, True)
    """
    from .._mesh import mesh_arrays
    from ..datasets._scenes import resting_poses

    z, lab, K = check_frame(depth, labels, intrinsics)
    iid = int(instance_id)
    label = name or "mesh"
    if not (lab == iid).any():
        raise ValueError(f"instance {iid} is not in the labels")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        cloud = _find(extract_objects(z, lab, K, ignore=ignore), iid)
    if cloud is None:
        raise ValueError(f"instance {iid}: extraction skips it (too few points)")
    if plane is None:
        plane = fit_table_plane(z, lab, K)
    vertices, triangles = mesh_arrays(mesh, name)
    T_ct = table_frame(plane)
    q_all = (cloud.points - T_ct[:3, 3]) @ T_ct[:3, :3]
    rng = np.random.default_rng(random_state)
    q = q_all[rng.choice(len(q_all), min(max_points, len(q_all)), replace=False)]
    if init is not None:
        postures, coarse, tilts = _start_from(init, vertices, triangles, T_ct, random_state)
        n_refine = 1
    else:
        poses = resting_poses(mesh, name=label)[:max_poses]
        postures = [_Posed(vertices, triangles, r, 4000, random_state) for r, _ in poses]
        coarse = _candidates(postures, q, n_yaw, (0.03, 0.006), 12)
        tilts = (False, True)
    best = None
    for _, k, rot, t in coarse[:n_refine]:
        for tilt in tilts:
            rot_k, t_k, _ = _icp(postures[k], q_all, rot, t, 20, (0.01, 0.004), tilt=tilt)
            T = T_ct @ postures[k].mesh_to_table(rot_k, t_k)
            v_cam = vertices @ T[:3, :3].T + T[:3, 3]
            d, n, win = _render(v_cam, triangles, K)
            cost, dist, free = _visible_cost(d, win, K, cloud.points, z, 0.004)
            # a tilted pose (not resting flat) must explain the points clearly better
            if tilt and init is None and best is not None and cost > tilt_gain * best[0]:
                continue
            if best is None or cost < best[0]:
                best = (cost, k, rot_k, t_k, T, d, n, win, tilt, dist, free)
    cost, k, rot, t, T, d, n, win, tilted, dist, free = best
    support = float((postures[k].vertices @ rot.T)[:, 2].min() + t[2])
    frame = (T_ct, plane, K, z, lab, tuple(int(i) for i in ignore))
    posed = (T, support, (cost, dist, free), tilted, postures[k], rot)
    return _assemble(iid, label, posed, frame, (d, n, win))


def _start_from(init, vertices, triangles, T_ct, random_state) -> tuple:
    """Return the posture, the one start and the tilt of a refinement from a former match."""
    if not isinstance(init, MeshMatch):
        raise TypeError(f"init must be a MeshMatch, got {type(init).__name__}")
    postures = [_Posed(vertices, triangles, init.rest, 4000, random_state)]
    T_t = np.linalg.inv(T_ct) @ init.pose
    rot = T_t[:3, :3] @ init.rest.T
    coarse = [(0.0, 0, rot, T_t[:3, 3] - rot @ postures[0].shift)]
    return postures, coarse, (bool(init.tilted),)


def _assemble(iid, name, posed, frame, render):
    """Return the :class:`MeshMatch` of a registered pose, its frame and its render."""
    T, support, costs, tilted, posed, rot = posed
    T_ct, plane, K, z, lab, ignore = frame
    d, n, win = render
    v0, v1, u0, u1 = win
    zw, lw = z[v0:v1, u0:u1], lab[v0:v1, u0:u1]
    seen = d > 0
    other = ~np.isin(lw, list(ignore) + [iid]) & (zw > 0)
    hidden = seen & other & (zw < d - OCCLUSION_MARGIN)
    # horizontal box axes: principal directions of the posed mesh's footprint
    xy = (posed.vertices @ rot.T)[:, :2]
    _, _, vt = np.linalg.svd(xy - xy.mean(axis=0), full_matrices=False)
    a = np.r_[vt[0], 0.0]
    R = T_ct[:3, :3]
    axes = np.stack([R @ a, R @ np.cross([0.0, 0.0, 1.0], a), R[:, 2]])
    return MeshMatch(
        instance_id=iid,
        name=name,
        pose=T,
        support=support,
        cost=costs[0],
        distance=costs[1],
        free_space=costs[2],
        tilted=bool(tilted),
        rest=posed.rest,
        axes=axes,
        plane=plane,
        intrinsics=K,
        window=win,
        real=(lw == iid) & (zw > 0),
        render=seen & ~hidden,
        hidden=hidden,
        depth=np.where(seen & ~hidden, d, 0.0),
        normals=n,
        frame_depth=z,
        frame_labels=lab,
        ignore=ignore,
    )
