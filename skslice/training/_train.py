"""Training a library from meshes: training views, then the fitted slicing pipeline."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .._parallel import drained, fit_in_chunks
from .._pipeline import slicing_pipeline
from ._config import TrainingConfig

__all__ = ["train_library", "training_groups", "training_set"]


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
    (:func:`~skslice.datasets.occlude_views` with ``hidden=config.occluded_hidden``, seeds
    ``random_state + 1, + 2, ...``).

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
    >>> cfg = TrainingConfig(azimuth_step=180, elevation_step=160, mirror=False)
    >>> X, y = training_set(meshes, cfg)
    >>> len(X), sum(c.occluded is True for c in X)
    (16, 8)
    """
    from ..datasets import make_table_views, make_training_views, occlude_views

    config = _check_config(config)
    if config.views == "grid":
        X, y = make_training_views(
            meshes, **config.view_options(), n_jobs=n_jobs, progress=verbose
        )
    else:
        X, y = make_table_views(meshes, **config.table_options(), n_jobs=n_jobs, progress=verbose)
    labels = np.asarray(y)
    base_seed = 0 if config.random_state is None else config.random_state
    copies = [
        occlude_views(X, hidden=config.occluded_hidden, random_state=base_seed + 1 + copy)
        for copy in range(config.occluded_copies)
    ]
    return list(X) + [c for part in copies for c in part], np.tile(labels, 1 + len(copies))


def training_groups(n_views: int, config: TrainingConfig | None = None) -> np.ndarray:
    """Return the group ids of the views :func:`training_set` returns: one per viewpoint.

    A viewpoint's mirrorings and its occluded copies share its group (they are
    near-copies), so that the library's calibration split
    (:meth:`skslice.ObjectUnityLibrary.fit`, ``groups``) keeps them together.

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
    >>> training_groups(16, TrainingConfig(occluded_copies=1, mirror=True)).tolist()
    [0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1]
    """
    config = _check_config(config)
    copies = 1 + int(config.occluded_copies)
    per_view = 4 if config.mirror else 1
    if n_views % (copies * per_view):
        raise ValueError(
            f"{n_views} views are not {copies} copies of whole sets of {per_view} mirrorings"
        )
    return np.tile(np.arange(n_views // copies) // per_view, copies)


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
    ``benchmarks/bench_descriptor.py``).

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
    pipe = slicing_pipeline(n_jobs=n_jobs, **config.pipeline_params)
    X, y = training_set(meshes, config, n_jobs=n_jobs, verbose=verbose)
    groups = training_groups(len(X), config)
    try:
        # chunk by chunk: each view is dropped once turned into diagrams, and the
        # images are made when the library reads them (the same fit as pipe.fit)
        fit_in_chunks(pipe, drained(X), y, n_jobs=n_jobs, verbose=verbose, groups=groups)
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
