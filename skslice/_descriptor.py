"""The descriptor batch: a feature matrix that remembers what the library needs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._cloud import ObjectCloud

__all__ = ["DeferredDescriptorBatch", "DescriptorBatch", "DiagramBatch"]

#: Samples whose images a deferred batch makes at a time.
ROW_CHUNK = 256


def _sample_index(key: Any, n: int) -> np.ndarray:
    """Return the sample positions ``batch[key]`` selects (an int: a batch of that one sample).

    scikit-learn indexes rows as ``X[key, ...]``; any other tuple is an error.
    """
    if isinstance(key, tuple):
        if len(key) == 2 and key[1] is Ellipsis:
            key = key[0]
        else:
            raise IndexError("a DescriptorBatch is indexed by samples only")
    if isinstance(key, (int, np.integer)):
        key = [int(key)]
    return np.arange(n)[key]


class DescriptorBatch:
    """Descriptors of a batch of clouds, with their slice counts and view information.

    ``np.asarray(batch)`` is the plain (n_samples, n_slices * slice_size) float
    feature matrix, so any scikit-learn estimator can follow a
    :class:`PersistenceImager`; :class:`ObjectUnityLibrary` also reads the
    per-sample fields below. Indexing with an integer array, a slice or a
    boolean mask gives a batch of those samples.

    Parameters
    ----------
    features : ndarray of shape (n_samples, n_slices * slice_size)
        Per sample, the slice images flattened and concatenated in slice order.
    n_observed_slices : array-like of int of shape (n_samples,)
        Slices each cloud actually had (before padding or truncation).
    image_shape : tuple of int
        Pixels of one slice image (birth, persistence).
    occluded : array-like of shape (n_samples,), default=None
        True, False or None (unknown) per sample.
    view_sets : sequence of tuple of str, default=None
        The view sets of each training sample (empty tuple when unknown).
    face_areas : ndarray of shape (n_samples, 3), default=None
        View-box face areas (NaN when unknown).
    viewed_face : array-like of int of shape (n_samples,), default=None
        The face seen by the camera (-1 when unknown).
    turned : tuple of (ndarray of int, DescriptorBatch), default=None
        For the samples ``rows`` (the first element, increasing), the
        descriptors of their views turned the other way round (the second, one
        sample per row): what :class:`ViewNormalizer` with
        ``occluded_end="both"`` adds for occluded views. None: none.

    Attributes
    ----------
    n_slices : int
        Slices per descriptor.
    slice_size : int
        Features per slice.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import DescriptorBatch
    >>> batch = DescriptorBatch(np.zeros((3, 8)), [1, 2, 2], image_shape=(2, 2))
    >>> batch.shape, batch.n_slices, len(batch[[0, 2]])
    ((3, 8), 2, 2)
    """

    __array_priority__ = 10

    def __init__(
        self,
        features,
        n_observed_slices,
        image_shape: tuple,
        occluded=None,
        view_sets: Sequence | None = None,
        face_areas=None,
        viewed_face=None,
        turned: tuple | None = None,
    ):
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2:
            raise ValueError(f"features must be 2-D, got shape {features.shape}")
        n = features.shape[0]
        self.image_shape = tuple(int(v) for v in image_shape)
        size = int(np.prod(self.image_shape))
        if size <= 0 or features.shape[1] % size:
            raise ValueError(
                f"{features.shape[1]} features are not a whole number of {self.image_shape} images"
            )
        self._features = features
        self.n_observed_slices = np.asarray(n_observed_slices, dtype=np.int64).reshape(n)
        self.occluded = _occlusion_flags([None] * n if occluded is None else occluded)
        self.view_sets = np.empty(n, dtype=object)
        self.view_sets[:] = [tuple(v) for v in view_sets] if view_sets is not None else [()] * n
        self.face_areas = (
            np.full((n, 3), np.nan)
            if face_areas is None
            else np.asarray(face_areas, dtype=np.float64).reshape(n, 3)
        )
        self.viewed_face = (
            np.full(n, -1, dtype=np.int64)
            if viewed_face is None
            else np.asarray(viewed_face, dtype=np.int64).reshape(n)
        )
        self.turned = None
        if turned is not None:
            rows, other = turned
            rows = np.asarray(rows, dtype=np.int64).reshape(-1)
            if not isinstance(other, DescriptorBatch) or len(other) != rows.size:
                raise ValueError("turned must be (rows, a DescriptorBatch of one sample per row)")
            if other.shape[1] != features.shape[1]:
                raise ValueError(
                    f"turned descriptors have {other.shape[1]} features, not {features.shape[1]}"
                )
            if rows.size and (rows.min() < 0 or rows.max() >= n or (np.diff(rows) <= 0).any()):
                raise ValueError("turned rows must be increasing sample positions")
            self.turned = (rows, other) if rows.size else None

    @classmethod
    def concatenate(cls, parts: list) -> DescriptorBatch:
        """Return one batch of the samples of ``parts``, in order.

        Parameters
        ----------
        parts : list of DescriptorBatch
            Batches of the same image shape and slice count.

        Returns
        -------
        batch : DescriptorBatch
            Their samples one after another, with their view information and
            the descriptors of their turned views.
        """
        first = parts[0]
        return cls(
            np.vstack([p.features for p in parts]),
            np.concatenate([p.n_observed_slices for p in parts]),
            first.image_shape,
            occluded=np.concatenate([p.occluded for p in parts]),
            view_sets=[v for p in parts for v in p.view_sets],
            face_areas=np.vstack([p.face_areas for p in parts]),
            viewed_face=np.concatenate([p.viewed_face for p in parts]),
            turned=_join_turned(parts),
        )

    @classmethod
    def from_records(
        cls, features: np.ndarray, records: list, n_observed: list, image_shape: tuple
    ) -> DescriptorBatch:
        """Build a batch, reading view information from records where they have it.

        Parameters
        ----------
        features : ndarray of shape (n_samples, n_slices * slice_size)
            Per sample, the slice images flattened and concatenated in slice order.
        records : list of ObjectCloud
            One record per sample; its ``occluded``, ``view_sets``, ``face_areas`` and
            ``viewed_face`` fill the batch's fields (an object without one of them leaves that
            field unknown).
        n_observed : list of int
            Slices each cloud actually had (before padding or truncation).
        image_shape : tuple of int
            Pixels of one slice image (birth, persistence).

        Returns
        -------
        batch : DescriptorBatch
            The batch of ``features`` with the records' view information.
        """
        n = len(records)
        areas = np.full((n, 3), np.nan)
        faces = np.full(n, -1, dtype=np.int64)
        boxes, at = [], []
        for i, r in enumerate(records):
            if isinstance(r, ObjectCloud):  # its face areas from its box, below, all at once
                if r.box_extent is not None:
                    boxes.append(r.box_extent)
                    at.append(i)
            else:
                fa = getattr(r, "face_areas", None)
                if fa is not None:
                    areas[i] = fa
            vf = getattr(r, "viewed_face", None)
            if vf is not None:
                faces[i] = vf
        if boxes:
            e = np.stack(boxes)
            areas[at] = np.column_stack([e[:, 1] * e[:, 2], e[:, 0] * e[:, 2], e[:, 0] * e[:, 1]])
        return cls(
            features,
            n_observed,
            image_shape,
            occluded=[getattr(r, "occluded", None) for r in records],
            view_sets=[getattr(r, "view_sets", ()) for r in records],
            face_areas=areas,
            viewed_face=faces,
        )

    # -- array behaviour ------------------------------------------------------
    @property
    def features(self) -> np.ndarray:
        """The (n_samples, n_slices * slice_size) feature matrix."""
        return self._features

    @property
    def slice_size(self) -> int:
        """Features per slice: the pixels of one persistence image."""
        return int(np.prod(self.image_shape))

    @property
    def n_slices(self) -> int:
        """Slices per sample (``K``)."""
        return self.shape[1] // self.slice_size

    @property
    def shape(self) -> tuple:
        """``(n_samples, n_features)``, as for the feature array."""
        return self._features.shape

    @property
    def ndim(self) -> int:
        """Always 2: a batch behaves as a 2-D feature array."""
        return 2

    @property
    def dtype(self):
        """The dtype of the features."""
        return self.features.dtype

    def __len__(self) -> int:
        return self.shape[0]

    def __array__(self, dtype=None, copy=None):
        if copy:
            return np.array(self.features, dtype=dtype, copy=True)
        return np.asarray(self.features, dtype=dtype)

    def __getitem__(self, key) -> DescriptorBatch:
        idx = _sample_index(key, len(self))
        new = object.__new__(DescriptorBatch)
        new.image_shape = self.image_shape
        new._features = self.features[idx]
        for name in ("n_observed_slices", "occluded", "view_sets", "face_areas", "viewed_face"):
            setattr(new, name, getattr(self, name)[idx])
        new.turned = _take_turned(getattr(self, "turned", None), idx, len(self))
        return new

    def first_slices(self, k: int) -> np.ndarray:
        """Return the features of the first ``k`` slices (padded slices included).

        Parameters
        ----------
        k : int
            Number of leading slices to keep (at most :attr:`n_slices`).

        Returns
        -------
        features : ndarray of shape (n_samples, k * slice_size)
            The first ``k * slice_size`` columns of :attr:`features` (a view, not a copy).
        """
        return self.features[:, : k * self.slice_size]

    def row_chunks(self, size: int | None = None):
        """Yield the feature rows in chunks of consecutive samples.

        Parameters
        ----------
        size : int, default=None
            Samples per chunk (the last chunk may be shorter); None means 256.

        Yields
        ------
        start, stop : int
            The samples ``start:stop`` of the chunk.
        rows : ndarray of shape (stop - start, n_slices * slice_size)
            Their feature rows.
        """
        size = ROW_CHUNK if size is None else size
        for a in range(0, len(self), size):
            b = min(len(self), a + size)
            yield a, b, self.features[a:b]

    def slice_images(self, cells: np.ndarray) -> np.ndarray:
        """Return the persistence images of some (sample, slice) cells.

        Parameters
        ----------
        cells : ndarray of int of shape (n_cells,)
            Cell indices ``sample * n_slices + slice``.

        Returns
        -------
        images : ndarray of shape (n_cells, slice_size)
            One flattened slice image per cell, in the order of ``cells``.
        """
        return self.features.reshape(-1, self.slice_size)[cells]

    def __repr__(self) -> str:
        return (
            f"DescriptorBatch(n_samples={len(self)}, n_slices={self.n_slices}, "
            f"image_shape={self.image_shape})"
        )


def _take_turned(turned, idx: np.ndarray, n: int):
    """Return the ``turned`` field of the samples ``idx`` of a batch of ``n`` samples."""
    if turned is None:
        return None
    rows, other = turned
    where = np.full(n, -1, dtype=np.int64)
    where[rows] = np.arange(rows.size)
    w = where[idx]
    keep = np.flatnonzero(w >= 0)
    if keep.size == 0:
        return None
    order = np.argsort(keep, kind="stable")  # keep is increasing already
    return keep[order], other[w[keep][order]]


def _join_turned(parts: list):
    """Return the ``turned`` field of the batches ``parts`` put one after another."""
    rows, others, at = [], [], 0
    for p in parts:
        t = getattr(p, "turned", None)
        if t is not None:
            rows.append(t[0] + at)
            others.append(t[1])
        at += len(p)
    if not rows:
        return None
    return np.concatenate(rows), DescriptorBatch.concatenate(others)


def _object_array(values) -> np.ndarray:
    out = np.empty(len(values), dtype=object)
    out[:] = list(values)
    return out


def _occlusion_flags(values) -> np.ndarray:
    """Return the occlusion flags as an object array of True, False and None.

    numpy booleans become Python ones, so that every ``flag is True`` test of
    the library reads an occluded sample as occluded; anything else is refused.
    """
    flags = []
    for v in values:
        if v is not None and not isinstance(v, (bool, np.bool_)):
            raise TypeError(f"occluded must hold True, False or None per sample, got {v!r}")
        flags.append(None if v is None else bool(v))
    return _object_array(flags)


class DiagramBatch:
    """The per-slice diagrams of many views in flat arrays, and what the library needs of each.

    The descriptor of a view before its images: all diagram points of all
    slices of all views in one ``(n_points, 2)`` array, the number of points of
    each slice, the number of slices of each view, and each view's occlusion
    flag, view sets, face areas and viewed face. A few hundred bytes per view
    instead of the cloud, its slices and its images.

    Parameters
    ----------
    points : ndarray of shape (n_points, 2)
        (birth, death) points, slice after slice, view after view.
    slice_sizes : ndarray of int of shape (n_total_slices,)
        Points of each slice.
    n_slices : ndarray of int of shape (n_views,)
        Slices of each view.
    occluded, view_sets, face_areas, viewed_face
        Per view, as in :class:`DescriptorBatch`.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice._descriptor import DiagramBatch
    >>> from skslice._persistence import SliceDiagrams
    >>> views = [SliceDiagrams((), (np.array([[0.01, 0.03]]), np.empty((0, 2))))]
    >>> batch = DiagramBatch.from_records(views)
    >>> len(batch), batch.n_slices.tolist(), [d.shape for d in batch.diagrams(0, 1)[0]]
    (1, [2], [(1, 2), (0, 2)])
    """

    def __init__(
        self, points, slice_sizes, n_slices, occluded, view_sets, face_areas, viewed_face
    ):
        self.points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        self.slice_sizes = np.asarray(slice_sizes, dtype=np.int64)
        self.n_slices = np.asarray(n_slices, dtype=np.int64)
        self.occluded = _occlusion_flags(occluded)
        self.view_sets = _object_array(view_sets)
        self.face_areas = np.asarray(face_areas, dtype=np.float64).reshape(-1, 3)
        self.viewed_face = np.asarray(viewed_face, dtype=np.int64)
        self._first_slice = np.concatenate(([0], np.cumsum(self.n_slices)))
        self._first_point = np.concatenate(([0], np.cumsum(self.slice_sizes)))

    @classmethod
    def from_records(cls, records: list) -> DiagramBatch:
        """Return the diagrams and view information of records with a ``diagrams`` attribute."""
        batch = DescriptorBatch.from_records(
            np.zeros((len(records), 1)), records, [len(r.diagrams) for r in records], (1,)
        )
        flat = [d for r in records for d in r.diagrams]
        points = np.concatenate(flat) if flat else np.empty((0, 2))
        sizes = np.fromiter((d.shape[0] for d in flat), dtype=np.int64, count=len(flat))
        return cls(
            points,
            sizes,
            batch.n_observed_slices,
            batch.occluded,
            batch.view_sets,
            batch.face_areas,
            batch.viewed_face,
        )

    @classmethod
    def concatenate(cls, parts: list) -> DiagramBatch:
        """One batch of the views of ``parts``, in order."""
        return cls(
            np.concatenate([p.points for p in parts]),
            np.concatenate([p.slice_sizes for p in parts]),
            np.concatenate([p.n_slices for p in parts]),
            np.concatenate([p.occluded for p in parts]),
            np.concatenate([p.view_sets for p in parts]),
            np.concatenate([p.face_areas for p in parts]),
            np.concatenate([p.viewed_face for p in parts]),
        )

    def __len__(self) -> int:
        return self.n_slices.size

    def diagrams(self, start: int, stop: int) -> list[tuple]:
        """Return the diagrams of views ``start`` to ``stop`` (excluded), one tuple per view."""
        s0, s1 = self._first_slice[start], self._first_slice[stop]
        p0, p1 = self._first_point[s0], self._first_point[s1]
        flat = np.split(self.points[p0:p1], np.cumsum(self.slice_sizes[s0:s1])[:-1])
        if s1 == s0:
            flat = []
        out, at = [], 0
        for k in self.n_slices[start:stop].tolist():
            out.append(tuple(flat[at : at + k]))
            at += k
        return out

    def take(self, idx) -> DiagramBatch:
        """Return the views ``idx`` (integer indices), in that order."""
        idx = np.asarray(idx, dtype=np.int64)
        per_view = [np.arange(self._first_slice[i], self._first_slice[i + 1]) for i in idx]
        slices = np.concatenate(per_view) if per_view else np.empty(0, dtype=np.int64)
        pts = [self.points[self._first_point[s] : self._first_point[s + 1]] for s in slices]
        return DiagramBatch(
            np.concatenate(pts) if pts else np.empty((0, 2)),
            self.slice_sizes[slices],
            self.n_slices[idx],
            self.occluded[idx],
            self.view_sets[idx],
            self.face_areas[idx],
            self.viewed_face[idx],
        )


class DeferredDescriptorBatch(DescriptorBatch):
    """A descriptor batch that keeps the diagrams and makes the images when they are read.

    It behaves as the :class:`DescriptorBatch` of the same diagrams (same
    features, bit for bit), but holds only a :class:`DiagramBatch`: the
    feature rows are computed chunk by chunk (:meth:`row_chunks`,
    :meth:`slice_images`) and the whole matrix only when :attr:`features` is
    read. Made by :meth:`PersistenceImager.transform_deferred`.

    Parameters
    ----------
    diagrams : DiagramBatch
        The diagrams and view information.
    images : callable
        ``images(list of per-view diagram tuples) -> (n_views, n_features) array``.
    n_features : int
        Features per view.
    image_shape : tuple of int
        Pixels of one slice image.
    """

    def __init__(self, diagrams: DiagramBatch, images, n_features: int, image_shape: tuple):
        self.diagrams = diagrams
        self.images = images
        self.image_shape = tuple(int(v) for v in image_shape)
        self._shape = (len(diagrams), int(n_features))
        self._features = None
        self.n_observed_slices = diagrams.n_slices
        self.occluded = diagrams.occluded
        self.view_sets = diagrams.view_sets
        self.face_areas = diagrams.face_areas
        self.viewed_face = diagrams.viewed_face
        self.turned = None

    @property
    def shape(self) -> tuple:
        """``(n_samples, n_features)``, as for the feature array."""
        return self._shape

    def _rows(self, start: int, stop: int) -> np.ndarray:
        return self.images(self.diagrams.diagrams(start, stop))

    @property
    def features(self) -> np.ndarray:
        """The whole feature matrix, computed (once) when first read."""
        if self._features is None:
            out = np.empty(self._shape)
            for a, b, rows in self.row_chunks():
                out[a:b] = rows
            self._features = out
        return self._features

    def row_chunks(self, size: int | None = None):
        """Yield ``(start, stop, rows)`` chunks as :meth:`DescriptorBatch.row_chunks` does."""
        if self._features is not None:
            yield from super().row_chunks(size)
            return
        size = ROW_CHUNK if size is None else size
        for a in range(0, len(self), size):
            b = min(len(self), a + size)
            yield a, b, self._rows(a, b)

    def slice_images(self, cells: np.ndarray) -> np.ndarray:
        """Return the images of cells as :meth:`DescriptorBatch.slice_images` does."""
        if self._features is not None:
            return super().slice_images(cells)
        cells = np.asarray(cells, dtype=np.int64)
        K, S = self.n_slices, self.slice_size
        out = np.empty((cells.size, S))
        samples = cells // K
        for a, b, rows in self.row_chunks():
            sel = np.flatnonzero((samples >= a) & (samples < b))
            if sel.size:
                out[sel] = rows.reshape(-1, S)[cells[sel] - a * K]
        return out

    def __getitem__(self, key) -> DeferredDescriptorBatch:
        idx = _sample_index(key, len(self))
        new = DeferredDescriptorBatch(
            self.diagrams.take(idx), self.images, self._shape[1], self.image_shape
        )
        if self._features is not None:
            new._features = self._features[idx]
        return new

    def __repr__(self) -> str:
        return super().__repr__().replace("DescriptorBatch(", "DeferredDescriptorBatch(", 1)
