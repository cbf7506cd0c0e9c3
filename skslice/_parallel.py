"""Work handed to joblib in chunks of many clouds, results in input order."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from joblib import Parallel, delayed, effective_n_jobs

__all__ = ["chunked_map"]


def chunked_map(
    func: Callable[[list], list],
    items: Sequence[Any],
    n_jobs: int | None,
    *,
    min_chunk: int = 16,
) -> list:
    """Apply ``func`` (list -> list of the same length) to chunks of ``items``.

    With ``n_jobs`` None or 1, or a batch too small to split, ``func`` runs
    once in this process. Otherwise the items are cut into a few contiguous
    chunks per worker (at least ``min_chunk`` items each), so that a remote
    joblib backend pays its overhead once per chunk, and the results are
    concatenated in input order.
    """
    items = list(items)
    n = len(items)
    workers = 1 if n_jobs is None else effective_n_jobs(n_jobs)
    if workers <= 1 or n < 2 * min_chunk:
        return list(func(items))
    n_chunks = max(1, min(4 * workers, n // min_chunk))
    bounds = [round(i * n / n_chunks) for i in range(n_chunks + 1)]
    parts = Parallel(n_jobs=n_jobs)(
        delayed(func)(items[a:b]) for a, b in zip(bounds[:-1], bounds[1:]) if b > a
    )
    return [r for part in parts for r in part]
