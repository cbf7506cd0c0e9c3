"""Training a library from meshes: training views, then the fitted slicing pipeline."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping

import numpy as np

from .._parallel import (
    _Chunk,
    _describer,
    _diagrams_in_chunks,
    drained,
    fit_on_diagrams,
)
from .._pipeline import slicing_pipeline
from ._config import TrainingConfig

__all__ = ["train_library", "training_groups", "training_set", "training_view_kinds"]


def _check_config(config: TrainingConfig | None) -> TrainingConfig:
    if config is None:
        return TrainingConfig()
    if not isinstance(config, TrainingConfig):
        raise TypeError(
            f"config must be a skslice.training.TrainingConfig, got {type(config).__name__}"
        )
    return config


def training_set(
    meshes: Mapping,
    config: TrainingConfig | None = None,
    *,
    n_jobs: int | None = None,
    verbose: bool = False,
) -> tuple[list, np.ndarray]:
    """Return the training views of a configuration: ``(X, y)``.

    The rendered views (:func:`~skslice.datasets.make_training_views` for
    ``config.views == "grid"``, else :func:`~skslice.datasets.make_table_views`) followed
    by ``config.occluded_copies`` occluded copies of each
    (:func:`~skslice.datasets.occlude_views` with ``hidden=config.occluded_hidden``; copy
    ``c`` of view ``i`` cut by draws from ``np.random.default_rng([random_state + c, i])``,
    ``c = 1, 2, ...``, so that a view's copies do not depend on the others). A union
    ("grid+table") is the training set of each of
    :meth:`TrainingConfig.parts <skslice.training.TrainingConfig.parts>` in turn, each
    with its own copies.

    Parameters
    ----------
    meshes : dict of str to open3d TriangleMesh
        The objects, keyed by name.
    config : TrainingConfig, default=None
        None: ``TrainingConfig()``.
    n_jobs : int, default=None
        Processes for rendering.
    verbose : bool, default=False
        A progress bar on stderr.

    Returns
    -------
    X : list of ObjectCloud
        The rendered views (points in metres, with their view sets, occlusion flag and
        mirroring), then their occluded copies, copy by copy.
    y : ndarray of str of shape (len(X),)
        The object name of each view.

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> from skslice.training import TrainingConfig, training_set
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> cfg = TrainingConfig(views="grid", azimuth_step=180, elevation_step=160, mirror=False)
    >>> X, y = training_set(meshes, cfg)
    >>> len(X), sum(c.occluded is True for c in X)
    (16, 8)
    """
    from ..datasets import make_table_views, make_training_views
    from ..datasets._occlusion import occluded_copies

    config = _check_config(config)
    if len(config.parts()) > 1:
        sets = [training_set(meshes, p, n_jobs=n_jobs, verbose=verbose) for p in config.parts()]
        return [c for X, _ in sets for c in X], np.concatenate([y for _, y in sets])
    if config.views == "grid":
        X, y = make_training_views(
            meshes, **config.view_options(), n_jobs=n_jobs, progress=verbose
        )
    else:
        X, y = make_table_views(meshes, **config.table_options(), n_jobs=n_jobs, progress=verbose)
    labels = np.asarray(y)
    base_seed = 0 if config.random_state is None else config.random_state
    copies = [
        occluded_copies(X, base_seed + 1 + copy, hidden=config.occluded_hidden)
        for copy in range(config.occluded_copies)
    ]
    return list(X) + [c for part in copies for c in part], np.tile(labels, 1 + len(copies))


def training_groups(n_views: int, config: TrainingConfig | None = None) -> np.ndarray:
    """Return the group ids of the views :func:`training_set` returns: one per viewpoint.

    A viewpoint's mirrorings and its occluded copies share its group (they are
    near-copies), so that the library's calibration split
    (:meth:`skslice.ObjectUnityLibrary.fit`, ``groups``) keeps them together. In a
    union ("grid+table") the table views' groups follow the grid views'.

    Parameters
    ----------
    n_views : int
        ``len(X)`` of :func:`training_set` for ``config``.
    config : TrainingConfig, default=None
        None: ``TrainingConfig()``.

    Returns
    -------
    groups : ndarray of int of shape (n_views,)
        Viewpoint ``i``'s id, from 0, for each view: its mirrorings and occluded copies
        get the same one.

    Examples
    --------
    >>> from skslice.training import TrainingConfig, training_groups
    >>> training_groups(16, TrainingConfig(views="grid", mirror=True)).tolist()
    [0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1]
    """
    config = _check_config(config)
    copies = 1 + int(config.occluded_copies)
    per_view = 4 if config.mirror else 1
    parts = config.parts()
    if len(parts) > 1:
        grid, table = parts
        per_mesh = [_viewpoints(grid), table.table_options()["n_views"]]
        n_meshes, rest = divmod(n_views, sum(per_mesh) * per_view * copies)
        if rest or not n_meshes:
            raise ValueError(
                f"{n_views} views are not {copies} copies of whole sets of {per_view} "
                f"mirrorings of {per_mesh[0]} grid and {per_mesh[1]} table views per mesh"
            )
        first = training_groups(n_meshes * per_mesh[0] * per_view * copies, grid)
        second = training_groups(n_meshes * per_mesh[1] * per_view * copies, table)
        return np.concatenate([first, second + first.max() + 1])
    if n_views % (copies * per_view):
        raise ValueError(
            f"{n_views} views are not {copies} copies of whole sets of {per_view} mirrorings"
        )
    return np.tile(np.arange(n_views // copies) // per_view, copies)


def training_view_kinds(n_views: int, config: TrainingConfig | None = None) -> np.ndarray:
    """Return the kind of each view :func:`training_set` returns: its part's ``views``.

    A union ("grid+table") is the grid's views (``"grid"``) followed by the
    table's (``"table"`` or ``"table+occluders"``), each part with its
    occluded copies; any other configuration has one kind. The library sets
    its automatic unknown thresholds on the held-out views of every kind
    (:meth:`skslice.ObjectUnityLibrary.fit`, ``view_kinds``), so that the
    table views, rendered through the sensor model, set them where they
    score lower than the clean grid's.

    Parameters
    ----------
    n_views : int
        ``len(X)`` of :func:`training_set` for ``config``.
    config : TrainingConfig, default=None
        None: ``TrainingConfig()``.

    Returns
    -------
    kinds : ndarray of str of shape (n_views,)
        The ``views`` of the part of :meth:`TrainingConfig.parts
        <skslice.training.TrainingConfig.parts>` each view comes from.

    Examples
    --------
    >>> from skslice.training import TrainingConfig, training_view_kinds
    >>> cfg = TrainingConfig(views="grid+table", azimuth_step=180, elevation_step=160,
    ...                      n_views=1, mirror=False, occluded_copies=0)
    >>> kinds = training_view_kinds(10, cfg)  # two meshes: 4 grid views and 1 table view each
    >>> kinds.tolist()
    ['grid', 'grid', 'grid', 'grid', 'grid', 'grid', 'grid', 'grid', 'table', 'table']
    """
    config = _check_config(config)
    parts = config.parts()
    training_groups(n_views, config)  # checks n_views
    if len(parts) == 1:
        return np.full(n_views, config.views)
    copies = (1 + int(config.occluded_copies)) * (4 if config.mirror else 1)
    grid, table = parts
    per_mesh = [_viewpoints(grid) * copies, table.table_options()["n_views"] * copies]
    n_meshes = n_views // sum(per_mesh)
    return np.repeat([grid.views, table.views], [n_meshes * per_mesh[0], n_meshes * per_mesh[1]])


def _viewpoints(config: TrainingConfig) -> int:
    from .._render import viewpoint_grid

    return len(viewpoint_grid(config.azimuth_step, config.elevation_step))


def train_library(
    meshes: Mapping,
    config: TrainingConfig | None = None,
    *,
    n_jobs: int | None = None,
    verbose: bool = False,
):
    """Render training views of ``meshes`` and fit :func:`~skslice.slicing_pipeline` on them.

    Parameters
    ----------
    meshes : dict of str to open3d TriangleMesh
        The objects (at least two), keyed by name (as
        :func:`~skslice.datasets.load_meshes` returns them).
    config : TrainingConfig, default=None
        The training views and the pipeline's parameters; None:
        ``TrainingConfig()``, skslice's defaults.
    n_jobs : int, default=None
        Processes for rendering, for the diagrams and for the library's models.
    verbose : bool, default=False
        A progress bar while rendering, and the times of the fit, on stderr.

    Returns
    -------
    pipeline : Pipeline
        Fitted; ``pipeline.training_config_`` is ``config``.

    Raises
    ------
    ValueError
        For fewer than two objects, and when some view set holds too few
        views of some object to calibrate its models (a grid too coarse).

    Notes
    -----
    The pipeline is fitted with :func:`~skslice.fit_in_chunks`: the same fit
    as ``Pipeline.fit``, in memory that holds the views' diagrams rather than
    their clouds, slices and images (the 25 bundled objects: see
    ``benchmarks/bench_descriptor.py``). Grid views are rendered and described
    chunk by chunk, table views (without occluders) mesh by mesh, so that the
    clouds of only a part of the training set are held at a time; table views
    with occluders are rendered all at once (an occluder is another mesh).

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> from skslice.training import TrainingConfig, train_library
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> cfg = TrainingConfig(azimuth_step=120, elevation_step=80, mirror=False, view_sets=None)
    >>> pipe = train_library(meshes, cfg)
    >>> [str(c) for c in pipe.classes_]
    ['058_golf_ball', '077_rubiks_cube']
    """
    config = _check_config(config)
    if not isinstance(meshes, Mapping) or len(meshes) < 2:
        names = sorted(meshes) if isinstance(meshes, Mapping) else meshes
        raise ValueError(f"a library needs at least two objects, got {names!r}")
    from .._descriptor import DiagramBatch

    pipe = slicing_pipeline(n_jobs=n_jobs, **config.pipeline_params)
    try:
        parts = [_part_diagrams(meshes, p, pipe[:3], n_jobs, verbose) for p in config.parts()]
        diagrams = (
            parts[0][0] if len(parts) == 1 else DiagramBatch.concatenate([d for d, _ in parts])
        )
        y = np.concatenate([labels for _, labels in parts])
        # the images are made when the library reads them (the same fit as pipe.fit)
        fit_on_diagrams(
            pipe,
            diagrams,
            y,
            groups=training_groups(len(y), config),
            view_kinds=training_view_kinds(len(y), config),
            verbose=verbose,
        )
    except ValueError as exc:
        if "cross-validation" not in str(exc):
            raise
        raise ValueError(
            f"too few training views of some object in some view set to fit the "
            f"library ({exc}); use a finer viewpoint grid than "
            f"{config.azimuth_step:g} x {config.elevation_step:g} degrees, "
            "mirroring, or no view sets"
        ) from None
    pipe.training_config_ = config
    return pipe


def _part_diagrams(meshes, config: TrainingConfig, featurizer, n_jobs, verbose: bool):
    """Return the diagrams and labels of the training set of one kind of views."""
    t0 = time.perf_counter()
    if config.views == "grid":
        # rendered and described chunk by chunk: only the diagrams are kept
        diagrams, y = training_diagrams(meshes, config, featurizer, n_jobs=n_jobs)
    elif config.views == "table":
        # rendered and described mesh by mesh
        diagrams, y = table_diagrams(meshes, config, featurizer, n_jobs=n_jobs, verbose=verbose)
    else:  # the occluders are drawn from the other meshes: rendered all at once
        X, y = training_set(meshes, config, n_jobs=n_jobs, verbose=verbose)
        # each view is dropped once turned into diagrams
        diagrams = _diagrams_in_chunks(featurizer, drained(X), n_jobs, 256)
    if verbose:
        print(
            f"[train_library] {len(y)} {config.views} views rendered and described: "
            f"{time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
        )
    return diagrams, np.asarray(y)


def table_diagrams(
    meshes: Mapping, config: TrainingConfig, featurizer, *, n_jobs=None, verbose: bool = False
):
    """Return the diagrams of :func:`training_set`'s table views, made mesh by mesh, and labels.

    For ``config.views == "table"``: each mesh's table views
    (:func:`~skslice.datasets.make_table_views` of that mesh alone: a view's
    random stream depends on the seed, the mesh's name and the view's index
    only) and their occluded copies (cut as in :func:`training_set`, by the
    view's index in the whole set) are turned into diagrams with ``featurizer``
    before the next mesh is rendered. The result is
    ``DiagramBatch.from_records(featurizer.transform(training_set(...)[0]))``,
    in memory that holds one mesh's clouds at a time.
    """
    from .._descriptor import DiagramBatch
    from ..datasets import make_table_views
    from ..datasets._occlusion import occluded_copies

    if config.views != "table":
        raise ValueError(
            f"table_diagrams makes table views (views='table'), got views={config.views!r}"
        )
    base_seed = 0 if config.random_state is None else config.random_state
    parts, names, first = [], [], 0
    for name, mesh in meshes.items():
        views, y = make_table_views(
            {name: mesh}, **config.table_options(), n_jobs=n_jobs, progress=verbose
        )
        batches = [views] + [
            occluded_copies(views, base_seed + 1 + c, first, hidden=config.occluded_hidden)
            for c in range(config.occluded_copies)
        ]
        first += len(views)
        names.append(np.asarray(y))
        parts.append([_diagrams_in_chunks(featurizer, drained(b), n_jobs, 256) for b in batches])
        del views, batches
    if not parts:
        raise ValueError("no training views")
    # the training set's order: all views, then all first copies, and so on
    ordered = [p[k] for k in range(1 + config.occluded_copies) for p in parts]
    return DiagramBatch.concatenate(ordered), np.tile(
        np.concatenate(names), 1 + config.occluded_copies
    )


class _DescribedChunk:
    """A task: render a chunk of training views, occlude copies of them, keep their diagrams.

    Returns one :class:`~skslice._descriptor.DiagramBatch` for the chunk's
    views and one for each of their occluded copies (copy ``c`` of view
    ``i``: :func:`~skslice.datasets._occlusion.occluded_copies` with seed
    ``base_seed + c`` and the view's index ``i`` in the training set).
    """

    def __init__(self, featurizer, base_seed: int, copies: int, hidden: tuple):
        self.featurizer, self.base_seed, self.copies = featurizer, base_seed, copies
        self.hidden = hidden

    def __call__(self, chunk, first: int) -> list:
        from .._descriptor import DiagramBatch
        from ..datasets._occlusion import occluded_copies

        views = chunk()
        parts = [views] + [
            occluded_copies(views, self.base_seed + 1 + c, first, hidden=self.hidden)
            for c in range(self.copies)
        ]
        return [DiagramBatch.from_records(self.featurizer.transform(p)) for p in parts]


def training_diagrams(meshes: Mapping, config: TrainingConfig, featurizer, *, n_jobs=None):
    """Return the diagrams of :func:`training_set`'s views, made chunk by chunk, and the labels.

    For a grid configuration (``config.views == "grid"``): each task renders
    a chunk of viewpoints of one mesh (:class:`~skslice.datasets._training.ViewChunk`),
    makes their occluded copies and turns all of them into diagrams with a
    single-threaded copy of ``featurizer`` (``slicing_pipeline()[:3]``, its
    parameters validated before any view is rendered; ``featurizer`` is left
    as it is), in this process or on joblib/Dask workers; only the diagrams
    come back. The result is
    ``DiagramBatch.from_records(featurizer.transform(training_set(...)[0]))``,
    bit for bit, in memory that grows with the views' diagrams, not their clouds.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import slicing_pipeline
    >>> from skslice.datasets import load_meshes
    >>> from skslice.training import TrainingConfig, training_set
    >>> from skslice.training._train import training_diagrams
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> cfg = TrainingConfig(views="grid", azimuth_step=180, elevation_step=80, mirror=False)
    >>> D, y = training_diagrams(meshes, cfg, slicing_pipeline()[:3])
    >>> X, y_all = training_set(meshes, cfg)
    >>> len(D), bool((y == y_all).all())
    (24, True)
    """
    from joblib import Parallel, delayed

    from .._descriptor import DiagramBatch
    from .._parallel import parallel_workers
    from ..datasets._training import view_chunks

    if config.views != "grid":
        raise ValueError(
            f"training_diagrams makes grid views (views='grid'), got views={config.views!r}"
        )
    describer = _describer(featurizer)
    chunks, names = view_chunks(meshes, **config.view_options(), n_jobs=n_jobs, intrinsics=None)
    base_seed = 0 if config.random_state is None else config.random_state
    task = _DescribedChunk(describer, base_seed, config.occluded_copies, config.occluded_hidden)
    firsts = np.concatenate(([0], np.cumsum([c.n_views for c in chunks])))[:-1].tolist()
    if parallel_workers(n_jobs) == 0:
        parts = [task(c, f) for c, f in zip(chunks, firsts)]
    else:
        jobs = (delayed(_run_chunk)(task, _Chunk([c]), f) for c, f in zip(chunks, firsts))
        parts = list(Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator")(jobs))
    if not parts:
        raise ValueError("no training views")
    # the training set's order: all views, then all first copies, and so on
    ordered = [p[k] for k in range(1 + config.occluded_copies) for p in parts]
    return DiagramBatch.concatenate(ordered), np.tile(names, 1 + config.occluded_copies)


def _run_chunk(task, box, first: int) -> list:
    return task(box.items[0], first)
