"""Work handed to joblib in chunks of many clouds, results in input order."""

from __future__ import annotations

import copy
import itertools
import numbers
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from joblib import Parallel, delayed, effective_n_jobs
from sklearn.utils.validation import check_is_fitted

__all__ = ["chunked_map", "drained", "fit_in_chunks", "parallel_workers", "transform_in_chunks"]


def parallel_workers(n_jobs: int | None) -> int:
    """Workers to cut the work for, or 0 to run it in this process.

    ``n_jobs`` follows joblib (and scikit-learn): None means 1 unless a
    ``joblib.parallel_config`` context sets the backend or ``n_jobs``; under
    the Dask backend any ``n_jobs`` but 1 means all threads of the cluster.
    One worker means this process (joblib too runs a one-worker pool here).
    """
    workers = effective_n_jobs(n_jobs)
    return workers if workers > 1 else 0


def chunked_map(
    func: Callable[[list], list],
    items: Sequence[Any],
    n_jobs: int | None,
    *,
    min_chunk: int = 16,
) -> list:
    """Apply ``func`` (list -> list of the same length) to chunks of ``items``.

    ``n_jobs`` as in :func:`parallel_workers`; under the Dask backend the
    worker count is the cluster's thread count. With no workers, or a batch
    too small to split, ``func`` runs once in this process. Otherwise the
    items are cut into a few contiguous chunks per worker (at least
    ``min_chunk`` items each), so that a remote backend pays its overhead once
    per chunk, and the results are concatenated in input order. ``func`` and
    the items travel to the workers by pickle: ``func`` must be a module-level
    function or an instance of a module-level class holding only picklable
    state.
    """
    items = list(items)
    n = len(items)
    workers = parallel_workers(n_jobs)
    if workers == 0 or n < 2 * min_chunk:
        return list(func(items))
    parts = Parallel(n_jobs=n_jobs, batch_size=1)(
        delayed(_run)(func, _Chunk(items[a:b])) for a, b in _bounds(n, workers, min_chunk)
    )
    return [r for part in parts for r in part]


class _Chunk:
    """Items of one task, in a box that joblib's Dask backend scatters to a worker.

    joblib sends an argument that is weak-referenceable and larger than 1 kB
    (by ``dask.sizeof``) to the workers with ``client.scatter`` instead of
    embedding it in the task graph, which the scheduler would unpickle and
    pickle again; a plain list qualifies for neither.
    """

    __slots__ = ("__weakref__", "items")

    def __init__(self, items: list):
        self.items = items

    def __sizeof__(self) -> int:
        return 1024 + sum(_nbytes(item) for item in self.items)


def _nbytes(item) -> int:
    if isinstance(item, np.ndarray):
        return item.nbytes
    points = getattr(item, "points", None)
    return 1024 + (points.nbytes if isinstance(points, np.ndarray) else 0)


def _run(func: Callable, chunk: _Chunk):
    return func(chunk.items)


