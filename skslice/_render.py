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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._camera import Intrinsics
from ._cloud import ObjectCloud

__all__ = [
    "DepthNoise",
    "render_view",
    "viewpoint_grid",
    "viewpoint_view_sets",
]

#: Largest mesh extent (metres) accepted; larger meshes are probably in millimetres.
MAX_EXTENT = 2.0

#: The view sets of the authors' viewpoint rule, in this order.
VIEW_SET_NAMES = ("front", "side", "top")


# ---------------------------------------------------------------------------
# meshes
# ---------------------------------------------------------------------------
def _mesh_name(name: str | None) -> str:
    return "mesh" if name is None else f"mesh {name!r}"


def mesh_arrays(mesh: Any, name: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3)`` float64 and triangles ``(m, 3)`` int32 of a valid mesh.

    Accepts an ``open3d.geometry.TriangleMesh`` or an
    ``open3d.t.geometry.TriangleMesh``. Raises TypeError for anything else and
    ValueError for a mesh without triangles, with non-finite or out-of-range
    data, or larger than :data:`MAX_EXTENT` (probably in millimetres); every
    message names the mesh.
    """
    import open3d as o3d

    what = _mesh_name(name)
    if isinstance(mesh, o3d.geometry.TriangleMesh):
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        triangles = np.asarray(mesh.triangles)
    elif isinstance(mesh, o3d.t.geometry.TriangleMesh):
        if "positions" not in mesh.vertex or "indices" not in mesh.triangle:
            raise ValueError(f"{what} has no triangles")
        vertices = mesh.vertex.positions.numpy().astype(np.float64)
        triangles = mesh.triangle.indices.numpy()
    else:
        raise TypeError(
            f"{what} must be an open3d TriangleMesh (open3d.geometry.TriangleMesh or "
            f"open3d.t.geometry.TriangleMesh), got {type(mesh).__name__}"
        )
    triangles = np.asarray(triangles).reshape(-1, 3)
    if len(triangles) == 0:
        kind = "a point cloud?" if len(vertices) else "empty"
        raise ValueError(f"{what} has no triangles ({kind})")
    if not np.isfinite(vertices).all():
        raise ValueError(f"{what} has NaN or infinite vertex coordinates")
    if triangles.min() < 0 or triangles.max() >= len(vertices):
        raise ValueError(f"{what} has triangles referring to missing vertices")
    used = vertices[np.unique(triangles)]
    extent = used.max(axis=0) - used.min(axis=0)
    if not (extent > 0).any():
        raise ValueError(f"{what} is degenerate: all its vertices coincide")
    if extent.max() > MAX_EXTENT:
        raise ValueError(
            f"{what} has an extent of {extent.max():.4g} (over {MAX_EXTENT:g} m): it is "
            "probably in millimetres; meshes must be in metres (scale it by 0.001)"
        )
    return vertices, triangles.astype(np.int32)


class _MeshScene:
    """A raycasting scene of one mesh, with its bounding box."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray, name: str | None):
        import open3d as o3d

        used = vertices[np.unique(triangles)]
        self.lo, self.hi = used.min(axis=0), used.max(axis=0)
        self.center = (self.lo + self.hi) / 2
        self.corners = np.array(
            [[x, y, z] for x in (self.lo[0], self.hi[0]) for y in (self.lo[1], self.hi[1])
             for z in (self.lo[2], self.hi[2])]
        )
        self.name = name
        tmesh = o3d.t.geometry.TriangleMesh()
        tmesh.vertex.positions = o3d.core.Tensor(vertices.astype(np.float32))
        tmesh.triangle.indices = o3d.core.Tensor(triangles.astype(np.int32))
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(tmesh)

    @classmethod
    def from_mesh(cls, mesh: Any, name: str | None = None) -> _MeshScene:
        return cls(*mesh_arrays(mesh, name), name)


# ---------------------------------------------------------------------------
# viewpoints
# ---------------------------------------------------------------------------
def _where(name: str | None, azimuth: float, elevation: float, distance: float) -> str:
    return (
        f"{_mesh_name(name)} at azimuth {azimuth:g}, elevation {elevation:g}, "
        f"distance {distance:g} m"
    )


