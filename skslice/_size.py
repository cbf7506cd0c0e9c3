"""Check sizes against training views: is an observed size plausible for an object.

:class:`~skslice.ViewNormalizer` measures every view's box (extents of the
points between two quantiles, ``extent_quantile``; face areas; the viewed
face). Over the unoccluded training views of an object
these measurements form a distribution; an observed view is compared with it
dimension by dimension, on the sorted extents (largest, middle, smallest) in
log scale, with a Gaussian kernel of width ``tolerance`` (a relative error of
the measurement: sensor noise, the cut of a real mask above the table). An
occluded view is only an upper bound of the object's size: it is checked only
for being too large.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

__all__ = ["SizeModel", "sorted_extents"]


def sorted_extents(face_areas) -> np.ndarray:
    """Box extents, largest first, recovered from the areas of the box faces.

    The faces perpendicular to x, y, z have areas ``(ey ez, ex ez, ex ey)``, so
    ``ex = sqrt(Ay Az / Ax)`` and so on. Rows with a non-positive or unknown
    area give NaN.

    Parameters
    ----------
    face_areas : array-like of shape (n, 3)

    Returns
    -------
    extents : ndarray of shape (n, 3)

    Examples
    --------
    >>> from skslice._size import sorted_extents
    >>> sorted_extents([[0.02 * 0.01, 0.1 * 0.01, 0.1 * 0.02]]).round(3).tolist()
    [[0.1, 0.02, 0.01]]
    """
    A = np.asarray(face_areas, dtype=np.float64).reshape(-1, 3)
    ok = np.isfinite(A).all(axis=1) & (A > 0).all(axis=1)
    out = np.full(A.shape, np.nan)
    a = A[ok]
    ex = np.sqrt(a[:, 1] * a[:, 2] / a[:, 0])
    ey = np.sqrt(a[:, 0] * a[:, 2] / a[:, 1])
    ez = np.sqrt(a[:, 0] * a[:, 1] / a[:, 2])
    out[ok] = -np.sort(-np.column_stack([ex, ey, ez]), axis=1)
    return out


class SizeModel:
    """Per class, the log sorted extents of its unoccluded training views.

    ``pvalues`` gives, per sample and class, the smallest over the three
    dimensions of the tail probability of the observation under the class's
    smoothed distribution: two-sided ``2 min(F, 1 - F)`` for an unoccluded
    view, upper ``min(1, 2 (1 - F))`` for an occluded one (``F`` the smoothed
    distribution function). A class with no usable training view, or a sample
    without a measured box, gets 1 (no evidence either way).
    ``joint_pvalues`` judges the three extents together instead.

    Parameters
    ----------
    tolerance : float
        Kernel width in log units (0.1: a measurement about 10 % off).
    """

    def __init__(self, tolerance: float):
        self.tolerance = float(tolerance)

    def fit(self, face_areas, occluded, y, classes) -> SizeModel:
        ext = sorted_extents(face_areas)
        whole = np.array([o is not True for o in occluded], dtype=bool)
        ok = whole & np.isfinite(ext).all(axis=1)
        y = np.asarray(y)
        self.classes_ = np.asarray(classes)
        self.log_extents_ = []
        for c in self.classes_:
            rows = np.log(ext[ok & (y == c)])
            # mirrorings share their box: keep each measurement once
            self.log_extents_.append(np.unique(rows, axis=0) if rows.size else rows)
        self.joint_reference_ = [self._reference(V) for V in self.log_extents_]
        return self

    def _reference(self, V: np.ndarray) -> np.ndarray | None:
        """Sorted leave-one-out kernel densities of a class's own views (None: under 2)."""
        if V.shape[0] < 2:
            return None
        h = self.tolerance
        K = np.exp(-((V[:, None, :] - V[None, :, :]) ** 2).sum(axis=2) / (2.0 * h * h))
        np.fill_diagonal(K, 0.0)
        return np.sort(K.sum(axis=1) / (V.shape[0] - 1))

    def joint_pvalues(self, face_areas, occluded) -> np.ndarray:
        """Plausibility of each sample's box under each class, the three extents together.

        The Gaussian kernel density (width ``tolerance`` in every log extent)
        of the class's training views at the observed log extents, as the
        share of the class's own views whose leave-one-out density is at most
        as high: a box between two typical ones of a class, which the
        per-dimension check of :meth:`pvalues` passes, can still be one of no
        view of it. An occluded sample gets :meth:`pvalues` (its box is only
        an upper bound); a class with fewer than two training views, or a
        sample without a measured box, gets 1.

        Parameters
        ----------
        face_areas : array-like of shape (n, 3)
            The face areas of the samples' boxes.
        occluded : sequence of bool
            Whether each sample is occluded.

        Returns
        -------
        pvalues : ndarray of shape (n, n_classes)
            Values in [0, 1].

        Examples
        --------
        >>> import numpy as np
        >>> from skslice._size import SizeModel
        >>> rng = np.random.default_rng(0)
        >>> ext = np.exp(rng.normal(0, 0.05, (50, 3))) * [0.2, 0.1, 0.05]
        >>> areas = np.column_stack([ext[:, 1] * ext[:, 2], ext[:, 0] * ext[:, 2],
        ...                          ext[:, 0] * ext[:, 1]])
        >>> sm = SizeModel(0.1).fit(areas, [False] * 50, [0] * 50, [0])
        >>> p = sm.joint_pvalues(areas[:2] * [[1, 1, 1], [4, 4, 4]], [False, False])
        >>> bool(p[0, 0] > 0.1), bool(p[1, 0] < 0.01)
        (True, True)
        """
        obs = np.log(sorted_extents(face_areas))
        n = obs.shape[0]
        P = np.ones((n, self.classes_.size))
        ok = np.isfinite(obs).all(axis=1)
        h = self.tolerance
        references = getattr(self, "joint_reference_", None)
        if references is None:  # a model saved before the joint check
            references = [self._reference(V) for V in self.log_extents_]
        for j, (V, ref) in enumerate(zip(self.log_extents_, references)):
            if ref is None or not ok.any():
                continue
            d2 = ((obs[ok][:, None, :] - V[None, :, :]) ** 2).sum(axis=2)
            density = np.exp(-d2 / (2.0 * h * h)).mean(axis=1)
            P[ok, j] = np.searchsorted(ref, density, side="right") / ref.size
        occ = np.array([o is True for o in occluded], dtype=bool)
        if occ.any():
            P[occ] = self.pvalues(np.asarray(face_areas)[occ], [True] * int(occ.sum()))
        return P

    def cdf(self, face_areas, tolerance: float | None = None) -> np.ndarray:
        """Smoothed distribution function per (sample, class, dimension); NaN when unknown."""
        h = self.tolerance if tolerance is None else float(tolerance)
        obs = np.log(sorted_extents(face_areas))
        n, c = obs.shape[0], self.classes_.size
        F = np.full((n, c, 3), np.nan)
        for j, V in enumerate(self.log_extents_):
            if V.shape[0] == 0:
                continue
            # (n, 3, m): the kernel mass below each observation, averaged over the views
            z = (obs[:, :, None] - V.T[None, :, :]) / h
            F[:, j, :] = ndtr(z).mean(axis=2)
        return F

    def pvalues(self, face_areas, occluded, tolerance: float | None = None) -> np.ndarray:
        """Plausibility in [0, 1] of each sample's size under each class, (n, n_classes)."""
        F = self.cdf(face_areas, tolerance)
        occ = np.array([o is True for o in occluded], dtype=bool)
        upper = np.minimum(1.0, 2.0 * (1.0 - F))
        both = 2.0 * np.minimum(F, 1.0 - F)
        p = np.where(occ[:, None, None], upper, both)
        p = np.where(np.isnan(p), 1.0, p)
        return p.min(axis=2)
