"""Partial views of the YCB meshes in ``../shared/data/ycb`` for tests and benchmarks.

The data directory is found by ``_shared.shared_data_dir`` (``../shared/data`` beside
the repository root, or ``SKSLICE_SHARED_DATA``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from _shared import YCB


def ycb_meshes() -> list[Path]:
    """Return the YCB mesh files, sorted by name (empty when the data is absent)."""
    return sorted(YCB.glob("*.ply")) if YCB.is_dir() else []


def sample_mesh(path: Path, n_points: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n_points`` points sampled uniformly on a mesh (with a seed), and their normals."""
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(str(path))
    if not mesh.has_triangles():
        raise ValueError(f"{path.name} has no triangles")
    mesh.compute_triangle_normals()
    o3d.utility.random.seed(seed)
    pcd = mesh.sample_points_uniformly(number_of_points=n_points, use_triangle_normal=True)
    return np.asarray(pcd.points).copy(), np.asarray(pcd.normals).copy()


def partial_view(
    points: np.ndarray, normals: np.ndarray, rng: np.random.Generator, distance: float = 0.8
) -> tuple[np.ndarray, np.ndarray]:
    """Return the points facing a random camera at ``distance`` from the centre, and the camera."""
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    camera = points.mean(axis=0) + distance * d
    facing = np.einsum("ij,ij->i", normals, camera - points) > 0
    return points[facing], camera


def plane_cut(points: np.ndarray, rng: np.random.Generator, keep: float = 0.7) -> np.ndarray:
    """Return the points on one side of a random plane, keeping about ``keep`` of them."""
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    s = points @ d
    return points[s <= np.quantile(s, keep)]
