"""Training views: synthetic depth views of meshes from all around."""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._camera import Intrinsics
from .._mesh import MeshScene, mesh_arrays
from .._noise import DepthNoise
from .._parallel import parallel_workers
from .._random import seed_entropy
from .._render import render_views, view_cloud, viewpoint_grid
from .._sensor import SensorModel
from .._view_sets import VIEW_SET_NAMES, view_set_masks

__all__ = ["make_training_views"]

#: Views rendered by one ``cast_rays`` call (and one joblib task).
CHUNK_SIZE = 64

#: Embree threads per ``cast_rays`` call when rendering in one process (0: all).
#: Worker processes (``n_jobs`` > 1) always use one thread each.
_NTHREADS = 0


def _render_chunk(
    vertices: np.ndarray,
    triangles: np.ndarray,
    name: str,
    views: np.ndarray,
    view_index: np.ndarray,
    mesh_index: int,
    intrinsics: Intrinsics,
    noise: DepthNoise | SensorModel | None,
    entropy: int,
    nthreads: int,
    geometric: bool = False,
    noisy: np.ndarray | None = None,
    focal_scales: np.ndarray | None = None,
) -> list:
    """Render views of one mesh; ``noisy`` (a mask, None: all) says which get ``noise``.

    ``focal_scales`` (None: all 1) scales each view's focal length for the render, not for
    the back-projection (:func:`skslice._render.render_views`).
    """
    ms = MeshScene(vertices, triangles, name)
    if noise is None:
        noisy = np.zeros(len(views), dtype=bool)
    elif noisy is None:
        noisy = np.ones(len(views), dtype=bool)
    clouds = [None] * len(views)
    for mask, model in ((noisy, noise), (~noisy, None)):
        idx = np.nonzero(mask)[0]
        if not len(idx):
            continue
        rngs = None
        if model is not None:
            rngs = [
                np.random.default_rng(np.random.SeedSequence([entropy, mesh_index, int(i)]))
                for i in view_index[idx]
            ]
        subset = [tuple(views[i]) for i in idx]
        scales = None if focal_scales is None else focal_scales[idx]
        results = render_views(ms, subset, intrinsics, model, rngs, nthreads, focal_scales=scales)
        for i, (points, boundary, *_) in zip(idx, results):
            clouds[i] = view_cloud(points, boundary)
    if geometric:
        from .._normalize import normalize_cloud
        from .._view_sets import geometric_view_set

        out = []
        for cloud, view in zip(clouds, views):
            try:
                n = normalize_cloud(cloud)
                view_set = geometric_view_set(n.face_areas, n.viewed_face)
            except ValueError as exc:
                raise ValueError(
                    f"mesh {name!r} at azimuth {view[0]:g}, elevation {view[1]:g}: "
                    f"cannot find the viewed face: {exc}"
                ) from exc
            out.append(cloud._evolve(view_set=view_set))
        clouds = out
    return clouds


def run_render_tasks(
    tasks: list, n_workers: int, n_jobs, progress: bool, total: int, desc: str = "rendering views"
) -> list:
    """Return the results of ``(n_views, delayed task)`` pairs in order, here or on workers.

    Each task returns a list; the lists are concatenated, and the progress bar
    advances by each task's ``n_views``.
    """
    from joblib import Parallel
    from tqdm.auto import tqdm

    bar = tqdm(total=total, disable=not progress, desc=desc, unit="view")
    clouds: list = []
    try:
        if n_workers == 0:
            for n, (func, args, kwargs) in tasks:
                clouds.extend(func(*args, **kwargs))
                bar.update(n)
        else:
            parallel = Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator")
            for (n, _), chunk in zip(tasks, parallel(t for _, t in tasks)):
                clouds.extend(chunk)
                bar.update(n)
    finally:
        bar.close()
    return clouds


