"""Synthetic cluttered table-top scenes like OCID's, with ground truth."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation
from sklearn.utils import check_random_state

from .._camera import Intrinsics
from .._labels import BACKGROUND_LABEL, FIRST_OBJECT_LABEL, TABLE_IGNORE, TABLE_LABEL
from .._mesh import mesh_arrays

__all__ = ["Scene", "SceneObject", "make_cluttered_scenes", "resting_poses"]


@dataclass(frozen=True)
class SceneObject:
    """Ground truth of one object of a synthetic scene.

    Parameters
    ----------
    label_id : int
        Its instance id in the scene's ``labels``.
    name : str
        The key of its mesh.
    pose : ndarray of shape (4, 4)
        Mesh frame to camera frame (metres; camera looking along +z).
    hidden_fraction : float
        ``1 - visible_pixels / full_pixels``: the share of the object hidden by
        other objects or cut off by the image border.
    visible_pixels : int
        Pixels of the object in the scene (in the clean rendering, before noise).
    full_pixels : int
        Pixels it would cover if it were alone, on an image without borders.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04)
    >>> K = Intrinsics(fx=80.0, fy=80.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> scene, = make_cluttered_scenes({"box": box}, 1, n_objects=1, random_state=0,
    ...                                intrinsics=K)
    >>> obj = scene.objects[0]
    >>> obj.label_id, obj.name, obj.pose.shape, 0.0 <= obj.hidden_fraction <= 1.0
    (3, 'box', (4, 4), True)
    """

    label_id: int
    name: str
    pose: np.ndarray = field(repr=False)
    hidden_fraction: float
    visible_pixels: int
    full_pixels: int


@dataclass(frozen=True, eq=False)
class Scene:
    """A synthetic frame under OCID's conventions, and its ground truth.

    Parameters
    ----------
    depth : ndarray of shape (height, width), uint16
        Millimetres along the optical axis, 0 = no reading.
    labels : ndarray of shape (height, width), uint16
        0 no depth, 1 background (the floor beyond the table), 2 table, objects
        from 3.
    rgb : ndarray of shape (height, width, 3), uint8, or None
        Flat-coloured Lambertian shading, when asked for.
    intrinsics : Intrinsics
        The camera.
    objects : tuple of SceneObject
        Ground truth, one per placed object (an object entirely out of view has
        ``visible_pixels == 0``).
    camera_pose : ndarray of shape (4, 4)
        Camera frame to table frame (table top at z = 0, z up).
    ignore : tuple of int, default=(0, 1, 2)
        The label ids that are not objects.

    Examples
    --------
    >>> import numpy as np, open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04)
    >>> K = Intrinsics(fx=80.0, fy=80.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> scene, = make_cluttered_scenes({"box": box}, 1, n_objects=1, random_state=0,
    ...                                intrinsics=K)
    >>> scene.depth.shape, scene.depth.dtype, sorted(np.unique(scene.labels).tolist())
    ((60, 80), dtype('uint16'), [1, 2, 3])
    >>> 0.95 <= scene.camera_height <= 1.10, 25.0 <= scene.camera_tilt <= 35.0
    (True, True)
    """

    depth: np.ndarray = field(repr=False)
    labels: np.ndarray = field(repr=False)
    rgb: np.ndarray | None = field(repr=False)
    intrinsics: Intrinsics
    objects: tuple
    camera_pose: np.ndarray = field(repr=False)
    ignore: tuple = TABLE_IGNORE

    @property
    def camera_height(self) -> float:
        """Distance of the camera above the table plane, metres."""
        return float(self.camera_pose[2, 3])

    @property
    def camera_tilt(self) -> float:
        """Angle between the optical axis and the table normal, degrees."""
        return float(np.degrees(np.arccos(np.clip(-self.camera_pose[2, 2], -1.0, 1.0))))


# -- meshes and their resting poses ------------------------------------------------------------
def _mesh_arrays(mesh: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~skslice._mesh.mesh_arrays`, and at least 4 vertices and triangles (a solid)."""
    v, t = mesh_arrays(mesh, name)
    if v.shape[0] < 4 or t.shape[0] < 4:
        raise ValueError(
            f"mesh {name!r} has {v.shape[0]} vertices and {t.shape[0]} triangles; "
            "a solid needs at least 4 of each"
        )
    return v, t.astype(np.int64)


def _hull_centroid(hull: ConvexHull) -> np.ndarray:
    """Centre of mass of the solid convex hull (uniform density)."""
    pts = hull.points
    ref = pts[hull.vertices].mean(axis=0)
    tri = pts[hull.simplices]
    vol = (
        np.abs(np.einsum("ij,ij->i", tri[:, 0] - ref, np.cross(tri[:, 1] - ref, tri[:, 2] - ref)))
        / 6.0
    )
    cen = (tri.sum(axis=1) + ref) / 4.0
    return (vol[:, None] * cen).sum(axis=0) / vol.sum()


def resting_poses(
    mesh: Any, *, angle_tol: float = 5.0, name: str = "mesh"
) -> list[tuple[np.ndarray, float]]:
    """Stable resting poses of a mesh on a plane, from the faces of its convex hull.

    Hull facets whose normals agree within ``angle_tol`` degrees form one
    candidate face. A face is stable when the projection of the hull's centre
    of mass falls strictly inside the convex hull of the contact points (hull
    vertices within 2 mm, or 1 % of the mesh's size, of the face's plane). The
    weight of a pose is the area of its face (large faces are landed on more
    often) — a drop-simulation-free heuristic.

    Parameters
    ----------
    mesh : open3d.geometry.TriangleMesh
        The mesh.
    angle_tol : float, default=5.0
        Normal tolerance for merging hull facets into one face, degrees.
    name : str, default="mesh"
        The mesh's name, for error messages.

    Returns
    -------
    poses : list of (ndarray of shape (3, 3), float)
        Rotations that put each stable face down (its outward normal along -z),
        with normalised weights, heaviest first.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets._scenes import resting_poses
    >>> box = o3d.geometry.TriangleMesh.create_box(0.2, 0.1, 0.05)
    >>> poses = resting_poses(box)
    >>> len(poses), round(sum(w for _, w in poses), 6)
    (6, 1.0)
    """
    v, _ = _mesh_arrays(mesh, name)
    try:
        hull = ConvexHull(v)
    except QhullError as exc:
        raise ValueError(f"mesh {name!r} is flat or degenerate: {exc}".split("\n")[0]) from None
    com = _hull_centroid(hull)
    hv = v[hull.vertices]
    size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    tri = v[hull.simplices]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    normals = hull.equations[:, :3]
    cos_tol = np.cos(np.radians(angle_tol))
    # facets by decreasing area join the first group whose mean normal is within angle_tol
    sums = np.zeros((len(areas), 3))  # area-weighted normal sums of the groups
    units = np.zeros((len(areas), 3))  # their directions
    group_area = np.zeros(len(areas))
    n_groups = 0
    for i in np.argsort(-areas):
        n = normals[i]
        close = np.nonzero(units[:n_groups] @ n > cos_tol)[0]
        g = close[0] if close.size else n_groups
        n_groups += not close.size
        sums[g] += areas[i] * n
        units[g] = sums[g] / np.linalg.norm(sums[g])
        group_area[g] += areas[i]
    groups = list(zip(sums[:n_groups], group_area[:n_groups]))
    tol = max(0.002, 0.01 * size)
    poses = []
    for nsum, area in groups:
        n = nsum / np.linalg.norm(nsum)
        h = hv @ n
        contact = hv[h >= h.max() - tol]
        if contact.shape[0] < 3:
            continue
        e1 = np.cross(n, [1.0, 0.0, 0.0])
        if np.linalg.norm(e1) < 0.1:
            e1 = np.cross(n, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        c2 = np.stack([contact @ e1, contact @ e2], axis=1)
        try:
            chull = ConvexHull(c2)
        except QhullError:
            continue
        p = np.array([com @ e1, com @ e2])
        if np.all(chull.equations[:, :2] @ p + chull.equations[:, 2] < -1e-4):
            rot, _ = Rotation.align_vectors([[0.0, 0.0, -1.0]], [n])
            poses.append((rot.as_matrix(), float(area)))
    if not poses:  # nothing stable found (odd mesh): rest it on its own base
        poses = [(np.eye(3), 1.0)]
    total = sum(w for _, w in poses)
    poses = [(r, w / total) for r, w in poses]
    poses.sort(key=lambda rw: -rw[1])
    return poses


# -- placement ---------------------------------------------------------------------------------
def _polygon(xy: np.ndarray) -> np.ndarray:
    hull = ConvexHull(xy)
    return xy[hull.vertices]


def _separated(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Whether convex polygons ``a`` and ``b`` are at least ``gap`` apart (separating axes)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        axes = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        pa, pb = a @ axes.T, b @ axes.T
        sep = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
        if np.any(sep >= gap):
            return True
    return False


def _look_at(position: np.ndarray, forward: np.ndarray, roll: float) -> np.ndarray:
    f = forward / np.linalg.norm(forward)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, y, f], axis=1)
    pose[:3, 3] = position
    return pose


def _n_range(n_objects: Any) -> tuple[int, int]:
    if isinstance(n_objects, (int, np.integer)):
        lo = hi = int(n_objects)
    else:
        try:
            lo, hi = (int(x) for x in n_objects)
        except (TypeError, ValueError):
            raise TypeError(
                f"n_objects must be an int or a (min, max) pair, got {n_objects!r}"
            ) from None
    if lo < 1 or hi < lo:
        raise ValueError(f"n_objects must satisfy 1 <= min <= max, got {n_objects!r}")
    return lo, hi


@dataclass(frozen=True, eq=False)
class _Solid:
    """A mesh ready for placing: vertices, triangles, convex-hull vertices, resting poses."""

    vertices: np.ndarray
    triangles: np.ndarray
    hull: np.ndarray
    poses: list


@dataclass(frozen=True, eq=False)
class _Placed:
    """An object on the table: its rotation, footprint and mesh-to-table translation."""

    name: str
    rotation: np.ndarray
    position: np.ndarray  # (x, y, 0): the footprint's centre on the table
    footprint: np.ndarray  # the convex footprint polygon on the table
    radius: float
    translation: np.ndarray

    def vertices(self, solid: _Solid) -> np.ndarray:
        """Return the mesh's vertices in the table frame, float32."""
        return (solid.vertices @ self.rotation.T + self.translation).astype(np.float32)


@dataclass(frozen=True, eq=False)
class _Raycast:
    """What the camera sees: hit distance, geometry id and normal per pixel."""

    t_hit: np.ndarray
    geometry: np.ndarray
    normals: np.ndarray
    directions: np.ndarray
    object_vertices: list


def _solids(meshes: dict, names: list) -> dict:
    out = {}
    for nm in names:
        v, t = _mesh_arrays(meshes[nm], nm)
        out[nm] = _Solid(
            v, t.astype(np.uint32), v[ConvexHull(v).vertices], resting_poses(meshes[nm], name=nm)
        )
    return out


def _find_spot(rng, placed: list, footprint: np.ndarray, radius: float, min_gap: float):
    """Return the feasible spot nearest the cluster's centre, among random spots near objects."""
    centre = np.mean([p.position[:2] for p in placed], axis=0)
    for attempt in range(20):
        j = rng.randint(len(placed))
        ang = rng.uniform(0, 2 * np.pi, 64)
        reach = (placed[j].radius + radius) * rng.uniform(0.3, 1.0, 64) * (1 + 0.25 * attempt)
        cand = placed[j].position[:2] + reach[:, None] * np.stack(
            [np.cos(ang), np.sin(ang)], axis=1
        )
        order = np.argsort(np.linalg.norm(cand - centre, axis=1))
        for c in cand[order]:
            if all(_separated(footprint + c, p.footprint, min_gap) for p in placed):
                return c
    return None


def _place_objects(rng, chosen: list, solids: dict, min_gap: float) -> list[_Placed]:
    """Each object in a random resting pose and yaw, packed around those already placed."""
    placed: list[_Placed] = []
    for nm in chosen:
        solid = solids[nm]
        k = rng.choice(len(solid.poses), p=[wt for _, wt in solid.poses])
        yaw = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix()
        R = yaw @ solid.poses[k][0]
        hv = solid.hull @ R.T
        base = np.array([*(hv[:, :2].min(axis=0) + hv[:, :2].max(axis=0)) / 2, hv[:, 2].min()])
        poly0 = _polygon(hv[:, :2] - base[:2])
        radius = float(np.linalg.norm(poly0, axis=1).max())
        if not placed:
            pos = rng.uniform(-0.02, 0.02, 2)
        else:
            pos = _find_spot(rng, placed, poly0, radius, min_gap)
            if pos is None:
                continue
        position = np.array([pos[0], pos[1], 0.0])
        placed.append(_Placed(str(nm), R, position, poly0 + pos, radius, position - base))
    return placed


def _camera(rng, placed: list, camera_height, camera_tilt) -> tuple[np.ndarray, np.ndarray]:
    """Return the cluster's centre and a camera pose looking at it (camera to table frame)."""
    cluster = np.mean([p.position for p in placed], axis=0)
    target = cluster + np.r_[rng.uniform(-0.03, 0.03, 2), 0.0]
    tilt = np.radians(rng.uniform(*camera_tilt))
    height = rng.uniform(*camera_height)
    az = rng.uniform(0, 2 * np.pi)
    roll = np.radians(rng.uniform(-5, 5))
    fwd = np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
    cam = target - fwd * height / np.cos(tilt)
    return cluster, _look_at(cam, fwd, roll)


def _raycast(rng, placed, solids, cluster, cam_pose, rays_cam, shape) -> _Raycast:
    """One raycasting scene of the objects, a finite table and the floor, seen by the camera."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    obj_v = []
    for p in placed:
        vw = p.vertices(solids[p.name])
        obj_v.append(vw)
        scene.add_triangles(o3d.core.Tensor(vw), o3d.core.Tensor(solids[p.name].triangles))
    tw, td = rng.uniform(1.0, 1.4), rng.uniform(0.8, 1.0)
    tc = cluster[:2] + rng.uniform(-0.1, 0.1, 2)
    tyaw = rng.uniform(0, np.pi)
    ex = np.array([np.cos(tyaw), np.sin(tyaw)]) * tw / 2
    ey = np.array([-np.sin(tyaw), np.cos(tyaw)]) * td / 2
    corners = np.array([tc - ex - ey, tc + ex - ey, tc + ex + ey, tc - ex + ey])
    quad = o3d.core.Tensor(np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32))
    scene.add_triangles(o3d.core.Tensor(np.c_[corners, np.zeros(4)].astype(np.float32)), quad)
    fl = np.array([[-10, -10, -0.75], [10, -10, -0.75], [10, 10, -0.75], [-10, 10, -0.75]])
    scene.add_triangles(o3d.core.Tensor((fl + np.r_[cluster[:2], 0]).astype(np.float32)), quad)
    Rwc, cpos = cam_pose[:3, :3], cam_pose[:3, 3]
    dirs = rays_cam @ Rwc.T
    rays = np.concatenate([np.broadcast_to(cpos, dirs.shape), dirs], axis=1)
    hit = scene.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))
    h, w = shape
    return _Raycast(
        t_hit=hit["t_hit"].numpy().reshape(h, w).astype(np.float64),
        geometry=hit["geometry_ids"].numpy().reshape(h, w).astype(np.int64),
        normals=hit["primitive_normals"].numpy().reshape(h, w, 3),
        directions=dirs.reshape(h, w, 3),
        object_vertices=obj_v,
    )


def _depth_and_labels(rng, cast: _Raycast, n_obj: int, noise, cam_pose, K):
    """Depth (uint16 mm), labels, the clean labels, and the pixels with a reading."""
    th = cast.t_hit
    ok = np.isfinite(th) & (th > 0) & (th < 60.0)
    lut = np.r_[
        np.arange(FIRST_OBJECT_LABEL, FIRST_OBJECT_LABEL + n_obj), TABLE_LABEL, BACKGROUND_LABEL
    ]
    labels = np.zeros(th.shape, dtype=np.uint16)
    labels[ok] = lut[cast.geometry[ok]]
    clean_labels = labels
    if hasattr(noise, "apply_frame"):  # a SensorModel: the objects' pixels, with the table plane
        th, labels = _sensor_frame(noise, th, ok, labels, cast, cam_pose, K, rng)
        ok = th > 0
    elif noise is not None:
        normals_cam = cast.normals @ cam_pose[:3, :3]
        th, ok = noise(
            np.where(ok, th, 0.0),
            ok,
            normals=normals_cam,
            intrinsics=K,
            random_state=int(rng.randint(2**31 - 1)),
        )
        labels = np.where(ok, labels, 0).astype(np.uint16)
    depth = np.zeros(th.shape, dtype=np.uint16)
    depth[ok] = np.clip(np.round(th[ok] * 1000.0), 1, 65535).astype(np.uint16)
    labels[ok & (depth == 0)] = 0
    return depth, labels, clean_labels, ok


def _sensor_frame(model, th, ok, labels, cast: _Raycast, cam_pose, K, rng):
    """Depth (metres) and labels of the frame through a sensor model (``apply_frame``)."""
    from ..scene import TablePlane

    h = float(cam_pose[2, 3])
    plane = TablePlane(
        cam_pose[2, :3].copy(),  # the table's normal in the camera frame
        h,
        n_inliers=0,
        height=h,
        tilt=float(np.degrees(np.arccos(np.clip(-cam_pose[2, 2], -1.0, 1.0)))),
        rms=0.0,
    )
    depth, out = model.apply_frame(
        np.where(ok, th, 0.0),
        labels.astype(np.int64),
        normals=cast.normals @ cam_pose[:3, :3],
        plane=plane,
        intrinsics=K,
        ignore=(0, BACKGROUND_LABEL, TABLE_LABEL),
        table_label=TABLE_LABEL,
        random_state=int(rng.randint(2**31 - 1)),
    )
    return depth, out.astype(np.uint16)


def _shade(cast: _Raycast, labels: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Flat-coloured Lambertian shading, one colour per label."""
    d = cast.directions / np.linalg.norm(cast.directions, axis=2, keepdims=True)
    shade = np.where(ok, 0.3 + 0.7 * np.abs((cast.normals * d).sum(axis=2)), 0.0)
    palette = np.array(
        [[0, 0, 0], [90, 90, 110], [170, 150, 120]]
        + [
            [(53 * i) % 200 + 55, (97 * i) % 200 + 55, (151 * i) % 200 + 55] for i in range(3, 256)
        ],
        dtype=np.float64,
    )
    return (palette[np.minimum(labels, 255)] * shade[:, :, None]).astype(np.uint8)


def _full_pixels(vertices, triangles, cam_pose, Kp: Intrinsics, rays_pad) -> int:
    """Pixels an object covers alone, on the padded image."""
    import open3d as o3d

    Rwc, cpos = cam_pose[:3, :3], cam_pose[:3, 3]
    pc = (vertices - cpos) @ Rwc  # camera frame
    if not np.all(pc[:, 2] > 1e-3):
        return 0
    uv = Kp.project(pc)
    u0, v0 = np.floor(uv.min(axis=0)).astype(int) - 1
    u1, v1 = np.ceil(uv.max(axis=0)).astype(int) + 1
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, Kp.width - 1), min(v1, Kp.height - 1)
    if u1 < u0 or v1 < v0:
        return 0
    idx = (np.arange(v0, v1 + 1)[:, None] * Kp.width + np.arange(u0, u1 + 1)[None, :]).ravel()
    d = rays_pad[idx] @ Rwc.T
    alone = o3d.t.geometry.RaycastingScene()
    alone.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(triangles))
    r = np.concatenate([np.broadcast_to(cpos, d.shape), d], axis=1)
    ta = alone.cast_rays(o3d.core.Tensor(r.astype(np.float32)))["t_hit"].numpy()
    return int(np.isfinite(ta).sum())


