"""Training views as whole table-top frames: the object resting on a table, seen as OCID sees it.

Each view is a small synthetic frame: a table plane, the object in one of the
stable resting poses of its convex hull (as
:func:`~skslice.datasets.make_cluttered_scenes` places objects) at a random yaw
and position, the camera above the table in an OCID-like band of heights and
tilts, optionally another mesh standing in front of the object, the depth
passed through a sensor model, and the object's cloud cut out of the frame by
:func:`skslice.scene.extract_objects`, the same code real frames go through
(cleaning, occlusion boundary, occlusion flag).
"""

from __future__ import annotations

import numbers
import warnings
import zlib
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from .._camera import Intrinsics
from .._mesh import MeshScene, mesh_arrays
from .._noise import DepthNoise
from .._parallel import parallel_workers
from .._random import seed_entropy
from .._view_sets import VIEW_SET_NAMES, view_set_masks
from ._scenes import _look_at, _polygon, _separated, resting_poses

__all__ = ["make_table_views"]

#: Views rendered by one joblib task.
CHUNK_SIZE = 32

#: Label ids of a table view's frame (OCID's: 0 no depth, 2 table, objects from 3).
_OBJECT, _OCCLUDER, _TABLE = 3, 4, 2

#: Pixels added around the object's projected bounding box (the frame rendered).
_MARGIN = 8

#: Draws tried before a view is given up (the object cloud too small), or, with
#: an occluder, before the draw hiding the share nearest the asked range is taken.
_ATTEMPTS = 10

#: Occluders drawn per placement of the object before it is placed again.
_OCCLUDER_DRAWS = 6