def _bounds(n: int, workers: int, min_chunk: int) -> list[tuple[int, int]]:
    """Contiguous chunks of ``range(n)``: about four per worker, ``min_chunk`` items at least."""
    n_chunks = max(1, min(4 * workers, n // min_chunk))
    bounds = [round(i * n / n_chunks) for i in range(n_chunks + 1)]
    return [(a, b) for a, b in itertools.pairwise(bounds) if b > a]


class _Apply:
    """A chunk task: one method of a fitted estimator, run in one process."""

    def __init__(self, estimator, method: str):
        self.estimator, self.method = estimator, method

    def __call__(self, chunk: list):
        return getattr(self.estimator, self.method)(chunk)


class _Diagrams:
    """A chunk task: the diagram steps of a pipeline, and only the diagrams back."""

    def __init__(self, featurizer):
        self.featurizer = featurizer

    def __call__(self, chunk: list):
        from ._descriptor import DiagramBatch

        return DiagramBatch.from_records(self.featurizer.transform(chunk))


def _concatenate(parts: list):
    from ._descriptor import DescriptorBatch, DiagramBatch

    if all(isinstance(p, DiagramBatch) for p in parts):
        return DiagramBatch.concatenate(parts)
    if all(isinstance(p, DescriptorBatch) for p in parts):
        return DescriptorBatch.concatenate(parts)
    if all(isinstance(p, np.ndarray) for p in parts):
        return np.concatenate(parts)
    return [r for part in parts for r in part]


def transform_in_chunks(
    estimator,
    X: Sequence[Any],
    n_jobs: int | None = None,
    *,
    method: str = "transform",
    min_chunk: int = 64,
):
    """Apply a fitted estimator (e.g. the descriptor part of a pipeline) to ``X`` in chunks.

    Unlike the transformers' own ``n_jobs``, which hand every step's input to
    the workers and take its output back, each chunk of ``X`` goes to a worker
    once and only the result of the whole ``method`` comes back: with a
    remote backend (Dask) the clouds cross the network once, and the small
    descriptors return. Inside a chunk every ``n_jobs`` parameter of the
    estimator is 1. Results are concatenated in input order: lists,
    arrays, or a :class:`~skslice.DescriptorBatch`; equal to
    ``getattr(estimator, method)(X)``.

    Parameters
    ----------
    estimator : fitted estimator or Pipeline
        Whose results do not depend on the other samples of the batch (all
        skslice transformers once fitted; the library's ``predict``).
    X : sequence
        The samples (clouds).
    n_jobs : int, default=None
        As :func:`parallel_workers`; under ``joblib.parallel_config(backend="dask")``
        the chunks run on the cluster.
    method : str, default="transform"
        The method to apply ("transform", "predict", "predict_proba", ...).
    min_chunk : int, default=64
        Fewest samples per chunk.

    Returns
    -------
    result : list, ndarray or DescriptorBatch
        What ``method`` returns for the whole of ``X``.

    Examples
    --------
    >>> import joblib
    >>> import numpy as np
    >>> import open3d as o3d
    >>> from skslice import slicing_pipeline, transform_in_chunks
    >>> from skslice.datasets import make_training_views
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.2)
    >>> X, _ = make_training_views({"box": box}, azimuth_step=180, elevation_step=80,
    ...                            progress=False)
    >>> featurizer = slicing_pipeline()[:-1].fit(X)
    >>> with joblib.parallel_config(backend="threading"):
    ...     D = transform_in_chunks(featurizer, X, n_jobs=2, min_chunk=4)
    >>> len(D), bool(np.array_equal(np.asarray(D), np.asarray(featurizer.transform(X))))
    (24, True)
    """
    if not hasattr(estimator, "get_params") or not hasattr(estimator, "set_params"):
        raise TypeError(
            "estimator must be a scikit-learn estimator or Pipeline, "
            f"got {type(estimator).__name__}"
        )
    if not isinstance(method, str) or not callable(getattr(estimator, method, None)):
        raise ValueError(f"{type(estimator).__name__} has no method {method!r}")
    if isinstance(min_chunk, bool) or not isinstance(min_chunk, numbers.Integral) or min_chunk < 1:
        raise ValueError(f"min_chunk must be a positive integer, got {min_chunk!r}")
    check_is_fitted(estimator)
    func = _Apply(_single_threaded(estimator), method)
    items = list(X)
    workers = parallel_workers(n_jobs)
    if workers == 0 or len(items) < 2 * min_chunk:
        return func(items)
    parts = Parallel(n_jobs=n_jobs, batch_size=1)(
        delayed(_run)(func, _Chunk(items[a:b])) for a, b in _bounds(len(items), workers, min_chunk)
    )
    return _concatenate(parts)


def _single_threaded(estimator):
    """Return a copy of ``estimator`` with every ``n_jobs`` parameter set to 1."""
    single = copy.deepcopy(estimator)
    keys = [k for k in single.get_params(deep=True) if k == "n_jobs" or k.endswith("__n_jobs")]
    return single.set_params(**dict.fromkeys(keys, 1))


def _describer(featurizer):
    """Return the single-threaded copy of a pipeline's diagram steps that describes views.

    The steps (normalise, slice, diagrams) learn nothing; their parameters are validated here,
    so that a bad one fails before any view is rendered or described. ``featurizer`` itself is
    left as it is: :func:`fit_on_diagrams` sets the pipeline's steps as fitted.
    """
    single = _single_threaded(featurizer)
    for _, step in single.steps:
        step._validate_params()
    return single


def drained(items: list):
    """Return the items of ``items`` in order, each removed from the list as it is handed out.

    A caller that owns a list of many clouds passes ``drained(X)`` to
    :func:`fit_in_chunks` so that each cloud is freed once described.

    Examples
    --------
    >>> from skslice._parallel import drained
    >>> X = [1, 2, 3]
    >>> list(drained(X)), X
    ([1, 2, 3], [])
    """
    items.reverse()
    while items:
        yield items.pop()


def _chunks(items: Iterable, size: int):
    it = iter(items)
    while chunk := list(itertools.islice(it, size)):
        yield chunk


def _diagrams_in_chunks(featurizer, X: Iterable, n_jobs, chunk_size: int):
    """Return the DiagramBatch of ``X``, chunk by chunk, in this process or on workers."""
    func = _Diagrams(_describer(featurizer))
    if parallel_workers(n_jobs) == 0:
        parts = [func(chunk) for chunk in _chunks(X, chunk_size)]
    else:
        tasks = (delayed(_run)(func, _Chunk(chunk)) for chunk in _chunks(X, chunk_size))
        parts = list(Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator")(tasks))
    if not parts:
        raise ValueError("X is empty: expected at least one training view")
    return _concatenate(parts)


def fit_in_chunks(
    pipeline,
    X: Iterable,
    y,
    n_jobs: int | None = None,
    *,
    chunk_size: int = 256,
    verbose: bool = False,
    groups=None,
    view_kinds=None,
):
    """Fit a :func:`~skslice.slicing_pipeline` on many clouds without holding their descriptors.

    The clouds are turned into diagrams chunk by chunk (normalise, slice,
    diagrams: in this process or on joblib/Dask workers, as
    :func:`transform_in_chunks`) and only the diagrams and what the library
    needs of each view are kept; the clouds of a chunk are dropped once
    described (``X`` may be an iterator that makes them). The images are made
    when the library reads them, chunk by chunk
    (:meth:`~skslice.PersistenceImager.transform_deferred`). The fitted
    pipeline is the same, bit for bit, as ``pipeline.fit(X, y)``; memory grows
    with the number of views by a few hundred bytes per view instead of the
    clouds, their slices and their images.

    Parameters
    ----------
    pipeline : Pipeline
        A slicing pipeline (steps ``normalize``, ``slice``, ``persistence``,
        ``image``, ``library``); fitted in place.
    X : iterable of ObjectCloud
        The training views (a list, or an iterator consumed once).
    y : array-like of shape (n_samples,)
        Their labels.
    n_jobs : int, default=None
        Workers for the diagrams, as :func:`parallel_workers` (the Dask
        backend under ``joblib.parallel_config(backend="dask")``); the
        library's own ``n_jobs`` is its parameter.
    chunk_size : int, default=256
        Views described together (one task on a worker).
    verbose : bool, default=False
        Report the time of the diagrams and of the library on stderr.
    groups : array-like of shape (n_samples,), default=None
        The library's calibration groups (:meth:`ObjectUnityLibrary.fit
        <skslice.ObjectUnityLibrary.fit>`).
    view_kinds : array-like of shape (n_samples,), default=None
        The kind of each view (:meth:`ObjectUnityLibrary.fit
        <skslice.ObjectUnityLibrary.fit>`), for the automatic unknown thresholds.

    Returns
    -------
    pipeline : Pipeline
        The fitted ``pipeline``.

    Examples
    --------
    >>> import numpy as np
    >>> import open3d as o3d
    >>> from skslice import fit_in_chunks, slicing_pipeline
    >>> from skslice.datasets import make_training_views
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.2),
    ...           "slab": o3d.geometry.TriangleMesh.create_box(0.2, 0.1, 0.05)}
    >>> X, y = make_training_views(meshes, azimuth_step=90, elevation_step=80, progress=False)
    >>> pipe = fit_in_chunks(slicing_pipeline(library__view_sets=None), X, y, chunk_size=10)
    >>> ref = slicing_pipeline(library__view_sets=None).fit(X, y)
    >>> bool(np.array_equal(pipe.predict_proba(X), ref.predict_proba(X)))
    True
    """
    if (
        isinstance(chunk_size, bool)
        or not isinstance(chunk_size, numbers.Integral)
        or chunk_size < 1
    ):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    names = [name for name, _ in pipeline.steps]
    if names[-2:] != ["image", "library"] or len(names) != 5:
        raise ValueError(
            f"fit_in_chunks needs a slicing_pipeline (normalize, slice, persistence, image, "
            f"library), got steps {names}"
        )
    t0 = time.perf_counter()
    diagrams = _diagrams_in_chunks(pipeline[:3], X, n_jobs, chunk_size)
    if verbose:
        print(
            f"[fit_in_chunks] diagrams of {len(diagrams)} views: {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
        )
    return fit_on_diagrams(
        pipeline, diagrams, y, groups=groups, view_kinds=view_kinds, verbose=verbose
    )


def fit_on_diagrams(pipeline, diagrams, y, *, groups=None, view_kinds=None, verbose: bool = False):
    """Fit the image and library steps of a slicing pipeline on the views' diagrams.

    The second half of :func:`fit_in_chunks`: the images are made when the
    library reads them, chunk by chunk. The diagram steps are set as fitted
    here, the one place that does it for :func:`fit_in_chunks` and
    :func:`~skslice.training.train_library` (they have no fitted state).

    Parameters
    ----------
    pipeline : Pipeline
        A slicing pipeline; fitted in place.
    diagrams : DiagramBatch
        The diagrams and view information of the training views.
    y : array-like of shape (n_samples,)
        Their labels.
    groups : array-like of shape (n_samples,), default=None
        The library's calibration groups.
    view_kinds : array-like of shape (n_samples,), default=None
        The kind of each view, for the library's automatic unknown thresholds.
    verbose : bool, default=False
        Report the time on stderr.

    Returns
    -------
    pipeline : Pipeline
        The fitted ``pipeline``.
    """
    for _, step in pipeline[:3].steps:
        step.fit(None)
    t0 = time.perf_counter()
    imager, library = pipeline.named_steps["image"], pipeline.named_steps["library"]
    imager.fit(diagrams)
    library.fit(imager.transform_deferred(diagrams), y, groups=groups, view_kinds=view_kinds)
    if verbose:
        print(
            f"[fit_in_chunks] images and library: {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
        )
    return pipeline