def _ground_truth(placed, solids, cast, clean_labels, cam_pose, Kp, rays_pad) -> tuple:
    """One SceneObject per placed object: pose, hidden fraction, visible and full pixels."""
    Tcw = np.linalg.inv(cam_pose)
    objs = []
    for k, p in enumerate(placed):
        lid = FIRST_OBJECT_LABEL + k
        visible = int((clean_labels == lid).sum())
        full = _full_pixels(
            cast.object_vertices[k], solids[p.name].triangles, cam_pose, Kp, rays_pad
        )
        full = max(full, visible)
        hidden = 1.0 - visible / full if full > 0 else 1.0
        Two = np.eye(4)
        Two[:3, :3], Two[:3, 3] = p.rotation, p.translation
        objs.append(
            SceneObject(
                label_id=lid,
                name=p.name,
                pose=Tcw @ Two,
                hidden_fraction=float(hidden),
                visible_pixels=visible,
                full_pixels=full,
            )
        )
    return tuple(objs)


def _check_scene_args(meshes, n_scenes, noise, intrinsics, camera_height, camera_tilt):
    from .._noise import DepthNoise
    from .._sensor import SensorModel

    if noise is not None and not isinstance(noise, (DepthNoise, SensorModel)):
        raise TypeError(
            f"noise must be a skslice.DepthNoise, a skslice.SensorModel or None, got {noise!r}"
        )
    if not isinstance(meshes, dict) or not meshes:
        raise TypeError("meshes must be a non-empty dict of name -> open3d TriangleMesh")
    if int(n_scenes) != n_scenes or n_scenes < 0:
        raise ValueError(f"n_scenes must be a non-negative integer, got {n_scenes!r}")
    if intrinsics is None:
        intrinsics = Intrinsics.ocid()
    if not isinstance(intrinsics, Intrinsics):
        raise TypeError(f"intrinsics must be a skslice.Intrinsics or None, got {intrinsics!r}")
    for nm, rng_ in (("camera_height", camera_height), ("camera_tilt", camera_tilt)):
        a, b = rng_
        if not (0 <= a <= b):
            raise ValueError(f"{nm} must be a (min, max) range of non-negative numbers")
    if not camera_tilt[1] < 80:
        raise ValueError("camera_tilt must stay below 80 degrees to see the table")
    return intrinsics


