"""Triangle meshes as arrays, checked, and as a raycasting scene of one mesh."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["MAX_EXTENT", "MeshScene", "mesh_arrays", "mesh_name"]

#: Largest mesh extent (metres) accepted; larger meshes are probably in millimetres.
MAX_EXTENT = 2.0


def mesh_name(name: str | None) -> str:
    """How error messages name a mesh: ``mesh 'box'``, or ``mesh`` without a name."""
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

    what = mesh_name(name)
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


class MeshScene:
    """A raycasting scene of one mesh, with its bounding box."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray, name: str | None):
        import open3d as o3d

        used = vertices[np.unique(triangles)]
        self.lo, self.hi = used.min(axis=0), used.max(axis=0)
        self.center = (self.lo + self.hi) / 2
        self.corners = np.array(
            [
                [x, y, z]
                for x in (self.lo[0], self.hi[0])
                for y in (self.lo[1], self.hi[1])
                for z in (self.lo[2], self.hi[2])
            ]
        )
        self.name = name
        tmesh = o3d.t.geometry.TriangleMesh()
        tmesh.vertex.positions = o3d.core.Tensor(vertices.astype(np.float32))
        tmesh.triangle.indices = o3d.core.Tensor(triangles.astype(np.int32))
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(tmesh)

    @classmethod
    def from_mesh(cls, mesh: Any, name: str | None = None) -> MeshScene:
        return cls(*mesh_arrays(mesh, name), name)