def _check_viewpoint(azimuth: Any, elevation: Any, distance: Any, name: str | None) -> tuple:
    for label, value in (("azimuth", azimuth), ("elevation", elevation), ("distance", distance)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"{_mesh_name(name)}: {label} must be a number, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{_mesh_name(name)}: {label} must be finite, got {value!r}")
    azimuth, elevation, distance = float(azimuth), float(elevation), float(distance)
    if not 0.0 <= elevation <= 180.0:
        raise ValueError(
            f"{_mesh_name(name)}: elevation is the polar angle from +z and must lie in "
            f"[0, 180] degrees, got {elevation:g}"
        )
    if distance <= 0:
        raise ValueError(f"{_mesh_name(name)}: distance must be positive, got {distance:g}")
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
    """A grid of viewpoints on the sphere, as (azimuth, elevation) in degrees.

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


def _view_set_masks(azimuth: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """Boolean (n, 3) membership in (front, side, top) by the authors' rule."""
    az = np.mod(np.asarray(azimuth, dtype=np.float64), 360.0)
    el = np.asarray(elevation, dtype=np.float64)
    mid = (el >= 40) & (el <= 140)
    front = mid & ((az <= 50) | ((az >= 130) & (az <= 230)) | (az >= 310))
    side = mid & (((az >= 40) & (az <= 140)) | ((az >= 220) & (az <= 320)))
    top = (el <= 50) | (el >= 130)
    return np.stack([front, side, top], axis=-1)


def viewpoint_view_sets(azimuth: float, elevation: float) -> tuple[str, ...]:
    """The view sets a viewpoint belongs to, by the authors' azimuth-elevation rule.

    front: azimuth in [0, 50] or [130, 230] or [310, 360), elevation in [40, 140];
    side: azimuth in [40, 140] or [220, 320], elevation in [40, 140];
    top: elevation in [0, 50] or [130, 180]. These are the authors' closed
    intervals (smartslab/THOR; their grid stops at azimuth 355 and elevations
    10 and 170), extended to the full circle so that every viewpoint is in at
    least one set. The sets overlap near their borders.

    Parameters
    ----------
    azimuth, elevation : float
        Degrees, as in :func:`render_view`.

    Returns
    -------
    view_sets : tuple of str
        Names among ("front", "side", "top"), in that order.

    Examples
    --------
    >>> from skslice import viewpoint_view_sets
    >>> viewpoint_view_sets(0, 90), viewpoint_view_sets(90, 90), viewpoint_view_sets(0, 10)
    (('front',), ('side',), ('top',))
    >>> viewpoint_view_sets(45, 45)
    ('front', 'side', 'top')
    """
    if not np.isscalar(azimuth) or not np.isscalar(elevation):
        raise TypeError("azimuth and elevation must be single numbers")
    mask = _view_set_masks(np.array([azimuth]), np.array([elevation]))[0]
    return tuple(n for n, m in zip(VIEW_SET_NAMES, mask) if m)