def _noisy_views(n_views: int, fraction: float, entropy: int, mesh_index: int) -> np.ndarray:
    """Return which of a mesh's viewpoints get the noise: ``round(fraction * n_views)`` drawn."""
    noisy = np.zeros(n_views, dtype=bool)
    if fraction >= 1:
        noisy[:] = True
    elif fraction > 0:
        rng = np.random.default_rng(np.random.SeedSequence([entropy, mesh_index, 2**31]))
        noisy[rng.permutation(n_views)[: round(fraction * n_views)]] = True
    return noisy


def _focal_scales(n_views: int, jitter: float, entropy: int, mesh_index: int):
    """Return the focal-length scale of each of a mesh's viewpoints, ``exp(u * jitter)``.

    ``u`` uniform in [-1, 1], drawn from the mesh's own stream; None for no jitter.
    """
    if jitter == 0:
        return None
    rng = np.random.default_rng(np.random.SeedSequence([entropy, mesh_index, 2**31 + 1]))
    return np.exp(rng.uniform(-1.0, 1.0, n_views) * jitter)


def _viewpoint_labels(grid: np.ndarray) -> list:
    """Return the view set of each viewpoint: a name, or a tuple of names where sets overlap."""
    labels = []
    for row in view_set_masks(grid[:, 0], grid[:, 1]):
        sets = tuple(n for n, keep in zip(VIEW_SET_NAMES, row) if keep)
        labels.append(sets[0] if len(sets) == 1 else sets)
    return labels


