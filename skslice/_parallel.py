"""Work handed to joblib in chunks of many clouds, results in input order."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from joblib import Parallel, delayed, effective_n_jobs
from joblib._parallel_backends import (
    LokyBackend,
    MultiprocessingBackend,
    SequentialBackend,
    ThreadingBackend,
)
from joblib.parallel import get_active_backend

__all__ = ["chunked_map", "parallel_workers"]

_LOCAL_BACKENDS = (LokyBackend, MultiprocessingBackend, SequentialBackend, ThreadingBackend)


def parallel_workers(n_jobs: int | None) -> int:
    """Workers to cut the work for, or 0 to run it in this process.

    ``n_jobs`` follows joblib (and scikit-learn): None means 1 unless a
    ``joblib.parallel_config`` context sets the backend or ``n_jobs``. With
    one worker of a local backend (loky, threading, ...) the work runs here;
    with a remote backend such as Dask's it goes to the cluster even when the
    cluster has a single worker, unless ``n_jobs`` is 1.
    """
    if n_jobs == 1:
        return 0
    workers = effective_n_jobs(n_jobs)
    if workers > 1:
        return workers
    backend, _ = get_active_backend()
    return 0 if isinstance(backend, _LOCAL_BACKENDS) else 1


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
    n_chunks = max(1, min(4 * workers, n // min_chunk))
    bounds = [round(i * n / n_chunks) for i in range(n_chunks + 1)]
    parts = Parallel(n_jobs=n_jobs)(
        delayed(func)(items[a:b]) for a, b in zip(bounds[:-1], bounds[1:]) if b > a
    )
    return [r for part in parts for r in part]