def make_cluttered_scenes(
    meshes: dict,
    n_scenes: int,
    n_objects: int | tuple[int, int] = (2, 10),
    *,
    random_state: Any = None,
    intrinsics: Intrinsics | None = None,
    noise: Any = None,
    camera_height: tuple[float, float] = (0.95, 1.10),
    camera_tilt: tuple[float, float] = (25.0, 35.0),
    min_gap: float = 0.005,
    rgb: bool = False,
    pad: int = 200,
) -> list[Scene]:
    """Make synthetic table-top scenes like OCID's: depth, instance labels and ground truth.

    Each scene places ``n_objects`` meshes (distinct when there are enough) on a
    table top, each in a stable resting pose (:func:`resting_poses`: on any
    stable face of its convex hull, not only upright) with a random yaw, packed
    closely: every new object goes to the feasible spot, of 64 random spots
    around the objects already placed, nearest the cluster's centre, at least
    ``min_gap`` from every other footprint, so that objects hide each other.
    The camera looks at the cluster from ``camera_height`` metres above the
    table, its optical axis ``camera_tilt`` degrees from the table normal, at a
    random azimuth, with a roll of up to ±5° and the aim point jittered by up
    to 3 cm. Depth and labels come from one open3d raycasting scene holding all
    the meshes, a finite table (label 2) and a floor 0.75 m below it
    (label 1, "background"); rays that hit nothing get depth 0 and label 0.
    The hidden fraction of an object is ``1 - visible / alone``, where
    ``alone`` counts the pixels the object covers when rendered by itself on
    an image extended by ``pad`` pixels on every side (so that parts cut off by
    the image border count as hidden).

    Parameters
    ----------
    meshes : dict of str to open3d.geometry.TriangleMesh
        The objects, in metres.
    n_scenes : int
        Number of scenes.
    n_objects : int or (int, int), default=(2, 10)
        Objects per scene, or the inclusive range it is drawn from.
    random_state : int, RandomState or None, default=None
        Seed; the same seed and meshes give the same scenes.
    intrinsics : Intrinsics, default=None
        The camera; None means OCID's.
    noise : DepthNoise or SensorModel, default=None
        Sensor noise (:class:`skslice.DepthNoise`), applied to the rendered
        depth with the surfaces' normals; pixels it drops get depth 0 and
        label 0. A :class:`skslice.SensorModel` (the sensor and the annotation
        of real frames) acts on the objects' pixels only, with the surfaces'
        normals and the table plane: besides its drop-out and depth noise,
        pixels it erodes off a silhouette take the label of their nearest
        outside pixel and pixels of its table band the table's, keeping their
        depth. The ground truth (hidden fraction, visible pixels) describes
        the clean rendering: dropouts are not occlusion.
    camera_height : (float, float), default=(0.95, 1.10)
        Range of the camera's height above the table, metres.
    camera_tilt : (float, float), default=(25.0, 35.0)
        Range of the angle between optical axis and table normal, degrees.
    min_gap : float, default=0.005
        Smallest distance between two objects' footprints, metres.
    rgb : bool, default=False
        Also render a flat-shaded colour image.
    pad : int, default=200
        Border added around the image when counting an object's full pixels.

    Returns
    -------
    scenes : list of Scene
        ``n_scenes`` scenes, each with its depth (millimetres), labels (0 no depth,
        1 floor, 2 table, objects from 3), camera and one :class:`SceneObject` per placed
        object.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> K = Intrinsics(fx=120.0, fy=120.0, cx=79.5, cy=59.5, width=160, height=120)
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=0, intrinsics=K)
    >>> scene.depth.shape, sorted(o.label_id for o in scene.objects)
    ((120, 160), [3, 4])
    >>> 0.9 < scene.camera_height < 1.15
    True
    """
    K = _check_scene_args(meshes, n_scenes, noise, intrinsics, camera_height, camera_tilt)
    lo, hi = _n_range(n_objects)
    rng = check_random_state(random_state)
    names = sorted(meshes)
    solids = _solids(meshes, names)
    rays_cam = K.pixel_rays().reshape(-1, 3)
    Kp = Intrinsics(
        fx=K.fx,
        fy=K.fy,
        cx=K.cx + pad,
        cy=K.cy + pad,
        width=K.width + 2 * pad,
        height=K.height + 2 * pad,
    )
    rays_pad = Kp.pixel_rays().reshape(-1, 3)
    scenes = []
    for _ in range(int(n_scenes)):
        n = int(rng.randint(lo, hi + 1))
        chosen = list(rng.choice(names, n, replace=n > len(names)))
        placed = _place_objects(rng, chosen, solids, min_gap)
        cluster, cam_pose = _camera(rng, placed, camera_height, camera_tilt)
        cast = _raycast(rng, placed, solids, cluster, cam_pose, rays_cam, (K.height, K.width))
        depth, labels, clean_labels, ok = _depth_and_labels(
            rng, cast, len(placed), noise, cam_pose, K
        )
        image = _shade(cast, labels, ok) if rgb else None
        objects = _ground_truth(placed, solids, cast, clean_labels, cam_pose, Kp, rays_pad)
        scenes.append(
            Scene(
                depth=depth,
                labels=labels,
                rgb=image,
                intrinsics=K,
                objects=objects,
                camera_pose=cam_pose,
            )
        )
    return scenes
