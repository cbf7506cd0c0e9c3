"""Work handed to joblib in chunks of many clouds, results in input order."""

from __future__ import annotations

import copy
import numbers
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from joblib import Parallel, delayed, effective_n_jobs
from sklearn.utils.validation import check_is_fitted

__all__ = ["chunked_map", "parallel_workers", "transform_in_chunks"]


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

    __slots__ = ("items", "__weakref__")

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
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


class _Apply:
    """A chunk task: one method of a fitted estimator, run in one process."""

    def __init__(self, estimator, method: str):
        self.estimator, self.method = estimator, method

    def __call__(self, chunk: list):
        return getattr(self.estimator, self.method)(chunk)


def _concatenate(parts: list):
    from ._descriptor import DescriptorBatch

    first = parts[0]
    if all(isinstance(p, DescriptorBatch) for p in parts):
        return DescriptorBatch(
            np.vstack([p.features for p in parts]),
            np.concatenate([p.n_observed_slices for p in parts]),
            first.image_shape,
            occluded=np.concatenate([p.occluded for p in parts]),
            view_sets=[v for p in parts for v in p.view_sets],
            face_areas=np.vstack([p.face_areas for p in parts]),
            viewed_face=np.concatenate([p.viewed_face for p in parts]),
        )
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
    single = copy.deepcopy(estimator)
    keys = [k for k in single.get_params(deep=True) if k == "n_jobs" or k.endswith("__n_jobs")]
    single.set_params(**dict.fromkeys(keys, 1))
    func = _Apply(single, method)
    items = list(X)
    workers = parallel_workers(n_jobs)
    if workers == 0 or len(items) < 2 * min_chunk:
        return func(items)
    parts = Parallel(n_jobs=n_jobs, batch_size=1)(
        delayed(_run)(func, _Chunk(items[a:b]))
        for a, b in _bounds(len(items), workers, min_chunk)
    )
    return _concatenate(parts)
