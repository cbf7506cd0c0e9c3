"""Persistence images of the slice diagrams, stacked into one descriptor."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from scipy.special import ndtr
from sklearn.base import _fit_context
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from . import _kernels
from ._base import RecordTransformer
from ._cloud import _as_2col_tuple, check_batch
from ._descriptor import DeferredDescriptorBatch, DescriptorBatch, DiagramBatch
from ._parallel import chunked_map, parallel_workers

__all__ = ["PersistenceImager", "pixel_edges"]


def pixel_edges(lo: float, hi: float, pixel_size: float) -> np.ndarray:
    """Pixel edges covering ``[lo, hi]`` with square pixels of ``pixel_size``.

    When the range is not a whole number of pixels, it is widened equally on
    both sides to the next whole number (as persim does).

    Examples
    --------
    >>> from skslice._images import pixel_edges
    >>> pixel_edges(0.0, 0.3, 0.1)
    array([0. , 0.1, 0.2, 0.3])
    >>> pixel_edges(0.0, 0.25, 0.1)
    array([-0.025,  0.075,  0.175,  0.275])
    """
    width = hi - lo
    n = max(1, int(np.ceil(width / pixel_size - 1e-9)))
    pad = n * pixel_size - width
    if abs(pad) <= 1e-9 * pixel_size:  # a whole number of pixels, up to rounding
        pad = 0.0
    return (lo - pad / 2) + pixel_size * np.arange(n + 1)


#: Standard scores beyond this are evaluated at it (the tail there is 1.1e-160).
TAIL_Z = 27.0

#: Pixel masses below this (2**-511, 1.5e-154) are taken as 0: their products
#: would be subnormal numbers, which most processors compute a hundred times
#: slower, and no pixel changes by more than the diagram's weight times this.
TINY_MASS = 2.0**-511


def _axis_mass(edges: np.ndarray, centres: np.ndarray, sd: float) -> np.ndarray:
    """Mass of N(centre, sd^2) in each interval between edges: (n_points, n_pixels)."""
    z = (edges[None, :] - centres[:, None]) / sd
    # one tail evaluation per edge; right of the mean, differences of the upper
    # tail keep their precision, left of it those of the lower tail. Beyond
    # TAIL_Z the tail (below 1e-160) is that of TAIL_Z: no subnormal numbers
    tail = ndtr(-np.minimum(np.abs(z), TAIL_Z))
    right = z >= 0
    lower = np.where(right, 1.0 - tail, tail)
    return np.where(right[:, :-1], tail[:, :-1] - tail[:, 1:], lower[:, 1:] - lower[:, :-1])


def images_of(diagrams: list, b_edges, p_edges, bandwidth: float, weight) -> np.ndarray:
    """Return persistence images of many diagrams at once: (n_diagrams, n_birth, n_pers).

    Each point ``(b, d)`` contributes ``weight(b, d - b)`` times the exact
    integral over every pixel of an isotropic Gaussian of standard deviation
    ``bandwidth`` centred at ``(b, d - b)`` in the birth–persistence plane.

    The image of a diagram is the sum over its points of the outer product of
    the point's birth and persistence pixel masses, added point after point
    with every product and sum rounded on its own: the same operations in the
    same order whatever else is in the batch, so an image does not depend on
    the batch (a compiled loop when numba is available, the same arithmetic
    in numpy otherwise).
    """
    nb, npers = b_edges.size - 1, p_edges.size - 1
    out = np.zeros((len(diagrams), nb * npers))
    _fill_images(diagrams, b_edges, p_edges, bandwidth, weight, out, np.arange(len(diagrams)))
    return out.reshape(len(diagrams), nb, npers)


def _fill_images(
    diagrams: list, b_edges, p_edges, bandwidth: float, weight, out: np.ndarray, dest: np.ndarray
) -> None:
    """Write the flat image of each non-empty ``diagrams[i]`` to row ``dest[i]`` of ``out``."""
    n = len(diagrams)
    sizes = np.fromiter((d.shape[0] for d in diagrams), dtype=np.int64, count=n)
    if sizes.sum() == 0:
        return
    pts = np.concatenate([d for d in diagrams if d.shape[0]], axis=0)
    birth, pers = pts[:, 0], pts[:, 1] - pts[:, 0]
    w = weight(birth, pers)
    # births repeat (they lie on the column grid): one row per distinct birth
    ub, inv = np.unique(birth, return_inverse=True)
    mb = np.ascontiguousarray(_axis_mass(b_edges, ub, bandwidth)[inv] * w[:, None], np.float64)
    mp = np.ascontiguousarray(_axis_mass(p_edges, pers, bandwidth), np.float64)
    for m in (mb, mp):
        m[np.abs(m) < TINY_MASS] = 0.0  # no subnormal products
    first = np.cumsum(sizes) - sizes  # each diagram's first point
    some = sizes > 0
    if _kernels.enabled() and out.dtype == np.float64 and out.flags.c_contiguous:
        _kernels.image_sums(mb, mp, first[some], sizes[some], np.asarray(dest)[some], out)
        return
    nb, npers = mb.shape[1], mp.shape[1]
    for s in np.unique(sizes[some]).tolist():
        which = np.flatnonzero(sizes == s)
        at = first[which]
        acc = mb[at, :, None] * mp[at, None, :]  # (n_s, nb, npers): the first points
        for k in range(1, s):
            acc += mb[at + k, :, None] * mp[at + k, None, :]
        out[dest[which]] = acc.reshape(which.size, nb * npers)


def _check_diagram_values(diagrams: tuple, i: int) -> None:
    """ValueError naming the first diagram of cloud ``i`` with a bad point."""
    for k, a in enumerate(diagrams):
        if not np.isfinite(a).all():
            raise ValueError(
                f"X[{i}][{k}] holds NaN or infinity (the essential class?); "
                "diagrams must be finite (birth, death) pairs"
            )
        if a.shape[0] and (a[:, 1] < a[:, 0]).any():
            raise ValueError(f"X[{i}][{k}] has a point with death < birth")


def _linear(birth, pers):
    return pers


def _constant(birth, pers):
    return np.ones_like(pers)


_WEIGHTS = {"linear": _linear, "constant": _constant}


class PersistenceImager(RecordTransformer):
    """Persistence images of each slice's diagram, stacked in slice order.

    Every diagram point ``(birth, death)`` is mapped to ``(birth, persistence
    = death - birth)``, weighted (``weight="linear"``: by its persistence) and
    spread by an isotropic Gaussian of standard deviation ``bandwidth``; the
    image holds the exact integral of that sum over each pixel. The pixel grid
    covers ``birth_range`` × ``persistence_range`` with square pixels of
    ``pixel_size`` (a range that is not a whole number of pixels is widened
    equally on both sides, as persim does). For the same grid and covariance
    ``bandwidth**2``, the images equal persim's ``PersistenceImager``.

    The images of a cloud's slices are flattened (birth-major, persim's array
    order) and concatenated in slice order; a cloud with fewer than
    ``n_slices`` slices is padded with ``pad_value`` (the authors pad with
    ones), one with more keeps its first ``n_slices`` (its observed count is
    still reported to the library).

    Points outside the ranges are not dropped: each contributes the part of its
    Gaussian that falls on the grid, which is nothing for points far outside
    (as in persim). Widen the ranges when objects are larger than the defaults
    cover (30 cm birth, i.e. width along x, and 30 cm persistence).

    Parameters
    ----------
    pixel_size : float, default=0.01
        Pixel side in metres (the authors' 0.025 in units scaled by 2.5).
    birth_range : tuple of float, default=(0.0, 0.3)
        Birth range in metres (the authors' (0, 0.75) scaled).
    persistence_range : tuple of float, default=(0.0, 0.3)
        Persistence range in metres.
    bandwidth : float, default=0.0063
        Standard deviation of the Gaussian kernel in metres (the authors'
        variance 0.00025 in scaled units: sqrt(0.00025) / 2.5).
    weight : {"linear", "constant"} or callable, default="linear"
        Weight of a point: its persistence, 1, or ``weight(birth, persistence)``
        on arrays.
    n_slices : int, default=None
        Number of slices in the descriptor; None learns the largest count seen
        in ``fit``.
    pad_value : float, default=1.0
        Value of the pixels of missing slices.
    n_jobs : int, default=None
        Number of joblib workers; clouds are handed over in chunks.

    Attributes
    ----------
    n_slices_ : int
        Slices per descriptor.
    image_shape_ : tuple of int
        Pixels along birth and persistence.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import PersistenceImager
    >>> dgms = [[np.array([[0.05, 0.15]])], [np.array([[0.05, 0.1]]), np.empty((0, 2))]]
    >>> imager = PersistenceImager().fit(dgms)
    >>> batch = imager.transform(dgms)
    >>> np.asarray(batch).shape, imager.n_slices_, batch.n_observed_slices.tolist()
    ((2, 1800), 2, [1, 2])
    >>> float(np.asarray(batch)[0, 900:].min())  # the missing second slice
    1.0
    """

    _parameter_constraints: dict = {
        "pixel_size": [Interval(Real, 0, None, closed="neither")],
        "birth_range": [tuple, list],
        "persistence_range": [tuple, list],
        "bandwidth": [Interval(Real, 0, None, closed="neither")],
        "weight": [StrOptions(set(_WEIGHTS)), callable],
        "n_slices": [None, Interval(Integral, 1, None, closed="left")],
        "pad_value": [Real],
        "n_jobs": [None, Integral],
    }

    def __init__(
        self,
        pixel_size: float = 0.01,
        birth_range: tuple = (0.0, 0.3),
        persistence_range: tuple = (0.0, 0.3),
        bandwidth: float = 0.0063,
        weight="linear",
        n_slices: int | None = None,
        pad_value: float = 1.0,
        n_jobs: int | None = None,
    ):
        self.pixel_size = pixel_size
        self.birth_range = birth_range
        self.persistence_range = persistence_range
        self.bandwidth = bandwidth
        self.weight = weight
        self.n_slices = n_slices
        self.pad_value = pad_value
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        return tags

    def _grid(self) -> tuple[np.ndarray, np.ndarray]:
        edges = []
        for name in ("birth_range", "persistence_range"):
            r = getattr(self, name)
            if (
                len(r) != 2
                or not all(isinstance(v, Real) and np.isfinite(v) for v in r)
                or not r[0] < r[1]
            ):
                raise ValueError(f"{name} must be two finite numbers (low, high), low < high")
            e = pixel_edges(float(r[0]), float(r[1]), float(self.pixel_size))
            if e.size > 4097:
                raise ValueError(
                    f"{name} {tuple(r)} with pixel_size {self.pixel_size} gives {e.size - 1} "
                    "pixels along one axis (more than 4096)"
                )
            edges.append(e)
        return edges[0], edges[1]

    def _diagrams(self, X) -> list:
        out, plain = [], []
        for i, item in enumerate(check_batch(X, "diagram records")):
            d = getattr(item, "diagrams", None)
            if d is None:
                if hasattr(item, "points") or hasattr(item, "slices"):
                    raise ValueError(
                        f"X[{i}] has no diagrams; run SlicePersistence before PersistenceImager"
                    )
                d = _as_2col_tuple(item, f"X[{i}]", copy=False)  # only read
                if not d:
                    raise ValueError(f"X[{i}] has no diagrams; a cloud needs at least one slice")
                plain.append(i)
            out.append((item, tuple(d)))
        if plain:  # plain diagrams: one vectorised check of all their points
            flat = [a for i in plain for a in out[i][1]]
            pts = np.concatenate(flat) if flat else np.empty((0, 2))
            if not np.isfinite(pts).all() or (pts[:, 1] < pts[:, 0]).any():
                for i in plain:
                    _check_diagram_values(out[i][1], i)
        return out

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Learn the number of slices (when ``n_slices`` is None) and check the grid.

        Parameters
        ----------
        X : list of records with a ``diagrams`` attribute, or list of list of ndarray
            Per cloud, one (birth, death) diagram per slice.
        y : None
            Ignored.

        Returns
        -------
        self : PersistenceImager
            The fitted transformer (``n_slices_``, ``image_shape_`` set).
        """
        b, p = self._grid()
        if isinstance(X, DiagramBatch):
            counts = X.n_slices.tolist()
        else:
            counts = [len(d) for _, d in self._diagrams(X)]
        self.n_slices_ = int(self.n_slices) if self.n_slices is not None else max([1, *counts])
        self.image_shape_ = (b.size - 1, p.size - 1)
        return self

    def transform(self, X) -> DescriptorBatch:
        """Return the descriptor of each cloud.

        Parameters
        ----------
        X : list of records with a ``diagrams`` attribute, or list of list of ndarray
            Per cloud, one (birth, death) diagram per slice.

        Returns
        -------
        batch : DescriptorBatch
            ``np.asarray(batch)`` is the ``(n_clouds, n_slices_ * n_pixels)``
            feature matrix; the batch also carries each cloud's observed slice
            count and view information.
        """
        check_is_fitted(self)
        work = self._worker()
        if isinstance(X, DiagramBatch):
            lazy = self.transform_deferred(X)
            return DescriptorBatch(
                lazy.features,
                X.n_slices,
                self.image_shape_,
                X.occluded,
                X.view_sets,
                X.face_areas,
                X.viewed_face,
            )
        items = self._diagrams(X)
        # the turned records of ViewNormalizer(occluded_end="both"), after the views
        rows = [i for i, (rec, _) in enumerate(items) if getattr(rec, "turned", None) is not None]
        turned = [items[i][0].turned for i in rows]
        for i, t in zip(rows, turned):
            if t.diagrams is None:
                raise ValueError(f"X[{i}].turned has no diagrams; run SlicePersistence first")
        per_cloud = [d for _, d in items] + [t.diagrams for t in turned]
        if parallel_workers(self.n_jobs) == 0:
            features = work.matrix(per_cloud)
        else:
            features = np.vstack(chunked_map(work, per_cloud, self.n_jobs))
        n = len(items)
        other = None
        if rows:
            other = (
                np.array(rows),
                DescriptorBatch.from_records(
                    features[n:], turned, [len(t.diagrams) for t in turned], self.image_shape_
                ),
            )
        batch = DescriptorBatch.from_records(
            features[:n], [rec for rec, _ in items], [len(d) for _, d in items], self.image_shape_
        )
        batch.turned = other
        return batch

    def _worker(self) -> _Images:
        b_edges, p_edges = self._grid()
        weight = _WEIGHTS[self.weight] if isinstance(self.weight, str) else self.weight
        return _Images(
            b_edges, p_edges, float(self.bandwidth), weight, self.n_slices_, float(self.pad_value)
        )

    def transform_deferred(self, X) -> DeferredDescriptorBatch:
        """Return the descriptors of ``X`` as a batch that makes its images when they are read.

        Equal to :meth:`transform` (feature for feature, bit for bit), but only
        the diagrams are kept: the images are computed chunk by chunk when the
        batch is read, which is how a library is trained on many views
        without holding all their images (:class:`ObjectUnityLibrary` reads a
        deferred batch in chunks).

        Parameters
        ----------
        X : DiagramBatch, or list of records with a ``diagrams`` attribute
            The diagrams of each view.

        Returns
        -------
        batch : DeferredDescriptorBatch
            A :class:`DescriptorBatch` of shape ``(n_views, n_slices_ * n_pixels)`` with
            the views' slice counts and view information, holding only the diagrams until
            its features are read.

        Examples
        --------
        >>> import numpy as np
        >>> from skslice import PersistenceImager
        >>> dgms = [[np.array([[0.05, 0.15]])], [np.array([[0.05, 0.1]]), np.empty((0, 2))]]
        >>> imager = PersistenceImager().fit(dgms)
        >>> lazy = imager.transform_deferred(dgms)
        >>> lazy.shape, bool(np.array_equal(np.asarray(lazy), np.asarray(imager.transform(dgms))))
        ((2, 1800), True)
        """
        check_is_fitted(self)
        if not isinstance(X, DiagramBatch):
            items = self._diagrams(X)
            X = DiagramBatch.from_records([_Record(rec, d) for rec, d in items])
        npix = int(np.prod(self.image_shape_))
        return DeferredDescriptorBatch(
            X, self._worker().matrix, self.n_slices_ * npix, self.image_shape_
        )


class _Record:
    """A record's view information with its (validated) diagrams."""

    def __init__(self, record, diagrams: tuple):
        self.diagrams = diagrams
        for name in ("occluded", "view_sets", "face_areas", "viewed_face"):
            setattr(self, name, getattr(record, name, None))
        if self.view_sets is None:
            self.view_sets = ()


class _Images:
    def __init__(self, b_edges, p_edges, bandwidth, weight, n_slices, pad_value):
        self.b_edges, self.p_edges = b_edges, p_edges
        self.bandwidth, self.weight = bandwidth, weight
        self.n_slices, self.pad_value = n_slices, pad_value

    def __call__(self, per_cloud: list) -> list:
        return list(self.matrix(per_cloud))

    def matrix(self, per_cloud: list) -> np.ndarray:
        """Return the (n_clouds, n_slices * n_pixels) features of the clouds' diagrams."""
        k = self.n_slices
        npix = (self.b_edges.size - 1) * (self.p_edges.size - 1)
        flat, slots = [], []
        for i, dgms in enumerate(per_cloud):
            for j, d in enumerate(dgms[:k]):
                flat.append(d)
                slots.append(i * k + j)
        # every row is written once: the images, zeros for empty diagrams, the
        # padding for missing slices
        feats = np.empty((len(per_cloud) * k, npix))
        missing = np.ones(len(feats), dtype=bool)
        if flat:
            slots = np.asarray(slots)
            missing[slots] = False
            empty = np.fromiter((d.shape[0] == 0 for d in flat), dtype=bool, count=len(flat))
            feats[slots[empty]] = 0.0
            _fill_images(
                flat, self.b_edges, self.p_edges, self.bandwidth, self.weight, feats, slots
            )
        feats[missing] = self.pad_value
        return feats.reshape(len(per_cloud), k * npix)
