"""Make the bundled meshes of ``skslice.datasets`` from the full YCB meshes.

Run from the repository root with the shared data beside it::

    python scripts/bundle_meshes.py [--faces 4000] [--source ../shared/data/ycb]

Each mesh is decimated with open3d's quadric decimation to about ``--faces``
triangles and written as a binary PLY (vertices and faces only) to
``skslice/datasets/data/meshes/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import open3d as o3d

#: The YCB objects of OCID's YCB10 scenes that have a mesh in the shared data.
BUNDLED = (
    "002_master_chef_can 003_cracker_box 004_sugar_box 005_tomato_soup_can "
    "006_mustard_bottle 007_tuna_fish_can 008_pudding_box 009_gelatin_box 019_pitcher_base "
    "021_bleach_cleanser 025_mug 035_power_drill 036_wood_block 050_medium_clamp "
    "051_large_clamp 052_extra_large_clamp 053_mini_soccer_ball 054_softball 055_baseball "
    "056_tennis_ball 057_racquetball 058_golf_ball 061_foam_brick 071_nine_hole_peg_test "
    "077_rubiks_cube"
).split()


def fill_triangle_holes(triangles: np.ndarray) -> np.ndarray:
    """Close the holes of exactly three boundary edges with one triangle each.

    Quadric decimation of the meshes that have pinched (non-manifold) vertices
    sometimes leaves a one-triangle hole; rays would leak through it.
    """
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    undirected = np.sort(directed, axis=1)
    _, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    boundary = directed[counts[inverse.ravel()] == 1]  # (a, b) as the one neighbour has it
    nxt = {int(b): int(a) for a, b in boundary}  # walk the hole the other way round
    added, seen = [], set()
    for start in list(nxt):
        if start in seen:
            continue
        loop = [start]
        while nxt.get(loop[-1]) is not None and nxt[loop[-1]] != start and len(loop) < 4:
            loop.append(nxt[loop[-1]])
        seen.update(loop)
        if len(loop) == 3 and nxt.get(loop[-1]) == start:
            added.append(loop)
    if not added:
        return triangles
    return np.concatenate([triangles, np.array(added, dtype=triangles.dtype)])


def main() -> None:
    """Bundle the meshes (see the module docstring)."""
    root = Path(__file__).resolve().parents[1]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", type=int, default=4000)
    parser.add_argument("--source", type=Path, default=root.parent / "shared" / "data" / "ycb")
    parser.add_argument(
        "--out", type=Path, default=root / "skslice" / "datasets" / "data" / "meshes"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    total = 0
    for name in BUNDLED:
        mesh = o3d.io.read_triangle_mesh(str(args.source / f"{name}.ply"))
        small = mesh.simplify_quadric_decimation(target_number_of_triangles=args.faces)
        small.remove_unreferenced_vertices()
        small.remove_degenerate_triangles()
        triangles = fill_triangle_holes(np.asarray(small.triangles))
        out = o3d.geometry.TriangleMesh(
            small.vertices, o3d.utility.Vector3iVector(triangles.astype(np.int32))
        )
        path = args.out / f"{name}.ply"
        o3d.io.write_triangle_mesh(
            str(path),
            out,
            write_ascii=False,
            write_vertex_normals=False,
            write_vertex_colors=False,
            write_triangle_uvs=False,
        )
        size = path.stat().st_size
        total += size
        ext = np.ptp(np.asarray(out.vertices), axis=0)
        print(
            f"{name}: {len(mesh.triangles)} -> {len(out.triangles)} faces, "
            f"watertight {out.is_watertight()}, {size / 1e3:.0f} kB, "
            f"extent {np.round(ext, 4)}"
        )
    print(f"total {total / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
