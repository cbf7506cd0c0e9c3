"""The descriptor batch: a feature matrix that remembers what the library needs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["DescriptorBatch"]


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
        self.features = features
        self.n_observed_slices = np.asarray(n_observed_slices, dtype=np.int64).reshape(n)
        if occluded is None:
            occluded = [None] * n
        self.occluded = np.empty(n, dtype=object)
        self.occluded[:] = list(occluded)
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

    @classmethod
    def from_records(
        cls, features: np.ndarray, records: list, n_observed: list, image_shape: tuple
    ) -> DescriptorBatch:
        """Build a batch, reading view information from records where they have it."""
        n = len(records)
        areas = np.full((n, 3), np.nan)
        faces = np.full(n, -1, dtype=np.int64)
        for i, r in enumerate(records):
            fa = getattr(r, "face_areas", None)
            if fa is not None:
                areas[i] = fa
            vf = getattr(r, "viewed_face", None)
            if vf is not None:
                faces[i] = vf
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
    def slice_size(self) -> int:
        """Features per slice: the pixels of one persistence image."""
        return int(np.prod(self.image_shape))

    @property
    def n_slices(self) -> int:
        """Slices per sample (``K``)."""
        return self.features.shape[1] // self.slice_size

    @property
    def shape(self) -> tuple:
        """``(n_samples, n_features)``, as for the feature array."""
        return self.features.shape

    @property
    def ndim(self) -> int:
        """Always 2: a batch behaves as a 2-D feature array."""
        return 2

    @property
    def dtype(self):
        """The dtype of the features."""
        return self.features.dtype

    def __len__(self) -> int:
        return self.features.shape[0]

    def __array__(self, dtype=None, copy=None):
        if copy:
            return np.array(self.features, dtype=dtype, copy=True)
        return np.asarray(self.features, dtype=dtype)

    def __getitem__(self, key) -> DescriptorBatch:
        if isinstance(key, tuple):  # scikit-learn indexes rows as X[key, ...]
            if len(key) == 2 and key[1] is Ellipsis:
                key = key[0]
            else:
                raise IndexError("a DescriptorBatch is indexed by samples only")
        if isinstance(key, (int, np.integer)):
            key = [int(key)]
        idx = np.arange(len(self))[key]
        new = object.__new__(DescriptorBatch)
        new.image_shape = self.image_shape
        new.features = self.features[idx]
        for name in ("n_observed_slices", "occluded", "view_sets", "face_areas", "viewed_face"):
            setattr(new, name, getattr(self, name)[idx])
        return new

    def first_slices(self, k: int) -> np.ndarray:
        """The features of the first ``k`` slices (padded slices included)."""
        return self.features[:, : k * self.slice_size]

    def __repr__(self) -> str:
        return (
            f"DescriptorBatch(n_samples={len(self)}, n_slices={self.n_slices}, "
            f"image_shape={self.image_shape})"
        )
