"""Slices: cut a normalised cloud along z into slabs (DESIGN.md §1.3)."""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from ._base import RecordTransformer
from ._cloud import ObjectCloud, as_object_cloud, check_batch
from ._parallel import chunked_map

__all__ = ["Slicer", "slice_cloud"]

#: More slices than this for one cloud is taken as a unit mistake.
MAX_SLICES = 10_000


def slice_cloud(points: np.ndarray, thickness: float, empty: str = "keep") -> tuple:
    """The (x, y) points of each slice of thickness ``thickness`` along z.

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
    P = points.T  # (3, n) rows: reductions along contiguous rows are fast
    if not P.flags.c_contiguous:
        P = np.ascontiguousarray(P)
    lo = P.min(axis=1)
    z = P[2] - lo[2] if lo[2] else P[2]
    n_slices = int(np.floor(z.max() / thickness)) + 1
    if n_slices > MAX_SLICES:
        raise ValueError(
            f"thickness {thickness!r} cuts a cloud of height {z.max():.4g} into "
            f"{n_slices} slices (more than {MAX_SLICES}); is the cloud in metres?"
        )
    idx = np.floor(z / thickness).astype(np.int16)  # MAX_SLICES < 2**15
    order = np.argsort(idx, kind="stable")  # a radix sort for 16-bit keys
    xy = np.empty((P.shape[1], 2))
    for k in range(2):
        xy[:, k] = P[k, order] - lo[k] if lo[k] else P[k, order]
    counts = np.bincount(idx, minlength=int(idx.max()) + 1)
    if empty == "drop":
        counts = counts[counts > 0]
    xy.setflags(write=False)
    return tuple(np.split(xy, np.cumsum(counts)[:-1]))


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
        "n_jobs": [None, int],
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
        # the workers get the points and send back only the slices, not whole records
        slices = chunked_map(
            _Slice(float(self.thickness), self.empty), [c.points for c in clouds], self.n_jobs
        )
        return [c._evolve(slices=s, diagrams=None) for c, s in zip(clouds, slices)]


class _Slice:
    def __init__(self, thickness: float, empty: str):
        self.thickness, self.empty = thickness, empty

    def __call__(self, points: list) -> list:
        return [slice_cloud(p, self.thickness, self.empty) for p in points]