def _pair(value: Any, label: str, lo: float, hi: float) -> tuple[float, float]:
    """Return a (min, max) range from a number or a pair, inside [lo, hi]."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        a = b = float(value)
    else:
        try:
            a, b = (float(v) for v in value)
        except (TypeError, ValueError):
            raise TypeError(
                f"{label} must be a number or a (min, max) pair, got {value!r}"
            ) from None
    if not (np.isfinite(a) and np.isfinite(b) and lo <= a <= b <= hi):
        raise ValueError(f"{label} must satisfy {lo:g} <= min <= max <= {hi:g}, got {value!r}")
    return a, b


class _Mesh:
    """One mesh prepared for table views: raycasting scene, hull, resting poses."""

    def __init__(self, name: str, vertices: np.ndarray, triangles: np.ndarray, poses: list):
        self.name = name
        self.scene = MeshScene(vertices, triangles, name)
        used = vertices[np.unique(triangles)]
        self.hull = used[ConvexHull(used).vertices]
        self.poses = [R for R, _ in poses]
        weights = np.array([w for _, w in poses])
        self.weights = weights / weights.sum()
        self._turned: dict = {}  # pose -> (hull turned face down, its footprint), lazily

    def place(self, rng: np.random.Generator, xy: np.ndarray):
        """Return a resting pose at a random yaw with its footprint centred on ``xy``.

        Returns ``(R, t, footprint)``: mesh to table frame ``x -> R @ x + t``
        (table top at z = 0) and the footprint polygon in the table plane.
        """
        k = int(rng.choice(len(self.poses), p=self.weights))
        yaw = Rotation.from_euler("z", rng.uniform(0.0, 2.0 * np.pi)).as_matrix()
        R = yaw @ self.poses[k]
        if k not in self._turned:
            turned = self.hull @ self.poses[k].T
            self._turned[k] = (turned, _polygon(turned[:, :2]))
        turned, footprint = self._turned[k]
        hv = turned @ yaw.T
        centre = (hv[:, :2].min(axis=0) + hv[:, :2].max(axis=0)) / 2
        t = np.r_[xy - centre, -hv[:, 2].min()]
        return R, t, footprint @ yaw[:2, :2].T + t[:2]


def _camera(rng, height, tilt, roll, aim):
    """Camera pose (camera to table frame) looking at ``aim`` on the table."""
    h = rng.uniform(*height)
    a = np.radians(rng.uniform(*tilt))
    az = rng.uniform(0.0, 2.0 * np.pi)
    fwd = np.array([np.sin(a) * np.cos(az), np.sin(a) * np.sin(az), -np.cos(a)])
    return _look_at(np.r_[aim, 0.0] - fwd * h / np.cos(a), fwd, np.radians(rng.uniform(*roll)))


def _window(corners_t: np.ndarray, pose: np.ndarray, K: Intrinsics):
    """Pixel window (v0, v1, u0, u1) around the projection of table-frame points, or None."""
    cam = (corners_t - pose[:3, 3]) @ pose[:3, :3]
    if np.any(cam[:, 2] < 0.05):
        return None
    uv = K.project(cam)
    u0, v0 = np.floor(uv.min(axis=0)).astype(int) - _MARGIN
    u1, v1 = np.ceil(uv.max(axis=0)).astype(int) + _MARGIN + 1
    u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, K.width), min(v1, K.height)
    if u1 - u0 < 3 or v1 - v0 < 3:
        return None
    return v0, v1, u0, u1


def _cast(mesh: _Mesh, R, t, origin, dirs):
    """Ray distances, |cos incidence| and table-frame normals against a posed mesh.

    The rays are given in the table frame.
    """
    import open3d as o3d

    o = (origin - t) @ R
    d = dirs @ R
    rays = np.empty((len(d), 6), dtype=np.float32)
    rays[:, :3], rays[:, 3:] = o, d
    out = mesh.scene.scene.cast_rays(o3d.core.Tensor(rays), nthreads=1)
    th = out["t_hit"].numpy().astype(np.float64)
    n = out["primitive_normals"].numpy().astype(np.float64)
    cos = np.abs((n * d).sum(axis=1)) / np.linalg.norm(d, axis=1)
    return th, cos, n @ R.T


def _render(
    target: _Mesh,
    placed: tuple,
    occluder: tuple | None,
    pose: np.ndarray,
    K_render: Intrinsics,
    win: tuple,
    stride: int = 1,
):
    """Return the frame window's depth, labels, incidence cosines and heights above the table.

    Also the count of the object's pixels were it alone.
    """
    v0, v1, u0, u1 = win
    xs = (np.arange(u0, u1, stride) - K_render.cx) / K_render.fx
    ys = (np.arange(v0, v1, stride) - K_render.cy) / K_render.fy
    dc = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], 1.0), axis=-1).reshape(-1, 3)
    Rwc, origin = pose[:3, :3], pose[:3, 3]
    dt = dc @ Rwc.T
    t_obj, c_obj, n_obj = _cast(target, placed[0], placed[1], origin, dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_tab = np.where(dt[:, 2] < 0, -origin[2] / dt[:, 2], np.inf)
    c_tab = np.abs(dt[:, 2]) / np.linalg.norm(dt, axis=1)
    depth, cos = t_tab.copy(), c_tab.copy()
    normals = np.broadcast_to([0.0, 0.0, 1.0], dt.shape)
    labels = np.where(np.isfinite(t_tab), _TABLE, 0)
    alone = np.isfinite(t_obj) & (t_obj < t_tab)
    hits = [(t_obj, c_obj, n_obj, _OBJECT)]
    if occluder is not None:
        hits.append((*_cast(occluder[0], *occluder[1], origin, dt), _OCCLUDER))
    for t_hit, c_hit, n_hit, lab in hits:
        closer = np.isfinite(t_hit) & (t_hit < depth)
        depth = np.where(closer, t_hit, depth)
        cos = np.where(closer, c_hit, cos)
        normals = np.where(closer[:, None], n_hit, normals)
        labels = np.where(closer, lab, labels)
    shape = (len(ys), len(xs))
    depth = np.where(np.isfinite(depth), depth, 0.0)
    return (
        depth.reshape(shape),
        labels.reshape(shape),
        cos.reshape(shape),
        int(alone.sum()),
        (origin[2] + depth * dt[:, 2]).reshape(shape),
        (normals @ Rwc).reshape(shape + (3,)),  # camera frame
    )


def _extract(depth, labels, K: Intrinsics, win, extract_params):
    from ..scene import extract_objects

    v0, v1, u0, u1 = win
    Kw = Intrinsics(K.fx, K.fy, K.cx - u0, K.cy - v0, u1 - u0, v1 - v0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        clouds = extract_objects(depth, labels, Kw, **extract_params)
    return next((c for c in clouds if c.instance_id == _OBJECT), None)


def _occlude(target, placed, poly, pose, K_render, win, meshes, rng, opts):
    """Return the render with an occluder hiding a share in ``hidden``, else the one nearest it.

    Returns ``(render, occluder, hidden, miss)``, ``miss`` how far the hidden
    share lies outside the range (0 inside it).
    """
    lo_h, hi_h = opts["hidden"]
    others = [n for n in opts["occluder_names"] if n != target.name] or [target.name]
    best = None
    for _ in range(_OCCLUDER_DRAWS):
        occ = meshes[others[int(rng.integers(len(others)))]]
        occluder = _place_occluder(occ, poly, pose, rng, opts["min_gap"])
        # the hidden share on every other pixel: a quarter of the rays
        coarse = _render(target, placed, occluder, pose, K_render, win, stride=2)
        hidden = 1.0 - int((coarse[1] == _OBJECT).sum()) / max(coarse[3], 1)
        miss = max(lo_h - hidden, hidden - hi_h, 0.0)
        if best is None or miss < best[2]:
            best = (occluder, hidden, miss)
        if miss == 0:
            break
    occluder = best[0]
    render = _render(target, placed, occluder, pose, K_render, win)
    hidden = 1.0 - int((render[1] == _OBJECT).sum()) / max(render[3], 1)
    return render, occluder, hidden, max(lo_h - hidden, hidden - hi_h, 0.0)


def _finish(render, K, K_render, pose, win, rng, opts):
    """Return the object's cloud of a rendered window: annotation band, sensor model, extraction.

    A sensor model with an ``apply_frame`` method (:class:`skslice.SensorModel`)
    gets the window's depth, labels, camera-frame normals and table plane; a
    :class:`~skslice.DepthNoise` the depth and the incidence angles.
    """
    depth, labels, cos, _, height, normals = render
    band = rng.uniform(*opts["label_band"])
    if band > 0:  # annotation stops short of the table
        labels = np.where((labels > _TABLE) & (height < band), _TABLE, labels)
    noise = opts["noise"]
    if hasattr(noise, "apply_frame"):
        from ..scene import TablePlane

        v0, v1, u0, u1 = win
        Kw = Intrinsics(
            K_render.fx, K_render.fy, K_render.cx - u0, K_render.cy - v0, u1 - u0, v1 - v0
        )
        h = float(pose[2, 3])
        plane = TablePlane(
            pose[2, :3].copy(),
            h,
            n_inliers=0,
            height=h,
            tilt=float(np.degrees(np.arccos(-pose[2, 2]))),
            rms=0.0,
        )
        depth, labels = noise.apply_frame(
            depth,
            labels,
            normals=normals,
            plane=plane,
            intrinsics=Kw,
            table_label=_TABLE,
            random_state=rng,
        )
    elif noise is not None:
        depth, keep = noise._apply(depth, depth > 0, cos, rng)
        labels = np.where(keep, labels, 0)
    return _extract(depth, labels, K, win, opts["extract_params"])


def _one_view(target: _Mesh, meshes: dict, rng: np.random.Generator, opts: dict):
    """One table view of ``target``: (cloud, info) or None when no draw gave a cloud.

    With an occluder, when no draw hides a share in the asked range, the draw
    closest to it is taken.
    """
    K = opts["intrinsics"]
    want_occluder = opts["occluders"] > 0 and rng.random() < opts["occluders"]
    fallback = None
    for _ in range(_ATTEMPTS):
        xy = rng.uniform(-1.0, 1.0, 2) * opts["position"]
        R, t, poly = target.place(rng, xy)
        pose = _camera(
            rng,
            opts["camera_height"],
            opts["camera_tilt"],
            opts["roll"],
            xy + rng.uniform(-1.0, 1.0, 2) * opts["position"],
        )
        scale = np.exp(rng.uniform(-1.0, 1.0) * opts["focal_jitter"])
        K_render = Intrinsics(K.fx * scale, K.fy * scale, K.cx, K.cy, K.width, K.height)
        win = _window(target.hull @ R.T + t, pose, K_render)
        if win is None:
            continue
        occluder, hidden, miss = None, 0.0, 0.0
        if want_occluder:
            render, occluder, hidden, miss = _occlude(
                target, (R, t), poly, pose, K_render, win, meshes, rng, opts
            )
        else:
            render = _render(target, (R, t), None, pose, K_render, win)
        info = {
            "pose": _homogeneous(R, t),
            "camera_pose": pose,
            "hidden_fraction": float(hidden),
            "occluder": None if occluder is None else occluder[0].name,
            "occluder_pose": None if occluder is None else _homogeneous(*occluder[1]),
            "focal_scale": float(scale),
        }
        if miss > 0:
            if fallback is None or miss < fallback[0]:
                fallback = (miss, render, win, info, K_render, pose)
            continue
        cloud = _finish(render, K, K_render, pose, win, rng, opts)
        if cloud is not None:
            return cloud, info
    if fallback is not None:
        _, render, win, info, K_render, pose = fallback
        cloud = _finish(render, K, K_render, pose, win, rng, opts)
        if cloud is not None:
            return cloud, info
    return None


def _homogeneous(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def _place_occluder(occ: _Mesh, target_poly: np.ndarray, pose: np.ndarray, rng, min_gap: float):
    """Return an occluder resting on the table between the target and the camera.

    Its footprint is slid towards the target's, along the direction to the
    camera (with a random sideways offset), until the gap between the two is
    ``min_gap`` plus up to 1 cm.
    """
    centre = target_poly.mean(axis=0)
    toward = pose[:2, 3] - centre
    toward /= max(np.linalg.norm(toward), 1e-9)
    side = np.array([-toward[1], toward[0]])
    r_t = float(np.linalg.norm(target_poly - centre, axis=1).max())
    R, t, poly = occ.place(rng, np.zeros(2))
    poly = poly - t[:2]
    r_o = float(np.linalg.norm(poly, axis=1).max())
    gap = min_gap + rng.uniform(0.0, 0.01)
    offset = side * r_t * rng.uniform(-0.5, 0.5)
    lo, hi = 0.0, r_t + r_o + gap + 1e-3
    for _ in range(9):  # the smallest reach at which the footprints are ``gap`` apart
        mid = (lo + hi) / 2
        if _separated(poly + centre + offset + toward * mid, target_poly, gap):
            hi = mid
        else:
            lo = mid
    xy = centre + offset + toward * hi
    return occ, (R, np.r_[xy, t[2]])


def _render_chunk(packed: tuple, name: str, index: np.ndarray, opts: dict, entropy: int) -> list:
    vertices, triangles, offsets, names, poses = packed
    cache: dict = {}

    def mesh(n: str) -> _Mesh:
        if n not in cache:
            i = names.index(n)
            (va, vb), (ta, tb) = offsets[i]
            cache[n] = _Mesh(n, vertices[va:vb], triangles[ta:tb], poses[i])
        return cache[n]

    class _Lazy(dict):
        def __missing__(self, key):
            return mesh(key)

    target, lazy = mesh(name), _Lazy()
    key = zlib.crc32(name.encode())
    out = []
    for i in index:
        rng = np.random.default_rng(np.random.SeedSequence([entropy, key, int(i)]))
        result = _one_view(target, lazy, rng, opts)
        if result is None:
            raise ValueError(
                f"mesh {name!r}: no table view {int(i)} with a cloud of at least "
                f"{opts['extract_params'].get('min_points', 50)} points in {_ATTEMPTS} draws "
                "(is the object too small to see from the camera's height, or the hidden "
                "range too narrow?)"
            )
        out.append(result)
    return out


def _pack(meshes: Mapping) -> tuple:
    """All meshes as two arrays and offsets (one memory-mapped transfer to the workers)."""
    names, vs, ts, offsets, poses = [], [], [], [], []
    nv = nt = 0
    for name, mesh in meshes.items():
        v, t = mesh_arrays(mesh, str(name))
        names.append(str(name))
        vs.append(v)
        ts.append(t)
        offsets.append(((nv, nv + len(v)), (nt, nt + len(t))))
        nv, nt = nv + len(v), nt + len(t)
        poses.append(resting_poses(mesh, name=str(name)))
    return np.concatenate(vs), np.concatenate(ts), offsets, names, poses


def make_table_views(
    meshes: Mapping | list,
    n_views: int = 162,
    *,
    occluders: float = 0.0,
    occluder_meshes: Mapping | None = None,
    hidden: tuple[float, float] = (0.1, 0.7),
    camera_height: float | tuple[float, float] = (0.95, 1.10),
    camera_tilt: float | tuple[float, float] = (25.0, 35.0),
    roll: float | tuple[float, float] = (-5.0, 5.0),
    position: float = 0.15,
    focal_jitter: float = 0.0,
    label_band: float | tuple[float, float] = 0.0,
    noise: DepthNoise | None = None,
    mirror: bool = True,
    view_sets: str | None = "viewpoint",
    min_gap: float = 0.005,
    extract_params: Mapping | None = None,
    intrinsics: Intrinsics | None = None,
    random_state: Any = None,
    n_jobs: int | None = None,
    progress: bool = True,
    return_info: bool = False,
) -> tuple:
    """Make training views as whole synthetic table-top frames, cut out as real frames are.

    For every view of every mesh: the mesh rests on a table plane in one of the
    stable poses of its convex hull (as
    :func:`~skslice.datasets.make_cluttered_scenes` places objects, drawn with their
    weights) at a random yaw, its footprint centred within ``position`` metres
    of the table origin; the camera stands ``camera_height`` metres above the
    table, its optical axis ``camera_tilt`` degrees from the table normal, at a
    random azimuth, rolled by ``roll`` degrees, aimed within ``position`` of
    the object. With probability ``occluders`` another mesh (of
    ``occluder_meshes``, else another of ``meshes``) rests on the table between
    the object and the camera, drawn until it hides a share of the object's
    pixels inside ``hidden``. Depth and labels (OCID's: 0 no depth, 2 table, 3
    the object, 4 the occluder) are raycast in a window around the object, the
    depth goes through ``noise``, and the object's cloud comes out of
    :func:`skslice.scene.extract_objects`: the cleaning, the occlusion boundary
    and the ``occluded`` flag are those of real frames. A draw whose cloud is
    too small for extraction is drawn again (at most 10 times).

    ``focal_jitter`` makes training robust to an unknown focal length: each
    view is rendered with the focal length scaled by ``exp(u * focal_jitter)``,
    ``u`` uniform in [-1, 1], and cut out with the nominal one, so that its
    cloud is stretched across the optical axis as a real cloud is when the
    assumed focal length is off by that factor.

    Parameters
    ----------
    meshes : dict of str to open3d TriangleMesh, or list of str
        The objects, in metres, keyed by label; a list of names loads those
        bundled meshes.
    n_views : int, default=162
        Views per mesh (162 is the number of viewpoints of the 20 degree
        viewpoint grid).
    occluders : float, default=0.0
        Share of the views (a probability per view) with an occluder in front.
    occluder_meshes : dict of str to open3d TriangleMesh, default=None
        The occluders; None: the other meshes of ``meshes`` (the mesh itself
        when it is the only one).
    hidden : (float, float), default=(0.1, 0.7)
        Range of the share of the object's pixels an occluder must hide.
    camera_height : float or (float, float), default=(0.95, 1.10)
        Camera height above the table, metres (the dev OCID frames: 1.035).
    camera_tilt : float or (float, float), default=(25.0, 35.0)
        Angle between the optical axis and the table normal, degrees (the dev
        OCID frames: 29).
    roll : float or (float, float), default=(-5.0, 5.0)
        Roll of the camera about its optical axis, degrees.
    position : float, default=0.15
        Half-width (metres) of the square the object's footprint centre is
        drawn in, and of the aim point's offset from it.
    focal_jitter : float, default=0.0
        Log-range of the focal length scale (0.03: within about ±3 %).
    label_band : float or (float, float), default=0.0
        The annotation of real frames stops short of the table: object pixels
        less than this many metres above the table (drawn per view from the
        range) are labelled table. 0: none.
    noise : SensorModel or DepthNoise, default=None
        Sensor model applied to the rendered frame: a ``SensorModel``
        (anything with an ``apply_frame`` method) gets depth, labels, surface
        normals and the table plane; a :class:`~skslice.DepthNoise` the depth
        and the incidence angles. Pixels that lose their reading get label 0.
        None: exact depth.
    mirror : bool, default=True
        Emit each view four times with ``mirror`` = 0, 1, 2, 3.
    view_sets : {"viewpoint"} or None, default="viewpoint"
        "viewpoint": each view's ``view_set`` by the authors' azimuth-elevation
        rule (:func:`skslice.viewpoint_view_sets`) of the camera direction in
        the mesh frame; None leaves it None.
    min_gap : float, default=0.005
        Smallest distance between the occluder's and the object's footprints.
    extract_params : dict, default=None
        Keyword arguments of :func:`skslice.scene.extract_objects`.
    intrinsics : Intrinsics, default=None
        The camera; None: OCID's (640x480, fx = fy = 570.3).
    random_state : int, numpy Generator or None
        Seed. Each view draws from its own stream, derived from the seed, the
        mesh's name and the view's index, so that the views do not depend on
        ``n_jobs`` nor on the other meshes given.
    n_jobs : int, default=None
        Processes for joblib (None: 1 unless a ``joblib.parallel_config``
        context says otherwise; -1: all cores). Results come in input order.
    progress : bool, default=True
        Show a tqdm progress bar.
    return_info : bool, default=False
        Also return, per view (before mirroring), a dict with ``pose`` (mesh
        to table frame, 4x4; table top at z = 0), ``camera_pose`` (camera to
        table frame), ``hidden_fraction`` (share of the object's pixels the
        occluder hides), ``occluder`` and ``occluder_pose`` (None without one)
        and ``focal_scale``.

    Returns
    -------
    X : list of ObjectCloud
        Camera-frame clouds, mesh by mesh, view by view, then mirror.
    y : ndarray of str
        The mesh name of each view.
    info : list of dict
        Only with ``return_info``.

    Raises
    ------
    ValueError
        For invalid options, an invalid mesh, or a mesh of which no draw
        gives a cloud extraction keeps.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_table_views
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> X, y, info = make_table_views(meshes, 3, occluders=1.0, mirror=False,
    ...                               random_state=0, progress=False, return_info=True)
    >>> len(X), sorted(set(y.tolist())), info[0]["occluder"]
    (6, ['box', 'can'], 'can')
    >>> all(0.1 <= i["hidden_fraction"] <= 0.7 for i in info)
    True
    """
    from joblib import delayed

    from ._training import run_render_tasks

    meshes = _as_meshes(meshes, "meshes")
    if occluder_meshes is not None:
        occluder_meshes = _as_meshes(occluder_meshes, "occluder_meshes")
    amounts = {"occluders": occluders, "focal_jitter": focal_jitter, "position": position}
    K = _checked(n_views, {**amounts, "min_gap": min_gap}, view_sets, noise, intrinsics)
    opts = {
        "intrinsics": K,
        "occluders": float(occluders),
        "hidden": _pair(hidden, "hidden", 0.0, 1.0),
        "camera_height": _pair(camera_height, "camera_height", 0.1, 10.0),
        "camera_tilt": _pair(camera_tilt, "camera_tilt", 0.0, 75.0),
        "roll": _pair(roll, "roll", -180.0, 180.0),
        "position": float(position),
        "focal_jitter": float(focal_jitter),
        "label_band": _pair(label_band, "label_band", 0.0, 0.2),
        "noise": noise,
        "min_gap": float(min_gap),
        "extract_params": dict(extract_params or {}),
    }
    everything = dict(meshes)
    if occluder_meshes is not None:
        everything.update({k: v for k, v in occluder_meshes.items() if k not in meshes})
    opts["occluder_names"] = [str(n) for n in (occluder_meshes or meshes)]
    packed = _pack(everything)
    entropy = seed_entropy(random_state)
    n_views = int(n_views)
    tasks = [
        (len(idx), delayed(_render_chunk)(packed, str(name), idx, opts, entropy))
        for name in meshes
        for idx in np.array_split(np.arange(n_views), -(-n_views // CHUNK_SIZE))
    ]
    results = run_render_tasks(
        tasks,
        parallel_workers(n_jobs),
        n_jobs,
        progress,
        n_views * len(meshes),
        desc="table views",
    )
    clouds = [c for c, _ in results]
    info = [i for _, i in results]
    if view_sets == "viewpoint":
        clouds = [c._evolve(view_set=_view_set(i)) for c, i in zip(clouds, info)]
    names = np.repeat(np.array([str(n) for n in meshes]), n_views)
    if mirror:
        clouds = [c._evolve(mirror=k) for c in clouds for k in range(4)]
        names = np.repeat(names, 4)
    return (clouds, names, info) if return_info else (clouds, names)


def _checked(n_views, amounts: dict, view_sets, noise, intrinsics) -> Intrinsics:
    """Check the options of :func:`make_table_views`; return the camera."""
    if isinstance(n_views, bool) or not isinstance(n_views, numbers.Integral) or n_views < 1:
        raise ValueError(f"n_views must be a positive integer, got {n_views!r}")
    highest = {"occluders": 1.0, "focal_jitter": 0.5, "position": 1.0, "min_gap": 1.0}
    for label, value in amounts.items():
        hi = highest[label]
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 <= value <= hi:
            raise ValueError(f"{label} must be a number in [0, {hi:g}], got {value!r}")
    if view_sets not in ("viewpoint", None):
        raise ValueError(f"view_sets must be 'viewpoint' or None, got {view_sets!r}")
    if noise is not None and not (isinstance(noise, DepthNoise) or hasattr(noise, "apply_frame")):
        raise TypeError(
            f"noise must be a DepthNoise, a SensorModel or None, got {type(noise).__name__}"
        )
    K = Intrinsics.ocid() if intrinsics is None else intrinsics
    if not isinstance(K, Intrinsics):
        raise TypeError(f"intrinsics must be an skslice.Intrinsics, got {type(K).__name__}")
    return K


def _view_set(info: dict):
    """Return the view set(s) of the camera direction seen from the mesh (its frame, z up)."""
    T = info["pose"]
    cam = info["camera_pose"][:3, 3]
    d = T[:3, :3].T @ (cam - T[:3, 3])
    elevation = np.degrees(np.arccos(np.clip(d[2] / np.linalg.norm(d), -1.0, 1.0)))
    azimuth = np.degrees(np.arctan2(d[1], d[0])) % 360.0
    row = view_set_masks(np.array([azimuth]), np.array([elevation]))[0]
    sets = tuple(n for n, keep in zip(VIEW_SET_NAMES, row) if keep)
    return sets[0] if len(sets) == 1 else sets


def _as_meshes(meshes: Any, label: str) -> dict:
    if isinstance(meshes, (list, tuple)) and all(isinstance(m, str) for m in meshes):
        from ._meshes import load_meshes

        meshes = load_meshes(list(meshes))
    if not isinstance(meshes, Mapping):
        raise TypeError(
            f"{label} must be a dict of name -> open3d TriangleMesh (as load_meshes returns) "
            f"or a list of bundled mesh names, got {type(meshes).__name__}"
        )
    if not meshes:
        raise ValueError(f"{label} is empty")
    return dict(meshes)
