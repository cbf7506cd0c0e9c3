"""Synthetic depth views of meshes, headless (open3d raycasting, no OpenGL).

The camera sits on a sphere around the centre of the mesh's axis-aligned
bounding box and looks at that centre. In the mesh frame (z up) the viewpoint
is given by

- ``elevation``: the polar angle from +z in degrees (0 = straight above,
  90 = side view, 180 = straight below; the authors use 10..170),
- ``azimuth``: the angle about z from +x towards +y in degrees,
- ``distance``: the radius of the sphere in metres.

The camera frame is the usual one: x right, y down, z forward (the optical
axis). "Down" in the image is the direction of increasing elevation on the
sphere, which at a side view is the mesh's -z. Rays are cast only through the
pixels inside the projection of the mesh's bounding box.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from ._camera import Intrinsics
from ._cloud import ObjectCloud
from ._mesh import MeshScene, mesh_name
from ._noise import DepthNoise
from ._random import as_generator
from ._sensor import SensorModel

__all__ = ["camera_pose", "render_view", "render_views", "view_cloud", "viewpoint_grid"]


# ---------------------------------------------------------------------------
# viewpoints
# ---------------------------------------------------------------------------
def _where(name: str | None, azimuth: float, elevation: float, distance: float) -> str:
    return (
        f"{mesh_name(name)} at azimuth {azimuth:g}, elevation {elevation:g}, "
        f"distance {distance:g} m"
    )


def _check_viewpoint(azimuth: Any, elevation: Any, distance: Any, name: str | None) -> tuple:
    for label, value in (("azimuth", azimuth), ("elevation", elevation), ("distance", distance)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"{mesh_name(name)}: {label} must be a number, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{mesh_name(name)}: {label} must be finite, got {value!r}")
    azimuth, elevation, distance = float(azimuth), float(elevation), float(distance)
    if not 0.0 <= elevation <= 180.0:
        raise ValueError(
            f"{mesh_name(name)}: elevation is the polar angle from +z and must lie in "
            f"[0, 180] degrees, got {elevation:g}"
        )
    if distance <= 0:
        raise ValueError(f"{mesh_name(name)}: distance must be positive, got {distance:g}")
    return azimuth, elevation, distance


def camera_pose(center: np.ndarray, azimuth: float, elevation: float, distance: float):
    """Camera position and world-to-camera rotation (rows: camera x, y, z axes)."""
    az, el = np.radians(azimuth), np.radians(elevation)
    se, ce, sa, ca = np.sin(el), np.cos(el), np.sin(az), np.cos(az)
    radial = np.array([se * ca, se * sa, ce])
    forward = -radial
    down = np.array([ce * ca, ce * sa, -se])  # d(radial)/d(elevation)
    right = np.array([-sa, ca, 0.0])  # down x forward
    return np.asarray(center, dtype=np.float64) + distance * radial, np.stack(
        [right, down, forward]
    )


def viewpoint_grid(
    azimuth_step: float = 5.0,
    elevation_step: float = 5.0,
    elevation_range: tuple[float, float] = (10.0, 170.0),
    offset: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """Return a grid of viewpoints on the sphere, as (azimuth, elevation) in degrees.

    Parameters
    ----------
    azimuth_step, elevation_step : float, default=5.0
        Grid steps in degrees. The authors use 5 degrees.
    elevation_range : (float, float), default=(10, 170)
        Smallest and largest elevation (polar angle from +z), both included
        when the step reaches them.
    offset : (float, float), default=(0, 0)
        Shift of the grid in (azimuth, elevation) degrees; e.g. ``(2.5, 2.5)``
        with 5 degree steps gives the held-out viewpoints halfway between the
        training ones. Elevations shifted past the range are left out.

    Returns
    -------
    viewpoints : ndarray of shape (n_views, 2)
        Rows ``(azimuth, elevation)``, azimuth in [0, 360), azimuth-major.

    Examples
    --------
    >>> from skslice import viewpoint_grid
    >>> viewpoint_grid().shape
    (2376, 2)
    >>> viewpoint_grid(90, 80)
    array([[  0.,  10.],
           [  0.,  90.],
           [  0., 170.],
           [ 90.,  10.],
           [ 90.,  90.],
           [ 90., 170.],
           [180.,  10.],
           [180.,  90.],
           [180., 170.],
           [270.,  10.],
           [270.,  90.],
           [270., 170.]])
    """
    for label, step in (("azimuth_step", azimuth_step), ("elevation_step", elevation_step)):
        if not isinstance(step, numbers.Real) or not np.isfinite(step) or step <= 0:
            raise ValueError(f"{label} must be a positive number of degrees, got {step!r}")
    try:
        lo, hi = (float(v) for v in elevation_range)
        da, de = (float(v) for v in offset)
    except (TypeError, ValueError):
        raise ValueError(
            f"elevation_range and offset must be pairs of numbers, got {elevation_range!r} "
            f"and {offset!r}"
        ) from None
    if not (0 <= lo <= hi <= 180):
        raise ValueError(
            f"elevation_range must satisfy 0 <= low <= high <= 180, got {elevation_range!r}"
        )
    if not (np.isfinite(da) and np.isfinite(de)):
        raise ValueError(f"offset must be finite, got {offset!r}")
    tol = 1e-9
    azimuths = np.arange(0.0, 360.0 - tol, float(azimuth_step))
    azimuths = np.unique(np.round(np.mod(azimuths + da, 360.0), 9))
    elevations = lo + de + np.arange(0.0, hi - lo + abs(de) + tol, float(elevation_step))
    elevations = elevations[(elevations >= lo - tol) & (elevations <= hi + tol)]
    if len(elevations) == 0:
        raise ValueError(
            f"no elevation of the grid lies in {elevation_range!r} with offset {de:g}"
        )
    az, el = np.meshgrid(azimuths, elevations, indexing="ij")
    return np.stack([az.ravel(), el.ravel()], axis=1)


# ---------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------
def _prepare_view(ms: MeshScene, view: tuple, K: Intrinsics):
    """Camera pose and the pixel window (v0, v1, u0, u1) that can see the mesh."""
    azimuth, elevation, distance = view
    pos, R = camera_pose(ms.center, azimuth, elevation, distance)
    if np.all(pos > ms.lo) and np.all(pos < ms.hi):
        raise ValueError(
            f"{_where(ms.name, *view)}: the camera is inside the mesh's bounding box "
            f"(extent {np.round(ms.hi - ms.lo, 4).tolist()} m); increase the distance"
        )
    cam = (ms.corners - pos) @ R.T
    z = cam[:, 2]
    if np.all(z > 1e-9):
        u = K.fx * cam[:, 0] / z + K.cx
        v = K.fy * cam[:, 1] / z + K.cy
        u0, u1 = int(np.floor(u.min())) - 1, int(np.ceil(u.max())) + 2
        v0, v1 = int(np.floor(v.min())) - 1, int(np.ceil(v.max())) + 2
        u0, v0 = max(u0, 0), max(v0, 0)
        u1, v1 = min(u1, K.width), min(v1, K.height)
    else:  # the bounding box reaches behind the camera: cast the whole image
        u0, u1, v0, v1 = 0, K.width, 0, K.height
    if u1 <= u0 or v1 <= v0:
        raise ValueError(
            f"{_where(ms.name, *view)}: the camera sees nothing (the mesh projects "
            "outside the image)"
        )
    return pos, R, (v0, v1, u0, u1)


def render_views(
    ms: MeshScene,
    views: list,
    K: Intrinsics,
    noise: DepthNoise | SensorModel | None = None,
    rngs: list | None = None,
    nthreads: int = 0,
    return_depth: bool = False,
    focal_scales: np.ndarray | None = None,
) -> list:
    """Render many views of one mesh with one ``cast_rays`` call.

    A :class:`SensorModel` as ``noise`` gets each pixel's incidence and its
    height above the mesh's base plane (the lowest z of the mesh frame: the
    table the object stands on). With ``focal_scales``, view ``i`` is rendered
    by a camera of focal lengths ``focal_scales[i]`` times ``K``'s and
    back-projected with ``K``: its cloud is stretched across the optical axis
    by that factor, as a real cloud is when the focal length assumed is off.

    Returns, per view, ``(points, boundary, window, depth_window, hit_window)``.
    """
    import open3d as o3d

    xs = (np.arange(K.width) - K.cx) / K.fx
    ys = (np.arange(K.height) - K.cy) / K.fy
    prepared, rays, pos_z = [], [], []
    for i, view in enumerate(views):
        Kr, xr, yr = K, xs, ys
        if focal_scales is not None and focal_scales[i] != 1:
            s = float(focal_scales[i])
            Kr = Intrinsics(K.fx * s, K.fy * s, K.cx, K.cy, K.width, K.height)
            xr = (np.arange(K.width) - K.cx) / Kr.fx
            yr = (np.arange(K.height) - K.cy) / Kr.fy
        pos, R, (v0, v1, u0, u1) = _prepare_view(ms, view, Kr)
        d = (xr[None, u0:u1, None] * R[0] + yr[v0:v1, None, None] * R[1] + R[2]).reshape(-1, 3)
        r = np.empty((len(d), 6), dtype=np.float32)
        r[:, :3] = pos
        r[:, 3:] = d
        rays.append(r)
        prepared.append((R, (v0, v1, u0, u1), len(d)))
        pos_z.append(float(pos[2]))
    sensor = isinstance(noise, SensorModel)
    need_normals = noise is not None and (sensor or noise.grazing_angle is not None)
    out = ms.scene.cast_rays(o3d.core.Tensor(np.concatenate(rays)), nthreads=nthreads)
    t_hit = out["t_hit"].numpy()
    normals = out["primitive_normals"].numpy() if need_normals else None
    results, start = [], 0
    for i, (view, (_, win, n)) in enumerate(zip(views, prepared)):
        v0, v1, u0, u1 = win
        t = t_hit[start : start + n].astype(np.float64).reshape(v1 - v0, u1 - u0)
        hit = np.isfinite(t)
        if not hit.any():
            raise ValueError(f"{_where(ms.name, *view)}: the camera sees nothing (no ray hits)")
        depth = np.where(hit, t, 0.0)
        if noise is not None:
            cos = None
            if need_normals:
                nw = normals[start : start + n].astype(np.float64)
                dw = rays[i][:, 3:].astype(np.float64)
                cos = np.abs((nw * dw).sum(1)) / np.linalg.norm(dw, axis=1)
                cos = cos.reshape(hit.shape)
            if sensor:
                dw = rays[i][:, 3:].astype(np.float64).reshape(hit.shape + (3,))
                height = pos_z[i] + depth * dw[..., 2] - ms.lo[2]
                depth, hit = noise.apply_view(depth, hit, cos, height, rngs[i])
            else:
                depth, hit = noise._apply(depth, hit, cos, rngs[i])
            if not hit.any():
                raise ValueError(f"{_where(ms.name, *view)}: the depth noise dropped every pixel")
        start += n
        vv, uu = np.nonzero(hit)
        z = depth[vv, uu]
        points = np.stack([xs[u0 + uu] * z, ys[v0 + vv] * z, z], axis=1)
        gu, gv = u0 + uu, v0 + vv
        boundary = (gu == 0) | (gu == K.width - 1) | (gv == 0) | (gv == K.height - 1)
        results.append((points, boundary, win, depth if return_depth else None, hit))
    return results


def view_cloud(points: np.ndarray, boundary: np.ndarray, **fields: Any) -> ObjectCloud:
    occluded = bool(boundary.any())
    return ObjectCloud(
        points,
        boundary=boundary if occluded else np.zeros(len(points), bool),
        occluded=occluded,
        **fields,
    )


def render_view(
    mesh: Any,
    azimuth: float,
    elevation: float,
    distance: float = 1.0,
    *,
    intrinsics: Intrinsics | None = None,
    noise: DepthNoise | SensorModel | None = None,
    random_state: Any = None,
    return_depth: bool = False,
    name: str | None = None,
) -> ObjectCloud | tuple[ObjectCloud, np.ndarray, np.ndarray]:
    """Render one depth view of a mesh and back-project it into an object cloud.

    Parameters
    ----------
    mesh : open3d.geometry.TriangleMesh or open3d.t.geometry.TriangleMesh
        The object, in metres, z up.
    azimuth : float
        Degrees about the mesh's z axis, from +x towards +y.
    elevation : float
        Polar angle from +z in degrees, in [0, 180]; 90 is a side view.
    distance : float, default=1.0
        Distance (metres) from the camera to the centre of the mesh's bounding box.
    intrinsics : Intrinsics, default=None
        The camera; None: OCID's (640x480, fx = fy = 570.3).
    noise : DepthNoise or SensorModel, default=None
        Sensor noise applied to the depth image; None: exact depth. A
        :class:`SensorModel` takes the plane of the mesh's lowest z as the
        table for its table band.
    random_state : int, numpy Generator or None
        Seed of the noise.
    return_depth : bool, default=False
        Also return the depth image and the hit mask.
    name : str, default=None
        The mesh's name, for error messages.

    Returns
    -------
    cloud : ObjectCloud
        The visible surface points in the camera frame (camera at the origin,
        +z forward, x right, y down), in row-major pixel order. ``boundary``
        marks points on the image border (a view that does not fit in the
        image is ``occluded``).
    depth : ndarray of shape (height, width)
        Only with ``return_depth``: depth along the optical axis, 0 = no hit.
    mask : ndarray of shape (height, width) of bool
        Only with ``return_depth``: the pixels that see the mesh.

    Raises
    ------
    ValueError
        For an invalid mesh or viewpoint, a camera inside the mesh's bounding
        box, or a view that sees nothing; the message names the mesh and the
        viewpoint.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice import render_view
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.1)
    >>> cloud = render_view(box, azimuth=0, elevation=90, distance=1.0)
    >>> round(float(cloud.points[:, 2].min()), 6)  # the front face: 1.0 - 0.05
    0.95
    """
    K = Intrinsics.ocid() if intrinsics is None else intrinsics
    if not isinstance(K, Intrinsics):
        raise TypeError(f"intrinsics must be an skslice.Intrinsics, got {type(K).__name__}")
    if noise is not None and not isinstance(noise, (DepthNoise, SensorModel)):
        raise TypeError(
            f"noise must be a DepthNoise, a SensorModel or None, got {type(noise).__name__}"
        )
    view = _check_viewpoint(azimuth, elevation, distance, name)
    ms = MeshScene.from_mesh(mesh, name)
    rngs = [as_generator(random_state)] if noise is not None else None
    points, boundary, win, depth_w, hit_w = render_views(
        ms, [view], K, noise, rngs, return_depth=return_depth
    )[0]
    cloud = view_cloud(points, boundary)
    if not return_depth:
        return cloud
    v0, v1, u0, u1 = win
    depth = np.zeros((K.height, K.width))
    mask = np.zeros((K.height, K.width), dtype=bool)
    depth[v0:v1, u0:u1] = depth_w
    mask[v0:v1, u0:u1] = hit_w
    return cloud, depth, mask