def make_training_views(
    meshes: Mapping | list,
    *,
    azimuth_step: float = 5.0,
    elevation_step: float = 5.0,
    distance: float = 1.0,
    view_sets: str | None = "viewpoint",
    mirror: bool = True,
    noise: DepthNoise | SensorModel | None = None,
    random_state: Any = None,
    n_jobs: int | None = None,
    progress: bool = True,
    intrinsics: Intrinsics | None = None,
    noise_fraction: float = 1.0,
    focal_jitter: float = 0.0,
) -> tuple[list, np.ndarray]:
    """Render training views of meshes from a grid of viewpoints around each.

    Parameters
    ----------
    meshes : dict of str to open3d TriangleMesh, or list of str
        The objects, keyed by label (as :func:`load_meshes` returns them); a
        list of names loads those bundled meshes.
    azimuth_step, elevation_step : float, default=5.0
        Steps of the viewpoint grid (:func:`skslice.viewpoint_grid`: azimuth
        0..360, elevation 10..170). The authors' 5 degrees give 2,376 views
        per mesh.
    distance : float, default=1.0
        Camera distance from the centre of each mesh's bounding box, metres
        (the authors used 1.5).
    view_sets : {"viewpoint", "geometric"} or None, default="viewpoint"
        How to set each view's ``view_set``: "viewpoint" by the authors'
        azimuth-elevation rule (:func:`skslice.viewpoint_view_sets`; a string
        for one set, a tuple for several); "geometric" by the rank of the
        viewed face's area in the view box, the quantity known at test time
        (:func:`skslice.geometric_view_set` of the view as
        ``ViewNormalizer()`` with its defaults normalises it); None leaves it
        None.
    mirror : bool, default=True
        Emit each view four times with ``mirror`` = 0, 1, 2, 3 (the points are
        shared; :class:`~skslice.ViewNormalizer` applies the mirroring).
    noise : DepthNoise or SensorModel, default=None
        Depth-sensor noise; None: exact depth (as the authors). A
        :class:`~skslice.SensorModel` takes the plane of each mesh's lowest z
        as the table (its table band).
    random_state : int, numpy Generator or None
        Seed of the noise. Each view gets its own stream derived from it, so
        the result does not depend on ``n_jobs``.
    n_jobs : int, default=None
        Processes for joblib (None: 1 unless a ``joblib.parallel_config``
        context says otherwise, -1: all cores; under the Dask backend, the
        cluster's workers). Views are rendered in chunks of many views per
        task and returned in input order.
    progress : bool, default=True
        Show a tqdm progress bar.
    intrinsics : Intrinsics, default=None
        The camera; None: OCID's (640x480, fx = fy = 570.3).
    noise_fraction : float, default=1.0
        The share of each mesh's viewpoints rendered through ``noise``
        (``round(noise_fraction * n_viewpoints)`` of them, drawn from
        ``random_state``); the others are exact. Every view is the one
        ``noise`` alone, or no noise, gives at its viewpoint.
    focal_jitter : float, default=0.0
        Robustness to an unknown focal length: each view is rendered with the
        focal lengths of ``intrinsics`` scaled by ``exp(u * focal_jitter)``
        (``u`` uniform in [-1, 1], drawn from ``random_state`` for each mesh and
        viewpoint) and back-projected with the nominal ones, so that its cloud is
        stretched across the optical axis (x and y, not depth) by that factor, as
        a real cloud is when the focal length assumed is off by it. At most 0.5;
        0 renders every view with ``intrinsics``.

    Returns
    -------
    X : list of ObjectCloud
        Camera-frame clouds, mesh by mesh, viewpoint by viewpoint
        (azimuth-major, as :func:`skslice.viewpoint_grid`), then mirror.
    y : ndarray of str
        The mesh name of each view.

    Raises
    ------
    ValueError
        For an invalid mesh or a viewpoint that cannot see it, naming both.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_training_views
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.2)
    >>> X, y = make_training_views({"box": box}, azimuth_step=90, elevation_step=80,
    ...                            progress=False)
    >>> len(X), str(y[0]), X[0].view_set, X[1].mirror
    (48, 'box', 'top', 1)

    Half of the viewpoints through the sensor model, half exact:

    >>> from skslice import SensorModel
    >>> X, y = make_training_views({"box": box}, azimuth_step=90, elevation_step=80,
    ...                            noise=SensorModel(), noise_fraction=0.5,
    ...                            mirror=False, random_state=0, progress=False)
    >>> clean, _ = make_training_views({"box": box}, azimuth_step=90, elevation_step=80,
    ...                                mirror=False, progress=False)
    >>> sum(a.n_points == b.n_points for a, b in zip(X, clean))
    6
    """
    chunks, names = view_chunks(
        meshes,
        azimuth_step=azimuth_step,
        elevation_step=elevation_step,
        distance=distance,
        view_sets=view_sets,
        mirror=mirror,
        noise=noise,
        random_state=random_state,
        n_jobs=n_jobs,
        intrinsics=intrinsics,
        noise_fraction=noise_fraction,
        focal_jitter=focal_jitter,
    )
    from joblib import delayed

    tasks = [(c.n_viewpoints, delayed(c)()) for c in chunks]
    n_viewpoints = sum(c.n_viewpoints for c in chunks)
    return run_render_tasks(tasks, parallel_workers(n_jobs), n_jobs, progress, n_viewpoints), names


class ViewChunk:
    """A picklable task: render some viewpoints of one mesh, with their view sets and mirrors.

    Calling it returns the clouds of :func:`make_training_views` for these
    viewpoints, in its order (viewpoint, then mirror); ``n_views`` of them.
    """

    def __init__(self, render_args: tuple, labels, mirror: bool):
        self.render_args, self.labels, self.mirror = render_args, labels, mirror
        self.n_viewpoints = len(render_args[4])
        self.n_views = self.n_viewpoints * (4 if mirror else 1)

    def __call__(self) -> list:
        clouds = _render_chunk(*self.render_args)
        if self.labels is not None:
            clouds = [c._evolve(view_set=s) for c, s in zip(clouds, self.labels)]
        if self.mirror:
            clouds = [c._evolve(mirror=k) for c in clouds for k in range(4)]
        return clouds


