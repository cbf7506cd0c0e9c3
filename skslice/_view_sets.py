"""The view sets "front", "side" and "top": by viewpoint, by the viewed face, at test time.

Training views get their view set from the camera's viewpoint
(:func:`viewpoint_view_sets`, the authors' azimuth-elevation rule) or from the
rank of the viewed face's area (:func:`geometric_view_set`); at test time the
view sets to consult come from the viewed face's area
(:func:`candidate_view_sets`).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "VIEW_SET_NAMES",
    "candidate_view_sets",
    "geometric_view_set",
    "view_set_masks",
    "viewpoint_view_sets",
]

#: The view sets, in this order (also the order of the viewed face's area rank,
#: largest first).
VIEW_SET_NAMES = ("front", "side", "top")


def view_set_masks(azimuth: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """Boolean (n, 3) membership in (front, side, top) by the authors' rule."""
    az = np.mod(np.asarray(azimuth, dtype=np.float64), 360.0)
    el = np.asarray(elevation, dtype=np.float64)
    mid = (el >= 40) & (el <= 140)
    front = mid & ((az <= 50) | ((az >= 130) & (az <= 230)) | (az >= 310))
    side = mid & (((az >= 40) & (az <= 140)) | ((az >= 220) & (az <= 320)))
    top = (el <= 50) | (el >= 130)
    return np.stack([front, side, top], axis=-1)


def viewpoint_view_sets(azimuth: float, elevation: float) -> tuple[str, ...]:
    """Return the view sets a viewpoint belongs to, by the authors' azimuth-elevation rule.

    front: azimuth in [0, 50] or [130, 230] or [310, 360), elevation in [40, 140];
    side: azimuth in [40, 140] or [220, 320], elevation in [40, 140];
    top: elevation in [0, 50] or [130, 180]. These are the authors' closed
    intervals (smartslab/THOR; their grid stops at azimuth 355 and elevations
    10 and 170), extended to the full circle so that every viewpoint is in at
    least one set. The sets overlap near their borders.

    Parameters
    ----------
    azimuth, elevation : float
        Degrees, as in :func:`render_view`.

    Returns
    -------
    view_sets : tuple of str
        Names among ("front", "side", "top"), in that order.

    Examples
    --------
    >>> from skslice import viewpoint_view_sets
    >>> viewpoint_view_sets(0, 90), viewpoint_view_sets(90, 90), viewpoint_view_sets(0, 10)
    (('front',), ('side',), ('top',))
    >>> viewpoint_view_sets(45, 45)
    ('front', 'side', 'top')
    """
    if not np.isscalar(azimuth) or not np.isscalar(elevation):
        raise TypeError("azimuth and elevation must be single numbers")
    mask = view_set_masks(np.array([azimuth]), np.array([elevation]))[0]
    return tuple(n for n, m in zip(VIEW_SET_NAMES, mask) if m)


def geometric_view_set(face_areas, viewed_face: int) -> str:
    """Return the view set named by the rank of the viewed face's area among the three.

    The largest face of the view box seen → ``"front"``, the middle one →
    ``"side"``, the smallest → ``"top"``. Ties are broken by axis order (x
    before y before z), so the answer is deterministic.

    Parameters
    ----------
    face_areas : array-like of shape (3,)
        Areas of the box faces perpendicular to x, y and z.
    viewed_face : {0, 1, 2}
        The face the camera sees.

    Returns
    -------
    view_set : {"front", "side", "top"}
        The name given by the rank of ``face_areas[viewed_face]``.

    Examples
    --------
    >>> from skslice import geometric_view_set
    >>> geometric_view_set([0.02, 0.01, 0.005], 0)
    'front'
    >>> geometric_view_set([0.02, 0.01, 0.005], 2)
    'top'
    """
    areas = np.asarray(face_areas, dtype=np.float64)
    if areas.shape != (3,) or not np.isfinite(areas).all():
        raise ValueError(f"face_areas must be 3 finite numbers, got {face_areas!r}")
    if viewed_face not in (0, 1, 2):
        raise ValueError(f"viewed_face must be 0, 1 or 2, got {viewed_face!r}")
    order = np.argsort(-areas, kind="stable")  # largest first, ties by axis order
    rank = int(np.flatnonzero(order == viewed_face)[0])
    return VIEW_SET_NAMES[rank]


def candidate_view_sets(face_areas, viewed_face: int, tolerance: float = 0.2) -> tuple:
    """Return the view sets to consult for a view, from the area of the face the camera sees.

    Two faces count as equal when their areas differ by at most ``tolerance``
    of the larger. The viewed face can then take a range of ranks among the
    three faces; each possible rank contributes the published view sets:
    largest → front and side, middle → side, smallest → side and top; when
    all three faces are equal, front alone. No per-object rule.

    Parameters
    ----------
    face_areas : array-like of shape (3,)
        Areas of the view box's faces perpendicular to x, y, z.
    viewed_face : {0, 1, 2}
        The face the camera sees.
    tolerance : float, default=0.2
        Relative tolerance for equal areas.

    Returns
    -------
    view_sets : tuple of str
        In the order front, side, top.

    Examples
    --------
    >>> from skslice import candidate_view_sets
    >>> candidate_view_sets([0.01, 0.02, 0.04], 2)
    ('front', 'side')
    >>> candidate_view_sets([0.01, 0.02, 0.04], 0)
    ('side', 'top')
    >>> candidate_view_sets([0.04, 0.039, 0.041], 1)
    ('front',)
    """
    a = np.asarray(face_areas, dtype=np.float64)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"face_areas must be 3 finite numbers, got {face_areas!r}")
    v = a[viewed_face]
    others = np.delete(a, viewed_face)

    def equal(p, q):
        return abs(p - q) <= tolerance * max(p, q)

    eq = [equal(v, o) for o in others]
    if all(eq) and equal(others[0], others[1]):
        return ("front",)
    larger = sum(o > v and not e for o, e in zip(others, eq))
    ties = sum(eq)
    ranks = range(larger, larger + ties + 1)
    names = {0: ("front", "side"), 1: ("side",), 2: ("side", "top")}
    chosen = {s for r in ranks for s in names[r]}
    return tuple(s for s in ("front", "side", "top") if s in chosen)
