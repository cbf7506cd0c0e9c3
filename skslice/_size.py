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
        return self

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