def _check_view_options(
    meshes, view_sets, distance, noise, intrinsics, noise_fraction, focal_jitter=0.0
):
    """Return the meshes (names loaded) and the camera; raise for invalid options."""
    if isinstance(meshes, (list, tuple)) and all(isinstance(m, str) for m in meshes):
        from ._meshes import load_meshes

        meshes = load_meshes(meshes)
    if not isinstance(meshes, Mapping):
        raise TypeError(
            "meshes must be a dict of name -> open3d TriangleMesh (as load_meshes returns) "
            f"or a list of bundled mesh names, got {type(meshes).__name__}"
        )
    if not meshes:
        raise ValueError("meshes is empty")
    if view_sets not in ("viewpoint", "geometric", None):
        raise ValueError(f"view_sets must be 'viewpoint', 'geometric' or None, got {view_sets!r}")
    if not isinstance(distance, numbers.Real) or not np.isfinite(distance) or distance <= 0:
        raise ValueError(f"distance must be a positive number of metres, got {distance!r}")
    if noise is not None and not isinstance(noise, (DepthNoise, SensorModel)):
        raise TypeError(
            f"noise must be a DepthNoise, a SensorModel or None, got {type(noise).__name__}"
        )
    K = Intrinsics.ocid() if intrinsics is None else intrinsics
    if not isinstance(K, Intrinsics):
        raise TypeError(f"intrinsics must be an skslice.Intrinsics, got {type(K).__name__}")
    if (
        isinstance(noise_fraction, bool)
        or not isinstance(noise_fraction, numbers.Real)
        or not 0 <= noise_fraction <= 1
    ):
        raise ValueError(f"noise_fraction must be a number in [0, 1], got {noise_fraction!r}")
    if (
        isinstance(focal_jitter, bool)
        or not isinstance(focal_jitter, numbers.Real)
        or not 0 <= focal_jitter <= 0.5
    ):
        raise ValueError(f"focal_jitter must be a number in [0, 0.5], got {focal_jitter!r}")
    return meshes, K


def view_chunks(
    meshes,
    *,
    azimuth_step,
    elevation_step,
    distance,
    view_sets,
    mirror,
    noise,
    random_state,
    n_jobs,
    intrinsics,
    noise_fraction=1.0,
    focal_jitter=0.0,
) -> tuple[list, np.ndarray]:
    """Return the :class:`ViewChunk` tasks of :func:`make_training_views` and the view names.

    The tasks' clouds, concatenated in order, are the views of
    :func:`make_training_views` with the same arguments (each view's noise
    comes from its own stream, so a chunk renders the same views alone).
    """
    meshes, K = _check_view_options(
        meshes, view_sets, distance, noise, intrinsics, noise_fraction, focal_jitter
    )
    entropy = seed_entropy(random_state)
    grid = viewpoint_grid(azimuth_step, elevation_step)
    views = np.column_stack([grid, np.full(len(grid), float(distance))])
    labels = _viewpoint_labels(grid) if view_sets == "viewpoint" else None
    nthreads = _NTHREADS if parallel_workers(n_jobs) == 0 else 1
    arrays = [(str(name), *mesh_arrays(mesh, str(name))) for name, mesh in meshes.items()]
    chunks = []
    for m, (name, vertices, triangles) in enumerate(arrays):
        noisy = _noisy_views(len(views), noise_fraction, entropy, m)
        scales = _focal_scales(len(views), float(focal_jitter), entropy, m)
        for start in range(0, len(views), CHUNK_SIZE):
            idx = np.arange(start, min(start + CHUNK_SIZE, len(views)))
            args = (vertices, triangles, name, views[idx], idx, m, K, noise, entropy)
            args += (nthreads, view_sets == "geometric", noisy[idx])
            args += (None if scales is None else scales[idx],)
            part = None if labels is None else labels[idx[0] : idx[-1] + 1]
            chunks.append(ViewChunk(args, part, bool(mirror)))
    names = np.repeat(np.array([a[0] for a in arrays]), len(views) * (4 if mirror else 1))
    return chunks, names
