"""Slices: cut a normalised cloud along z into slabs."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from . import _kernels
from ._base import RecordTransformer
from ._cloud import ObjectCloud, _joined_rows, as_object_cloud, check_batch
from ._parallel import chunked_map

__all__ = ["Slicer", "slice_cloud", "slice_clouds"]

#: More slices than this for one cloud is taken as a unit mistake.
MAX_SLICES = 10_000


#: Clouds are sliced in groups of about this many points (cache-sized temporaries).
GROUP_POINTS = 1 << 15

#: With the compiled kernels (which pass over one cloud at a time) groups are
#: this many times larger, to spread the per-group work over more clouds.
COMPILED_GROUPS = 16


def _stable_order(key: np.ndarray) -> np.ndarray:
    """``argsort(key, kind="stable")`` of non-negative integer keys (radix sort when small)."""
    top = int(key.max()) if key.size else 0
    for dtype in (np.uint8, np.uint16):
        if top <= np.iinfo(dtype).max:
            return np.argsort(key.astype(dtype), kind="stable")
    return np.argsort(key, kind="stable")


def _too_many_slices(points: np.ndarray, thickness: float) -> ValueError:
    z = points[:, 2] - points[:, 2].min()
    n = int(np.floor(z.max() / thickness)) + 1
    return ValueError(
        f"thickness {thickness!r} cuts a cloud of height {float(z.max()):.4g} into "
        f"{n} slices (more than {MAX_SLICES}); is the cloud in metres?"
    )


def _split_slices(xy: np.ndarray, counts: np.ndarray, n_slices: np.ndarray, empty: str):
    """Return, per cloud, the tuple of its slices: views of ``xy`` cut at the slice counts."""
    if empty == "drop":
        owner = np.repeat(np.arange(n_slices.size), n_slices)
        kept = counts > 0
        n_slices = np.bincount(owner[kept], minlength=n_slices.size)
        counts = counts[kept]
    ends = np.cumsum(counts).tolist()
    parts = [xy[a:b] for a, b in zip([0, *ends[:-1]], ends)]
    out, at = [], 0
    for k in n_slices.tolist():
        out.append(tuple(parts[at : at + k]))
        at += k
    return out


def _slice_group(points: list, thickness: float, empty: str) -> list[tuple]:
    """Return the slices of a group of clouds: all their points cut and sorted at once."""
    m = len(points)
    sizes = np.fromiter((p.shape[0] for p in points), dtype=np.int64, count=m)
    starts = np.zeros(m, dtype=np.int64)
    np.cumsum(sizes[:-1], out=starts[1:])
    if _kernels.enabled() and all(p.dtype == np.float64 for p in points):
        P = _joined_rows(points)  # the normaliser's records: one array already
        if P is None:
            P = np.concatenate(points)  # (N, 3)
        xy, key = np.empty((P.shape[0], 2)), np.empty(P.shape[0], dtype=np.int64)
        xy, counts, n_slices = _kernels.slice_sort(
            P, starts, sizes, thickness, MAX_SLICES, xy, key
        )
        if n_slices.size and n_slices[0] < 0:
            raise _too_many_slices(points[-1 - int(n_slices[0])], thickness)
        xy.setflags(write=False)
        return _split_slices(xy, counts, n_slices, empty)
    P = np.concatenate([p.T for p in points], axis=1)  # (3, N): contiguous rows
    lo = np.minimum.reduceat(P, starts, axis=1)
    z = P[2] - np.repeat(lo[2], sizes) if lo[2].any() else P[2]
    n_slices = np.floor(np.maximum.reduceat(z, starts) / thickness).astype(np.int64) + 1
    if n_slices.max() > MAX_SLICES:
        raise _too_many_slices(points[int(np.argmax(n_slices))], thickness)
    first = np.zeros(m, dtype=np.int64)  # the global number of each cloud's first slice
    np.cumsum(n_slices[:-1], out=first[1:])
    key = np.floor(z / thickness).astype(np.int64)
    key += np.repeat(first, sizes)
    # sorting by (cloud, slice) keeps every cloud within its own range of positions
    order = _stable_order(key)
    rows = np.take(P[:2], order, axis=1)  # (2, N): x and y in slice order
    for k in range(2):
        if lo[k].any():
            rows[k] -= np.repeat(lo[k], sizes)
    rows.setflags(write=False)
    xy = rows.T  # (N, 2), a view of the rows
    counts = np.bincount(key, minlength=int(n_slices.sum()))
    return _split_slices(xy, counts, n_slices, empty)


def slice_clouds(points: list, thickness: float, empty: str = "keep") -> list[tuple]:
    """Return the slices of many clouds; per cloud as :func:`slice_cloud`.

    The clouds are cut in groups of about :data:`GROUP_POINTS` points: one sort
    of all the group's points by (cloud, slice), stable, so that the points of a
    slice keep their order in the cloud.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._slicing import slice_clouds
    >>> a = np.array([[0.0, 0.0, 0.0], [0.01, 0.02, 0.05]])
    >>> b = np.array([[0.0, 0.0, 0.0], [0.02, 0.0, 0.13]])
    >>> [[s.shape[0] for s in slices] for slices in slice_clouds([a, b], 0.04)]
    [[1, 1], [1, 0, 0, 1]]
    """
    out: list = []
    group: list = []
    n = 0
    limit = GROUP_POINTS * (COMPILED_GROUPS if _kernels.enabled() else 1)
    for p in points:
        if group and n + p.shape[0] > limit:
            out.extend(_slice_group(group, thickness, empty))
            group, n = [], 0
        group.append(p)
        n += p.shape[0]
    if group:
        out.extend(_slice_group(group, thickness, empty))
    return out


def slice_cloud(points: np.ndarray, thickness: float, empty: str = "keep") -> tuple:
    """Return the (x, y) points of each slice of thickness ``thickness`` along z.

    Coordinates are measured from the cloud's minimum corner, so slice ``i``
    holds the points with ``i * thickness <= z - min(z) < (i + 1) * thickness``
    and x, y are shifted to start at 0 (a normalised cloud is unchanged).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._slicing import slice_cloud
    >>> pts = np.array([[0.0, 0.0, 0.0], [0.01, 0.02, 0.05], [0.02, 0.0, 0.13]])
    >>> [s.shape[0] for s in slice_cloud(pts, 0.04)]
    [1, 1, 0, 1]
    >>> [s.shape[0] for s in slice_cloud(pts, 0.04, empty="drop")]
    [1, 1, 1]
    """
    return _slice_group([points], thickness, empty)[0]


class Slicer(RecordTransformer):
    """Cut each cloud along z into slices of thickness ``thickness``.

    Slice ``i`` is ``S_i = {p : i * thickness <= p_z < (i + 1) * thickness}``,
    with z measured from the cloud's lowest point (a cloud out of
    :class:`ViewNormalizer` starts at 0 already). Each slice keeps the (x, y)
    coordinates of its points, measured from the cloud's minimum corner.

    Parameters
    ----------
    thickness : float, default=0.04
        Slice thickness ``sigma1`` in metres (the authors' 0.1 in units scaled
        by 2.5).
    empty : {"keep", "drop"}, default="keep"
        What to do with an empty band between two non-empty slices: keep it as
        an empty slice (the definition above), or drop it so that slice indices
        stay contiguous over occupied bands (what the authors' rounding does).
    n_jobs : int, default=None
        Number of joblib workers; clouds are handed over in chunks.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Slicer
    >>> pts = np.array([[0.0, 0.0, 0.0], [0.01, 0.02, 0.05], [0.02, 0.0, 0.09]])
    >>> out = Slicer(thickness=0.04).fit_transform([pts])
    >>> out[0].n_slices, [s.tolist() for s in out[0].slices][1]
    (3, [[0.01, 0.02]])
    """

    _parameter_constraints: dict = {
        "thickness": [Interval(Real, 0, None, closed="neither")],
        "empty": [StrOptions({"keep", "drop"})],
        "n_jobs": [None, Integral],
    }

    def __init__(self, thickness: float = 0.04, empty: str = "keep", n_jobs: int | None = None):
        self.thickness = thickness
        self.empty = empty
        self.n_jobs = n_jobs

    def transform(self, X) -> list[ObjectCloud]:
        """Slice each cloud.

        Parameters
        ----------
        X : list of ObjectCloud or of array-like of shape (n_points, 3)
            Normalised views (or plain point arrays).

        Returns
        -------
        clouds : list of ObjectCloud
            The input records with ``slices`` filled in.
        """
        self._validate_params()
        clouds = [as_object_cloud(c, i) for i, c in enumerate(check_batch(X))]
        # the workers get the points and send back only the slices, not whole records;
        # a view's turned record (ViewNormalizer(occluded_end="both")) is sliced after them
        turned = [i for i, c in enumerate(clouds) if c.turned is not None]
        points = [c.points for c in clouds] + [clouds[i].turned.points for i in turned]
        slices = chunked_map(_Slice(float(self.thickness), self.empty), points, self.n_jobs)
        out = [c._evolve(slices=s, diagrams=None) for c, s in zip(clouds, slices)]
        for i, s in zip(turned, slices[len(clouds) :]):
            out[i] = out[i]._evolve(turned=clouds[i].turned._evolve(slices=s, diagrams=None))
        return out


class _Slice:
    def __init__(self, thickness: float, empty: str):
        self.thickness, self.empty = thickness, empty

    def __call__(self, points: list) -> list:
        return slice_clouds(points, self.thickness, self.empty)
