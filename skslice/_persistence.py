"""Per-slice persistence diagrams of the slicing filtration.

Inside a slice, x is binned into columns of width ``sigma2``; column ``j``
(``j = floor(x / sigma2)``) gets an *origin* point (its lowest y, at
``x_j = (j + 1) * sigma2``) and a *termination* point (its highest y); the
slice points of the column are snapped to ``x_j``. The filtration value of an
edge between two points ``a, b`` is

* 0 between two termination points,
* ``x_j + |a_y - b_y|`` between two points of the same column, unless one is a
  slice point and the other a termination point,
* infinity otherwise,

and a vertex has value ``x_j`` (0 for a termination point). The diagram is the
0-dimensional persistent homology of that filtration, with, for every distinct
birth, only the point of largest persistence kept.

Closed form. The termination points form one component at 0 (the essential
class, which this module leaves out). A column's slice and origin points are
born at ``x_j`` and can reach the termination component only through the
origin–termination edge, of value ``x_j + (max_y - min_y)``; every other
merge inside the column joins two components of the same birth ``x_j`` and
has smaller persistence, so the distinct-birth filter removes it. Hence the
kept diagram has exactly one point per column with distinct y values:
``(x_j, x_j + max_y - min_y)``. ``method="exact"`` computes that directly,
vectorised over all slices of all clouds; ``method="gudhi"`` builds the
filtration with gudhi and is the reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from . import _kernels
from ._base import RecordTransformer
from ._cloud import ObjectCloud, _as_2col_tuple, _joined_rows, check_batch
from ._parallel import chunked_map

__all__ = ["SliceDiagrams", "SlicePersistence", "exact_diagrams", "gudhi_diagram"]


@dataclass(frozen=True, eq=False)
class SliceDiagrams:
    """Slices and their diagrams for input given as plain arrays (no cloud record).

    Parameters
    ----------
    slices : tuple of ndarray of shape (m_i, 2)
        The (x, y) points of each slice.
    diagrams : tuple of ndarray of shape (d_i, 2)
        One (birth, death) diagram per slice.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import SlicePersistence
    >>> one_slice = np.array([[0.0, 0.0], [0.0, 0.03]])
    >>> out = SlicePersistence(column_width=0.01).transform([[one_slice]])
    >>> out[0].diagrams[0]
    array([[0.01, 0.04]])
    """

    slices: tuple
    diagrams: tuple

    occluded = None
    view_set = None
    view_sets = ()
    box_extent = None
    face_areas = None
    viewed_face = None

    @property
    def n_slices(self) -> int:
        """The number of slices (of diagrams)."""
        return len(self.diagrams)


def _column_index(x: np.ndarray, column_width: float) -> np.ndarray:
    """Column of each x: ``floor(x / column_width)`` as int64 (column j is born at (j+1) w)."""
    t = x / column_width
    np.floor(t, out=t)
    return t.astype(np.int64)


def _compiled_diagrams(xy: np.ndarray, sizes: np.ndarray, column_width: float) -> list | None:
    """Return the diagrams of the slices of ``xy`` by the kernel; None where it does not apply.

    The kernel keeps one buffer of the columns of a slice: for x beyond a few
    million columns (not a normalised cloud) the numpy path groups by sorting.
    A negative x also gives None (the caller names the slice).
    """
    if not _kernels.enabled() or xy.dtype != np.float64:
        return None
    limit = 4 * xy.shape[0] + 65536
    dgm, per_slice, status = _kernels.column_extents(xy, sizes, column_width, limit)
    if status:
        return None
    ends = np.cumsum(per_slice).tolist()
    return [dgm[a:b] for a, b in zip([0, *ends[:-1]], ends)]


def _numpy_diagrams(xy: np.ndarray, sizes: np.ndarray, column_width: float) -> list:
    """Return the diagrams of the slices of ``xy`` (``sizes`` points each), in numpy."""
    n_slices = sizes.size
    col = _column_index(xy[:, 0], column_width)
    n_cols = int(col.max()) + 1
    key = np.repeat(np.arange(0, n_slices * n_cols, n_cols, dtype=np.int64), sizes)
    key += col  # slice * n_cols + column
    y = xy[:, 1]
    n_keys = n_slices * n_cols
    if n_keys <= 4 * key.size + 65536:
        # dense keys: per-column extremes by unbuffered scatter, no sort
        ymax = np.full(n_keys, -np.inf)
        ymin = np.full(n_keys, np.inf)
        np.maximum.at(ymax, key, y)
        np.minimum.at(ymin, key, y)
        pers = ymax - ymin  # -inf for empty columns
        gkey = np.flatnonzero(pers > 0)
        pers = pers[gkey]
    else:  # very sparse keys: group by sorting
        order = np.argsort(key)
        key = key[order]
        y = y[order]
        starts = np.flatnonzero(np.concatenate(([True], key[1:] != key[:-1])))
        pers = np.maximum.reduceat(y, starts) - np.minimum.reduceat(y, starts)
        keep = pers > 0
        gkey = key[starts][keep]
        pers = pers[keep]
    birth = (gkey % n_cols + 1) * column_width
    dgm = np.column_stack([birth, birth + pers])
    per_slice = np.bincount(gkey // n_cols, minlength=n_slices)
    return np.split(dgm, np.cumsum(per_slice)[:-1])


def exact_diagrams(per_cloud_slices: list, column_width: float) -> list[tuple]:
    """Return the closed-form diagrams of many clouds at once.

    Parameters
    ----------
    per_cloud_slices : list of sequence of ndarray of shape (m, 2)
        For each cloud, the (x, y) points of its slices (x >= 0).
    column_width : float
        Column width ``sigma2``.

    Returns
    -------
    diagrams : list of tuple of ndarray of shape (d, 2)
        For each cloud, one (birth, death) diagram per slice, points sorted by
        birth; zero-persistence points and the essential class left out.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import exact_diagrams
    >>> s = np.array([[0.001, 0.0], [0.002, 0.05], [0.015, 0.01], [0.016, 0.02], [0.03, 0.0]])
    >>> exact_diagrams([[s]], 0.01)[0][0]
    array([[0.01, 0.06],
           [0.02, 0.03]])
    """
    per_cloud = [len(s) for s in per_cloud_slices]
    flat = [s for slices in per_cloud_slices for s in slices]
    n_slices = len(flat)
    sizes = np.fromiter((a.shape[0] for a in flat), dtype=np.int64, count=n_slices)
    if sizes.sum() == 0:
        diagrams = [np.empty((0, 2)) for _ in range(n_slices)]
    else:
        xy = _joined_rows(flat)  # the slicer's slices: one array already
        if xy is None:
            xy = np.concatenate(flat, axis=0)
        diagrams = _compiled_diagrams(xy, sizes, column_width)
        if diagrams is None:
            if xy[:, 0].min() < 0:
                for i, slices in enumerate(per_cloud_slices):
                    _check_x(slices, f"per_cloud_slices[{i}]")
            diagrams = _numpy_diagrams(xy, sizes, column_width)
    out, at = [], 0
    for k in per_cloud:
        out.append(tuple(diagrams[at : at + k]))
        at += k
    return out


def gudhi_diagram(slice_xy: np.ndarray, column_width: float, all_pairs: bool = False):
    """Return the diagram of one slice from the filtration's definition, with gudhi.

    Builds a ``gudhi.SimplexTree`` with the slice, origin and termination
    points as vertices and the edges of the definition, computes H0, drops the
    essential class and zero-persistence points, and applies the distinct-birth
    filter. With ``all_pairs=False`` only the edges between y-sorted neighbours
    inside a column (plus origin–termination edges and a chain of termination
    edges) are inserted: within a column the y values lie on a line, so this
    gives the same H0 as all pairs at a fraction of the size. The reference
    that :func:`exact_diagrams` is tested against.

    Parameters
    ----------
    slice_xy : array-like of shape (m, 2)
        The (x, y) points of one slice (x >= 0).
    column_width : float
        Column width ``sigma2``.
    all_pairs : bool, default=False
        Insert the edges between all pairs of points of a column.

    Returns
    -------
    diagram : ndarray of shape (d, 2)
        (birth, death) pairs sorted by birth.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import gudhi_diagram
    >>> s = np.array([[0.001, 0.0], [0.002, 0.05], [0.015, 0.01], [0.016, 0.02]])
    >>> gudhi_diagram(s, 0.01)
    array([[0.01, 0.06],
           [0.02, 0.03]])
    """
    import gudhi

    xy = np.asarray(slice_xy, dtype=np.float64).reshape(-1, 2)
    if xy.shape[0] == 0:
        return np.empty((0, 2))
    col = _column_index(xy[:, 0], column_width)
    xj = (col + 1) * column_width  # each point's column birth
    st = gudhi.SimplexTree()
    n = xy.shape[0]
    ucols, inverse = np.unique(col, return_inverse=True)
    n_cols = ucols.size
    # vertex ids: slice points 0..n-1, origins n..n+c-1, terminations n+c..n+2c-1
    col_x = (ucols + 1) * column_width
    ymin = np.full(n_cols, np.inf)
    ymax = np.full(n_cols, -np.inf)
    np.minimum.at(ymin, inverse, xy[:, 1])
    np.maximum.at(ymax, inverse, xy[:, 1])
    origin = n + np.arange(n_cols)
    term = n + n_cols + np.arange(n_cols)
    vert_f = np.concatenate([xj, col_x, np.zeros(n_cols)])
    st.insert_batch(np.arange(vert_f.size)[None, :], vert_f)
    edges, values = [], []
    for c in range(n_cols):
        members = np.flatnonzero(inverse == c)
        ys = np.concatenate([xy[members, 1], [ymin[c]]])
        ids = np.concatenate([members, [origin[c]]])
        if all_pairs:
            a, b = np.triu_indices(ids.size, k=1)
        else:
            srt = np.argsort(ys, kind="stable")
            a, b = srt[:-1], srt[1:]
        edges.append(np.stack([ids[a], ids[b]]))
        values.append(col_x[c] + np.abs(ys[a] - ys[b]))
        edges.append(np.array([[origin[c]], [term[c]]]))
        values.append(np.array([col_x[c] + np.abs(ymin[c] - ymax[c])]))
    if all_pairs:
        a, b = np.triu_indices(n_cols, k=1)
    else:
        a, b = np.arange(n_cols - 1), np.arange(1, n_cols)
    edges.append(np.stack([term[a], term[b]]))
    values.append(np.zeros(a.size))
    st.insert_batch(np.concatenate(edges, axis=1), np.concatenate(values))
    st.compute_persistence()
    bars = np.asarray(st.persistence_intervals_in_dimension(0), dtype=np.float64).reshape(-1, 2)
    bars = bars[np.isfinite(bars[:, 1]) & (bars[:, 1] > bars[:, 0])]
    if bars.shape[0] == 0:
        return np.empty((0, 2))
    # distinct-birth filter: per birth, the bar of largest persistence
    order = np.lexsort((-(bars[:, 1] - bars[:, 0]), bars[:, 0]))
    bars = bars[order]
    first = np.concatenate(([True], bars[1:, 0] != bars[:-1, 0]))
    return bars[first]


def _check_slices(slices, where: str, validated: bool = False) -> tuple:
    """Return the slices as a tuple, checked (records: their x once the diagrams fail)."""
    if validated:
        return tuple(slices)
    out = _as_2col_tuple(slices, where)
    for i, s in enumerate(out):
        if not np.isfinite(s).all():
            raise ValueError(f"{where}[{i}] holds NaN or infinity")
    _check_x(out, where)
    return out


def _check_x(slices: tuple, where: str) -> None:
    """Raise a ValueError naming the first slice with a negative x."""
    for i, s in enumerate(slices):
        if s.shape[0] and s[:, 0].min() < 0:
            raise ValueError(
                f"{where}[{i}] has negative x ({s[:, 0].min():.4g}); the slicing filtration "
                "needs x >= 0 (normalise and slice the cloud first)"
            )


class SlicePersistence(RecordTransformer):
    """One persistence diagram per slice, from the slicing filtration.

    Inside each slice, x is binned into columns of width ``column_width``
    (``sigma2``); the H0 diagram of the slicing filtration (see the module
    documentation) keeps, for every column with points at distinct heights,
    the point ``(birth, death) = ((j + 1) * sigma2, (j + 1) * sigma2 +
    max_y - min_y)``. Points of zero persistence (a column whose points share
    one y) are dropped, and so is the essential class born at 0 (the
    termination points), which every slice has and which carries no
    information.

    Parameters
    ----------
    column_width : float, default=0.01
        Column width ``sigma2`` in metres (the authors' 0.025 in units scaled
        by 2.5).
    method : {"exact", "gudhi"}, default="exact"
        ``"exact"``: the closed form, vectorised over all slices of all clouds.
        ``"gudhi"``: the filtration built from its definition with gudhi, slice
        by slice — the reference, much slower. Both give the same diagrams.
    n_jobs : int, default=None
        Number of joblib workers; clouds are handed over in chunks.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud, SlicePersistence, Slicer, ViewNormalizer
    >>> rng = np.random.default_rng(0)
    >>> cloud = ObjectCloud(rng.uniform(size=(300, 3)) * [0.1, 0.05, 0.02] + [0, 0, 1])
    >>> sliced = Slicer().transform(ViewNormalizer().transform([cloud]))
    >>> exact = SlicePersistence().transform(sliced)[0].diagrams
    >>> ref = SlicePersistence(method="gudhi").transform(sliced)[0].diagrams
    >>> all(np.array_equal(a, b) for a, b in zip(exact, ref))
    True
    """

    _parameter_constraints: dict = {
        "column_width": [Interval(Real, 0, None, closed="neither")],
        "method": [StrOptions({"exact", "gudhi"})],
        "n_jobs": [None, Integral],
    }

    def __init__(
        self, column_width: float = 0.01, method: str = "exact", n_jobs: int | None = None
    ):
        self.column_width = column_width
        self.method = method
        self.n_jobs = n_jobs

    def transform(self, X) -> list:
        """Compute the diagrams of every slice of every cloud.

        Parameters
        ----------
        X : list of records with a ``slices`` attribute, or list of list of ndarray
            Sliced clouds (from :class:`Slicer`), or, per cloud, the (x, y)
            points of each slice as (m, 2) arrays with x >= 0.

        Returns
        -------
        records : list
            ObjectCloud inputs come back with ``diagrams`` filled in; plain
            input gives :class:`SliceDiagrams` records.
        """
        self._validate_params()
        items = check_batch(X, "sliced clouds")
        records, slices = [], []
        for i, item in enumerate(items):
            s = getattr(item, "slices", None)
            if isinstance(item, ObjectCloud):
                if s is None:
                    raise ValueError(
                        f"X[{i}] is an ObjectCloud without slices; run a Slicer first"
                    )
                records.append(item)
                slices.append(_check_slices(s, f"X[{i}].slices", validated=True))
            else:
                if s is None:
                    if isinstance(item, np.ndarray) and item.ndim == 2 and item.shape[1] == 3:
                        raise TypeError(
                            f"X[{i}] is an (n, 3) point array; slice it first (Slicer) or "
                            "pass a list of (m, 2) slice arrays per cloud"
                        )
                    s = item
                s = _check_slices(s, f"X[{i}]")
                if not s:
                    raise ValueError(f"X[{i}] has no slices; a cloud needs at least one")
                records.append(None)
                slices.append(s)
        # the turned records of ViewNormalizer(occluded_end="both"), after the views
        turned = [i for i, r in enumerate(records) if r is not None and r.turned is not None]
        for i in turned:
            if records[i].turned.slices is None:
                raise ValueError(f"X[{i}].turned has no slices; run a Slicer first")
        extra = [records[i].turned.slices for i in turned]
        work = _Diagrams(float(self.column_width), self.method)
        try:
            diagrams = chunked_map(work, slices + extra, self.n_jobs)
        except ValueError:
            # the records' slices are checked for negative x only when the diagrams fail
            for i, (rec, s) in enumerate(zip(records, slices)):
                _check_x(s, f"X[{i}].slices" if rec is not None else f"X[{i}]")
            for i, s in zip(turned, extra):
                _check_x(s, f"X[{i}].turned.slices")
            raise
        out = []
        for rec, s, d in zip(records, slices, diagrams):
            if rec is None:
                out.append(SliceDiagrams(slices=tuple(s), diagrams=d))
            else:
                out.append(rec._evolve(diagrams=d))
        for i, d in zip(turned, diagrams[len(slices) :]):
            out[i] = out[i]._evolve(turned=records[i].turned._evolve(diagrams=d))
        return out


class _Diagrams:
    def __init__(self, column_width: float, method: str):
        self.column_width, self.method = column_width, method

    def __call__(self, per_cloud_slices: list) -> list:
        if self.method == "exact":
            return exact_diagrams(per_cloud_slices, self.column_width)
        for i, slices in enumerate(per_cloud_slices):
            _check_x(slices, f"per_cloud_slices[{i}]")
        return [
            tuple(gudhi_diagram(s, self.column_width) for s in slices)
            for slices in per_cloud_slices
        ]
