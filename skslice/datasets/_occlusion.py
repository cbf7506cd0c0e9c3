"""Synthetic occlusion: hide part of a view as an occluder in front of it would."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.utils import check_random_state

from .._cloud import ObjectCloud, as_object_cloud, check_batch

#: Width in pixels of the boundary band along the occluding edge, and the focal
#: length in pixels that turns it into a slope (OCID's camera).
BOUNDARY_WIDTH, FOCAL_LENGTH = 2.0, 570.3

__all__ = ["occlude_views"]


def occlude_views(
    X: Sequence,
    *,
    hidden: tuple[float, float] = (0.2, 0.6),
    boundary_width: float = BOUNDARY_WIDTH,
    focal_length: float = FOCAL_LENGTH,
    random_state=None,
) -> list[ObjectCloud]:
    """Return copies of views with a part hidden behind a straight occluding edge.

    An occluder between the camera and an object hides a region of the image
    bounded, near the object, by roughly a straight edge. For each view, a
    random direction in the image plane is drawn, and the points beyond a line
    perpendicular to it are removed so that a fraction of the points drawn
    uniformly from ``hidden`` disappears. In 3-D the cut is a plane through the
    camera centre. The points within ``boundary_width`` pixels of the line are
    marked as occlusion boundary and the copy is marked occluded, as
    :func:`skslice.scene.extract_objects` marks real occluded objects.

    Parameters
    ----------
    X : list of ObjectCloud or of array-like of shape (n_points, 3)
        Views in their camera frame (camera at ``cloud.camera``, looking along
        +z).
    hidden : tuple of float, default=(0.2, 0.6)
        Range of the fraction of points hidden.
    boundary_width : float, default=2.0
        Width, in pixels, of the band along the cut marked as boundary.
    focal_length : float, default=570.3
        Focal length in pixels that converts ``boundary_width`` into an angle.
    random_state : int, RandomState or None, default=None
        Seed for the cuts.

    Returns
    -------
    occluded : list of ObjectCloud
        One copy per view, with ``boundary`` and ``occluded=True`` set and the
        other fields (``view_set``, ``mirror``, ``instance_id``) kept.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> from skslice.datasets import occlude_views
    >>> rng = np.random.default_rng(0)
    >>> view = ObjectCloud(rng.uniform(-0.05, 0.05, size=(1000, 3)) + [0, 0, 1])
    >>> cut = occlude_views([view], hidden=(0.5, 0.5), random_state=0)[0]
    >>> cut.n_points, cut.occluded, bool(cut.boundary.any())
    (500, True, True)
    """
    lo, hi = _hidden_range(hidden)
    if boundary_width < 0 or focal_length <= 0:
        raise ValueError("boundary_width must be >= 0 and focal_length > 0")
    rng = check_random_state(random_state)
    out = []
    for i, item in enumerate(check_batch(X, "views")):
        cloud = _camera_frame_view(item, i)
        theta = rng.uniform(0.0, 2.0 * np.pi)
        frac = rng.uniform(lo, hi)
        out.append(_cut(cloud, theta, frac, boundary_width / focal_length))
    return out


def occluded_copies(
    X: Sequence, seed: int, first: int = 0, hidden: tuple[float, float] = (0.2, 0.6)
) -> list[ObjectCloud]:
    """Return :func:`occlude_views` copies, each view's cut from its own stream.

    The other options are :func:`occlude_views`'s defaults. The direction
    and the hidden fraction (in ``hidden``) of view ``i`` are drawn from
    ``np.random.default_rng([seed, first + i])``: a view gets the same cut
    whatever other views it is occluded with, so that training views made
    chunk by chunk are those made all at once.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> from skslice.datasets._occlusion import occluded_copies
    >>> rng = np.random.default_rng(0)
    >>> views = [ObjectCloud(rng.uniform(-0.05, 0.05, size=(500, 3)) + [0, 0, 1])
    ...          for _ in range(3)]
    >>> whole = occluded_copies(views, seed=1)
    >>> part = occluded_copies(views[2:], seed=1, first=2)
    >>> bool(np.array_equal(whole[2].points, part[0].points))
    True
    """
    lo, hi = _hidden_range(hidden)
    out = []
    for i, item in enumerate(check_batch(X, "views")):
        cloud = _camera_frame_view(item, i)
        rng = np.random.default_rng([int(seed), int(first) + i])
        theta = rng.uniform(0.0, 2.0 * np.pi)
        frac = rng.uniform(lo, hi)
        out.append(_cut(cloud, theta, frac, BOUNDARY_WIDTH / FOCAL_LENGTH))
    return out


def _hidden_range(hidden) -> tuple[float, float]:
    lo, hi = (float(v) for v in hidden)
    if not 0.0 <= lo <= hi < 1.0:
        raise ValueError(f"hidden must be (low, high) with 0 <= low <= high < 1, got {hidden!r}")
    return lo, hi


def _camera_frame_view(item, i: int) -> ObjectCloud:
    cloud = as_object_cloud(item, i)
    if (cloud.points[:, 2] - cloud.camera[2] <= 0).any():
        raise ValueError(
            f"X[{i}] has points behind its camera; occlude_views needs views in their "
            "camera frame (looking along +z)"
        )
    return cloud


def _cut(cloud: ObjectCloud, theta: float, frac: float, band: float) -> ObjectCloud:
    """Return the copy of ``cloud`` with ``frac`` of its points hidden beyond direction ``theta``.

    ``band`` is the boundary band's width as a slope (pixels / focal length).
    """
    rel = cloud.points - cloud.camera
    s = (np.cos(theta) * rel[:, 0] + np.sin(theta) * rel[:, 1]) / rel[:, 2]
    n = s.size
    n_keep = max(1, n - round(frac * n))
    order = np.argsort(s, kind="stable")
    keep = np.zeros(n, dtype=bool)
    keep[order[:n_keep]] = True
    edge = s[order[n_keep - 1]] if n_keep < n else np.inf
    boundary = s[keep] >= edge - band
    if not boundary.any():
        boundary[np.argmax(s[keep])] = True
    return cloud._evolve(
        points=_readonly(cloud.points[keep]),
        boundary=_readonly(boundary),
        occluded=True,
        transform=None,
        box_extent=None,
        viewed_face=None,
        slices=None,
        diagrams=None,
    )


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
