"""Meshes: a folder of mesh files, or the bundled YCB objects."""

from __future__ import annotations

import os
from collections.abc import Iterable
from importlib import resources
from pathlib import Path

from .._mesh import mesh_arrays

__all__ = ["BENCHMARK_OBJECTS", "BUNDLED_MESHES", "load_meshes", "mesh_names"]

#: File formats read (by suffix, case-insensitive).
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off")

#: The bundled meshes: the YCB objects of OCID's YCB10 scenes that have a mesh.
BUNDLED_MESHES = (
    "002_master_chef_can",
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "007_tuna_fish_can",
    "008_pudding_box",
    "009_gelatin_box",
    "019_pitcher_base",
    "021_bleach_cleanser",
    "025_mug",
    "035_power_drill",
    "036_wood_block",
    "050_medium_clamp",
    "051_large_clamp",
    "052_extra_large_clamp",
    "053_mini_soccer_ball",
    "054_softball",
    "055_baseball",
    "056_tennis_ball",
    "057_racquetball",
    "058_golf_ball",
    "061_foam_brick",
    "071_nine_hole_peg_test",
    "077_rubiks_cube",
)


#: The 10 bundled objects of the library benchmarks (``bench_library``,
#: ``bench_segmentation``, ``bench_calibration``, the deep baselines): boxes, cans, a
#: bottle, a mug, a wooden block and a peg board, several of them alike in size and shape.
BENCHMARK_OBJECTS = (
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "008_pudding_box",
    "009_gelatin_box",
    "025_mug",
    "036_wood_block",
    "071_nine_hole_peg_test",
    "077_rubiks_cube",
)


def _read_mesh(path: Path):
    import open3d as o3d

    name = path.stem
    if not path.is_file():
        raise FileNotFoundError(f"mesh {name!r}: no such file {str(path)!r}")
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        mesh = o3d.io.read_triangle_mesh(str(path), enable_post_processing=False)
    if len(mesh.triangles) == 0:
        if len(mesh.vertices) == 0:
            raise ValueError(
                f"mesh {name!r}: {str(path)!r} could not be read as a mesh (not a mesh file, "
                "or an empty one)"
            )
        raise ValueError(f"mesh {name!r}: {str(path)!r} has no triangles (a point cloud?)")
    mesh_arrays(mesh, name)  # the remaining checks: finite, in metres, ...
    return mesh


def _mesh_files(folder: Path) -> dict[str, Path]:
    files: dict[str, Path] = {}
    for p in sorted(folder.iterdir()):
        if p.is_file() and p.suffix.lower() in MESH_SUFFIXES:
            if p.stem in files:
                raise ValueError(
                    f"mesh {p.stem!r}: two files in {str(folder)!r} have that name "
                    f"({files[p.stem].name}, {p.name})"
                )
            files[p.stem] = p
    return files


def load_meshes(
    names: str | Iterable[str] | None = None, path: str | os.PathLike | None = None
) -> dict:
    """Load triangle meshes, keyed by file stem.

    Parameters
    ----------
    names : str or list of str, default=None
        The meshes to load (file stems); None: all of them.
    path : str or path-like, default=None
        A folder of mesh files (``.ply``, ``.obj``, ``.stl``, ``.off``), or
        one mesh file. None: the meshes bundled with skslice, the 25 YCB
        objects of OCID's YCB10 scenes that have a mesh (decimated to about
        4,000 triangles; CC BY 4.0, Calli et al., "Benchmarking in manipulation
        research: using the Yale-CMU-Berkeley object and model set", IEEE
        Robotics & Automation Magazine 22(3), 2015; see ``CREDITS.md`` beside
        them).

    Returns
    -------
    meshes : dict of str to open3d.geometry.TriangleMesh
        In sorted order of name (or in the order of ``names``). Meshes must be
        in metres.

    Raises
    ------
    FileNotFoundError
        For a missing folder, file or name.
    ValueError
        For a file that is no mesh, a mesh without triangles, or a mesh with an
        extent over 2 m (probably millimetres); the message names the mesh.

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> meshes = load_meshes(["025_mug", "058_golf_ball"])
    >>> sorted(meshes), len(meshes["025_mug"].triangles) > 1000
    (['025_mug', '058_golf_ball'], True)
    """
    if isinstance(names, str):
        names = [names]
    elif names is not None:
        names = list(names)
        if not all(isinstance(n, str) for n in names):
            raise TypeError(f"names must be strings (file stems), got {names!r}")
    if path is None:
        folder = resources.files("skslice.datasets") / "data" / "meshes"
        with resources.as_file(folder) as real:
            return _load_folder(Path(real), names, "the bundled meshes")
    path = Path(path)
    if path.is_file():
        if names is not None and names != [path.stem]:
            raise FileNotFoundError(f"{str(path)!r} is the mesh {path.stem!r}, not {names!r}")
        return {path.stem: _read_mesh(path)}
    if not path.exists():
        raise FileNotFoundError(f"no such mesh folder or file: {str(path)!r}")
    return _load_folder(path, names, repr(str(path)))


def mesh_names(path: str | os.PathLike | None = None) -> list[str]:
    """Return the names of the meshes :func:`load_meshes` would load, without loading them.

    Parameters
    ----------
    path : str or path-like, default=None
        A folder of mesh files or one mesh file; None: the bundled meshes.

    Returns
    -------
    names : list of str
        File stems, sorted (the bundled ones in :data:`BUNDLED_MESHES` order).

    Raises
    ------
    FileNotFoundError
        For a missing folder, or a folder without mesh files.

    Examples
    --------
    >>> from skslice.datasets import BUNDLED_MESHES, mesh_names
    >>> mesh_names() == list(BUNDLED_MESHES)
    True
    """
    if path is None:
        return list(BUNDLED_MESHES)
    path = Path(path)
    if path.is_file():
        return [path.stem]
    if not path.is_dir():
        raise FileNotFoundError(f"no such mesh folder: {str(path)!r}")
    names = list(_mesh_files(path))
    if not names:
        raise FileNotFoundError(f"no mesh files in {str(path)!r}")
    return names


def _load_folder(folder: Path, names: list | None, where: str) -> dict:
    files = _mesh_files(folder)
    if names is None:
        if not files:
            raise FileNotFoundError(f"no mesh files ({', '.join(MESH_SUFFIXES)}) in {where}")
        names = list(files)
    missing = [n for n in names if n not in files]
    if missing:
        raise FileNotFoundError(
            f"mesh {missing[0]!r} not found in {where}"
            + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else "")
            + f"; available: {', '.join(files) or 'none'}"
        )
    return {n: _read_mesh(files[n]) for n in names}