# ---------------------------------------------------------------------------
# noise
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class DepthNoise:
    """A seeded noise model of a structured-light depth sensor (Kinect / Xtion).

    Applied in this order: pixels at depth edges and at grazing angles are
    dropped (found on the clean image); then Gaussian noise with standard
    deviation ``sigma_coef * z**2`` is added to the depth; then the depth is
    quantised in disparity, ``d = focal_baseline / z`` rounded to multiples of
    ``disparity_step`` pixels (a depth step of about
    ``disparity_step * z**2 / focal_baseline``); finally it is rounded to
    ``depth_unit`` (OCID stores whole millimetres).

    The defaults follow Khoshelham & Elberink, "Accuracy and resolution of
    Kinect depth data for indoor mapping applications", Sensors 12(2), 2012:
    the random error grows with the square of the distance, to about 4 cm at
    5 m (``sigma_coef = 0.04 / 5**2 = 1.6e-3`` per metre, 1.6 mm at 1 m), and
    the disparity is measured in 1/8 pixel steps with a focal length of about
    580 px and a 7.5 cm baseline (here 570.3 px, OCID's focal length), which
    gives a depth resolution of about 7 cm at 5 m and 2.9 mm at 1 m. The noise
    is independent from pixel to pixel (real sensors' is spatially correlated).

    Parameters
    ----------
    sigma_coef : float, default=1.6e-3
        Standard deviation of the depth noise at 1 m, in metres; it scales with
        ``z**2``. 0 disables it.
    disparity_step : float, default=0.125
        Disparity quantisation step in pixels; 0 disables quantisation.
    focal_baseline : float, default=570.3 * 0.075
        Focal length (pixels) times projector-camera baseline (metres).
    depth_unit : float, default=0.001
        The depth is rounded to multiples of this (metres); 0 disables it.
    grazing_angle : float, default=None
        Drop pixels whose surface normal is more than this many degrees from
        the viewing ray (the sensor gets no pattern back there). None: keep.
    edge_dropout : float, default=0.0
        Probability of dropping a pixel at a depth edge: a pixel with a
        4-neighbour that has no reading or whose depth differs by more than
        ``edge_jump``.
    edge_jump : float, default=0.02
        Depth difference (metres) between neighbours that counts as an edge.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import DepthNoise
    >>> depth = np.full((4, 4), 1.0)
    >>> noisy, mask = DepthNoise()(depth, random_state=0)
    >>> bool(mask.all()), bool(np.abs(noisy - 1.0).max() < 0.02)
    (True, True)
    """

    sigma_coef: float = 1.6e-3
    disparity_step: float = 0.125
    focal_baseline: float = 570.3 * 0.075
    depth_unit: float = 0.001
    grazing_angle: float | None = None
    edge_dropout: float = 0.0
    edge_jump: float = 0.02

    def __post_init__(self) -> None:
        for name in ("sigma_coef", "disparity_step", "depth_unit", "edge_dropout"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not np.isfinite(v) or v < 0:
                raise ValueError(f"DepthNoise.{name} must be a number >= 0, got {v!r}")
        for name in ("focal_baseline", "edge_jump"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not np.isfinite(v) or v <= 0:
                raise ValueError(f"DepthNoise.{name} must be a positive number, got {v!r}")
        if self.edge_dropout > 1:
            raise ValueError(f"DepthNoise.edge_dropout is a probability, got {self.edge_dropout}")
        g = self.grazing_angle
        if g is not None and (not isinstance(g, numbers.Real) or not 0 < g <= 90):
            raise ValueError(f"DepthNoise.grazing_angle must be in (0, 90] degrees, got {g!r}")

    def sigma(self, z: Any) -> np.ndarray:
        """Standard deviation of the depth noise at depth ``z`` (metres)."""
        return self.sigma_coef * np.asarray(z, dtype=np.float64) ** 2

    def quantization_step(self, z: Any) -> np.ndarray:
        """Approximate depth quantisation step at depth ``z`` (metres)."""
        return self.disparity_step * np.asarray(z, dtype=np.float64) ** 2 / self.focal_baseline

    def _edges(self, depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Pixels of ``mask`` with a 4-neighbour inside the array that is missing or far."""
        edge = np.zeros_like(mask)
        jump = self.edge_jump
        for a, b in (
            ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
            ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
            ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
            ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ):
            edge[a] |= ~mask[b] | (np.abs(depth[a] - depth[b]) > jump)
        return edge & mask

    def _apply(
        self,
        depth: np.ndarray,
        mask: np.ndarray,
        cos_incidence: np.ndarray | None,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray]:
        depth = np.where(mask, depth, 0.0)
        keep = mask.copy()
        if self.edge_dropout > 0:
            edge = self._edges(depth, mask)
            keep &= ~(edge & (rng.random(mask.shape) < self.edge_dropout))
        if self.grazing_angle is not None and cos_incidence is not None:
            keep &= cos_incidence >= np.cos(np.radians(self.grazing_angle))
        z = depth[keep]
        if self.sigma_coef > 0:
            z = z + rng.standard_normal(z.shape) * self.sigma(z)
        z = np.maximum(z, 1e-6)
        if self.disparity_step > 0:
            d = self.focal_baseline / z
            d = np.maximum(np.round(d / self.disparity_step), 1.0) * self.disparity_step
            z = self.focal_baseline / d
        if self.depth_unit > 0:
            z = np.round(z / self.depth_unit) * self.depth_unit
        keep[keep] = z > 0
        out = np.zeros_like(depth)
        out[keep] = z[z > 0]
        return out, keep

    def __call__(
        self,
        depth: Any,
        mask: Any = None,
        *,
        normals: Any = None,
        intrinsics: Intrinsics | None = None,
        random_state: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply the noise to a depth image.

        Parameters
        ----------
        depth : array-like of shape (height, width)
            Depth along the optical axis in metres; 0 or non-finite: no reading.
        mask : array-like of shape (height, width) of bool, default=None
            The pixels with a reading; None: the pixels with a finite depth > 0.
        normals : array-like of shape (height, width, 3), default=None
            Camera-frame surface normals, needed for the grazing-angle test
            (without them no pixel is dropped for its angle).
        intrinsics : Intrinsics, default=None
            The camera, for the viewing rays of the grazing-angle test; None:
            OCID's focal length with the principal point at the image centre.
        random_state : int, numpy Generator or None
            The seed.

        Returns
        -------
        depth : ndarray of shape (height, width)
            The noisy depth, 0 where there is no reading.
        mask : ndarray of shape (height, width) of bool
            The pixels that still have a reading.
        """
        depth = np.asarray(depth, dtype=np.float64)
        if depth.ndim != 2:
            raise ValueError(f"depth must be a 2-D image, got shape {depth.shape}")
        valid = np.isfinite(depth) & (depth > 0)
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != depth.shape:
                raise ValueError(f"mask has shape {mask.shape}, depth {depth.shape}")
            valid &= mask
        depth = np.where(valid, depth, 0.0)
        cos = None
        if normals is not None and self.grazing_angle is not None:
            n = np.asarray(normals, dtype=np.float64)
            if n.shape != depth.shape + (3,):
                raise ValueError(f"normals must have shape {depth.shape + (3,)}, got {n.shape}")
            h, w = depth.shape
            if intrinsics is None:
                intrinsics = Intrinsics(cx=(w - 1) / 2, cy=(h - 1) / 2, width=w, height=h)
            if (intrinsics.height, intrinsics.width) != (h, w):
                raise ValueError("intrinsics do not match the depth image size")
            rays = intrinsics.pixel_rays()
            rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
            norm = np.linalg.norm(n, axis=-1)
            cos = np.abs((n * rays).sum(-1)) / np.where(norm > 0, norm, 1.0)
        return self._apply(depth, valid, cos, _as_generator(random_state))


def _as_generator(random_state: Any) -> np.random.Generator:
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(0, 2**32 - 1, dtype=np.uint64))
    if random_state is None or isinstance(
        random_state, (numbers.Integral, np.random.SeedSequence)
    ):
        return np.random.default_rng(random_state)
    raise TypeError(
        f"random_state must be None, an int, a SeedSequence or a numpy Generator, "
        f"got {random_state!r}"
    )


# ---------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------
def _prepare_view(ms: _MeshScene, view: tuple, K: Intrinsics):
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


def _render_views(
    ms: _MeshScene,
    views: list,
    K: Intrinsics,
    noise: DepthNoise | None = None,
    rngs: list | None = None,
    nthreads: int = 0,
    return_depth: bool = False,
) -> list:
    """Render many views of one mesh with one ``cast_rays`` call.

    Returns, per view, ``(points, boundary, window, depth_window, hit_window)``.
    """
    import open3d as o3d

    xs = (np.arange(K.width) - K.cx) / K.fx
    ys = (np.arange(K.height) - K.cy) / K.fy
    prepared, rays = [], []
    for view in views:
        pos, R, (v0, v1, u0, u1) = _prepare_view(ms, view, K)
        d = (
            xs[None, u0:u1, None] * R[0]
            + ys[v0:v1, None, None] * R[1]
            + R[2]
        ).reshape(-1, 3)
        r = np.empty((len(d), 6), dtype=np.float32)
        r[:, :3] = pos
        r[:, 3:] = d
        rays.append(r)
        prepared.append((R, (v0, v1, u0, u1), len(d)))
    need_normals = noise is not None and noise.grazing_angle is not None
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
            depth, hit = noise._apply(depth, hit, cos, rngs[i])
            if not hit.any():
                raise ValueError(
                    f"{_where(ms.name, *view)}: the depth noise dropped every pixel"
                )
        start += n
        vv, uu = np.nonzero(hit)
        z = depth[vv, uu]
        points = np.stack([xs[u0 + uu] * z, ys[v0 + vv] * z, z], axis=1)
        gu, gv = u0 + uu, v0 + vv
        boundary = (gu == 0) | (gu == K.width - 1) | (gv == 0) | (gv == K.height - 1)
        results.append((points, boundary, win, depth if return_depth else None, hit))
    return results


def _cloud(points: np.ndarray, boundary: np.ndarray, **fields: Any) -> ObjectCloud:
    occluded = bool(boundary.any())
    return ObjectCloud(
        points, boundary=boundary if occluded else np.zeros(len(points), bool),
        occluded=occluded, **fields,
    )


def render_view(
    mesh: Any,
    azimuth: float,
    elevation: float,
    distance: float = 1.0,
    *,
    intrinsics: Intrinsics | None = None,
    noise: DepthNoise | None = None,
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
    noise : DepthNoise, default=None
        Sensor noise applied to the depth image; None: exact depth.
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
    if noise is not None and not isinstance(noise, DepthNoise):
        raise TypeError(f"noise must be a DepthNoise or None, got {type(noise).__name__}")
    view = _check_viewpoint(azimuth, elevation, distance, name)
    ms = _MeshScene.from_mesh(mesh, name)
    rngs = [_as_generator(random_state)] if noise is not None else None
    points, boundary, win, depth_w, hit_w = _render_views(
        ms, [view], K, noise, rngs, return_depth=return_depth
    )[0]
    cloud = _cloud(points, boundary)
    if not return_depth:
        return cloud
    v0, v1, u0, u1 = win
    depth = np.zeros((K.height, K.width))
    mask = np.zeros((K.height, K.width), dtype=bool)
    depth[v0:v1, u0:u1] = depth_w
    mask[v0:v1, u0:u1] = hit_w
    return cloud, depth, mask
