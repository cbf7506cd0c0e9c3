"""The record that flows through the method: one view of one object.

An :class:`ObjectCloud` starts as the points of one object seen from one camera
and collects, stage by stage, what each transformer adds: the normalised frame
(:class:`~skslice.ViewNormalizer`), the slices (:class:`~skslice.Slicer`) and
the per-slice persistence diagrams (:class:`~skslice.SlicePersistence`).
Records are immutable; a stage returns a new record with more filled in.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

__all__ = ["ObjectCloud", "as_object_cloud", "check_points"]

#: Names of the three faces of a view box, by the axis they are perpendicular to.
FACE_NAMES = ("x", "y", "z")


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _numeric_array(value: Any, name: str, dtype=np.float64) -> np.ndarray:
    """``value`` as a fresh numeric array, or a TypeError naming ``name``."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":  # the common case, fast
        return value.astype(dtype, copy=True)
    if value is None:
        raise TypeError(f"{name} is None; expected an array of numbers")
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} is a string; expected an array of numbers")
    try:
        arr = np.array(value, copy=True)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ValueError(f"{name} is not a rectangular array of numbers: {exc}") from None
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.bool_)
    ):
        raise TypeError(f"{name} must hold numbers, got an array of dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise TypeError(f"{name} must hold real numbers, got complex values")
    return arr.astype(dtype, copy=False)


def check_points(points: Any, name: str = "points") -> np.ndarray:
    """Validate a point cloud and return it as a new ``(n, 3)`` float64 array.

    Parameters
    ----------
    points : array-like of shape (n_points, 3)
        Coordinates in metres.
    name : str, default="points"
        The name used in error messages.

    Returns
    -------
    points : ndarray of shape (n_points, 3), dtype float64
        A copy of the input.

    Raises
    ------
    TypeError
        If ``points`` is None, a string or holds non-numeric values.
    ValueError
        If it is not of shape (n, 3), is empty, or holds NaN or infinity.

    Examples
    --------
    >>> from skslice._cloud import check_points
    >>> check_points([[0, 0, 1], [0.1, 0, 1]]).shape
    (2, 3)
    """
    arr = _numeric_array(points, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n_points, 3), got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name} is empty: a cloud needs at least one point")
    if not np.isfinite(arr).all():
        bad = int((~np.isfinite(arr)).any(axis=1).sum())
        raise ValueError(f"{name} holds NaN or infinity in {bad} of {arr.shape[0]} points")
    return arr


@dataclass(frozen=True, eq=False, repr=False)
class ObjectCloud:
    """One view of one object: its points, and what the method adds to them.

    Parameters
    ----------
    points : array-like of shape (n_points, 3)
        Point coordinates in metres. Clouds made from a depth image are in the
        camera frame (camera at the origin, looking along +z).
    boundary : array-like of shape (n_points,) of bool, default=None
        Whether each point lies on an occlusion boundary (the object's mask
        borders a closer object or the image border there). None: unknown.
    occluded : bool, default=None
        Whether the object is occluded; None when unknown. When ``boundary`` is
        given and ``occluded`` is None, the object counts as occluded exactly
        when some point lies on the boundary.
    view_set : str or tuple of str, default=None
        The view set ("front", "side", "top", ...) a training view belongs to;
        a tuple when it belongs to several (the published view sets overlap).
    camera : array-like of shape (3,), default=None
        Camera position in the frame of ``points``; None means the origin.
    instance_id : int, default=None
        The instance id of the object in its frame, when it came from one.
    mirror : {0, 1, 2, 3}, default=0
        Mirroring augmentation applied by :class:`~skslice.ViewNormalizer`
        before its final ``alpha`` rotation, as the authors do: 0 none, 1 mirror
        x, 2 mirror y, 3 both. Training views carry it; real views leave it 0.
    transform : ndarray of shape (4, 4), default=None
        Set by :class:`~skslice.ViewNormalizer`: the affine map from the input
        frame to the normalised frame (``points = (R @ p_in + t)``, in
        homogeneous form). None for a cloud that has not been normalised.
    box_extent : ndarray of shape (3,), default=None
        Set by :class:`~skslice.ViewNormalizer`: the extents of the view box
        along its x, y and z axes (before the final ``alpha`` rotation), of
        the points between its ``extent_quantile`` and the complement.
    viewed_face : int, default=None
        Set by :class:`~skslice.ViewNormalizer`: the axis (0, 1, 2) that the
        box face seen by the camera is perpendicular to.
    slices : tuple of ndarray of shape (m_i, 2), default=None
        Set by :class:`~skslice.Slicer`: the (x, y) coordinates of the points
        of each slice, in slice order (a slice may be empty).
    diagrams : tuple of ndarray of shape (d_i, 2), default=None
        Set by :class:`~skslice.SlicePersistence`: one (birth, death)
        persistence diagram per slice.
    turned : ObjectCloud, default=None
        Set by :class:`~skslice.ViewNormalizer` with ``occluded_end="both"`` on
        an occluded view: the same view normalised the other way round (its x
        and y axes negated before the ``alpha`` rotation, so that the end that
        came last comes first). :class:`~skslice.Slicer`,
        :class:`~skslice.SlicePersistence` and :class:`~skslice.PersistenceImager`
        process it with its view; the library consults both.

    Attributes
    ----------
    n_points : int
        Number of points.
    face_areas : ndarray of shape (3,) or None
        Areas of the view box's faces perpendicular to x, y and z.
    n_slices : int or None
        Number of slices (or diagrams), when known.
    view_sets : tuple of str
        The view sets of the view as a tuple (empty when unknown).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> cloud = ObjectCloud(np.array([[0.0, 0.0, 1.0], [0.05, 0.02, 1.01]]))
    >>> cloud.n_points, cloud.occluded
    (2, None)
    >>> ObjectCloud(np.zeros((2, 3)), boundary=[True, False]).occluded
    True
    """

    points: np.ndarray
    boundary: np.ndarray | None = None
    occluded: bool | None = None
    view_set: str | None = None
    camera: np.ndarray | None = None
    instance_id: int | None = None
    mirror: int = 0
    transform: np.ndarray | None = None
    box_extent: np.ndarray | None = None
    viewed_face: int | None = None
    slices: tuple | None = None
    diagrams: tuple | None = None
    turned: ObjectCloud | None = None

    def __post_init__(self) -> None:
        pts = check_points(self.points)
        n = pts.shape[0]
        object.__setattr__(self, "points", _readonly(pts))
        boundary = self.boundary
        if boundary is not None:
            b = np.asarray(boundary)
            if b.shape != (n,):
                raise ValueError(f"boundary must have shape ({n},) to match points, got {b.shape}")
            if b.dtype != bool:
                if not np.issubdtype(b.dtype, np.number) or not np.isin(b, (0, 1)).all():
                    raise TypeError("boundary must hold booleans (or 0/1)")
            object.__setattr__(self, "boundary", _readonly(b.astype(bool, copy=True)))
        occluded = self.occluded
        if occluded is not None and not isinstance(occluded, (bool, np.bool_)):
            raise TypeError(f"occluded must be True, False or None, got {occluded!r}")
        if occluded is None and self.boundary is not None:
            occluded = bool(self.boundary.any())
        object.__setattr__(self, "occluded", None if occluded is None else bool(occluded))
        view_set = self.view_set
        if view_set is not None and not isinstance(view_set, str):
            if not isinstance(view_set, (tuple, list)) or not all(
                isinstance(v, str) for v in view_set
            ):
                raise TypeError(
                    f"view_set must be a string, a tuple of strings or None, got {view_set!r}"
                )
            object.__setattr__(self, "view_set", tuple(view_set))
        if self.mirror not in (0, 1, 2, 3):
            raise ValueError(f"mirror must be 0, 1, 2 or 3, got {self.mirror!r}")
        camera = np.zeros(3) if self.camera is None else _numeric_array(self.camera, "camera")
        if camera.shape != (3,) or not np.isfinite(camera).all():
            raise ValueError(f"camera must be 3 finite numbers, got {camera!r}")
        object.__setattr__(self, "camera", _readonly(camera))
        if self.instance_id is not None and not isinstance(self.instance_id, numbers.Integral):
            raise TypeError(f"instance_id must be an integer or None, got {self.instance_id!r}")
        if self.transform is not None:
            t = _numeric_array(self.transform, "transform")
            if t.shape != (4, 4):
                raise ValueError(f"transform must have shape (4, 4), got {t.shape}")
            object.__setattr__(self, "transform", _readonly(t))
        if self.box_extent is not None:
            e = _numeric_array(self.box_extent, "box_extent")
            if e.shape != (3,):
                raise ValueError(f"box_extent must have shape (3,), got {e.shape}")
            object.__setattr__(self, "box_extent", _readonly(e))
        if self.viewed_face is not None and self.viewed_face not in (0, 1, 2):
            raise ValueError(f"viewed_face must be 0, 1, 2 or None, got {self.viewed_face!r}")
        for name in ("slices", "diagrams"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _as_2col_tuple(value, name))
        if self.turned is not None and not isinstance(self.turned, ObjectCloud):
            raise TypeError(f"turned must be an ObjectCloud or None, got {self.turned!r}")

    # -- derived quantities -------------------------------------------------
    @property
    def n_points(self) -> int:
        """Number of points of the cloud."""
        return int(self.points.shape[0])

    @property
    def face_areas(self) -> np.ndarray | None:
        """Areas of the view box's faces perpendicular to x, y and z (None before normalising)."""
        if self.box_extent is None:
            return None
        ex, ey, ez = self.box_extent
        return np.array([ey * ez, ex * ez, ex * ey])

    @property
    def view_sets(self) -> tuple:
        """The view sets this view belongs to, as a tuple (empty when unknown)."""
        if self.view_set is None:
            return ()
        return (self.view_set,) if isinstance(self.view_set, str) else self.view_set

    @property
    def n_slices(self) -> int | None:
        """Number of diagrams, else of slices, when the record has them; else None."""
        if self.diagrams is not None:
            return len(self.diagrams)
        if self.slices is not None:
            return len(self.slices)
        return None

    def replace(self, **changes: Any) -> ObjectCloud:
        """Return a copy of this record with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields of the record, by field name (``points``, ``boundary``,
            ``view_set``, ...), checked and converted as the constructor does.

        Returns
        -------
        cloud : ObjectCloud
            A new record; this one is unchanged.

        Examples
        --------
        >>> import numpy as np
        >>> from skslice import ObjectCloud
        >>> ObjectCloud(np.zeros((1, 3))).replace(view_set="top").view_set
        'top'
        """
        return replace(self, **changes)

    def _evolve(self, **changes: Any) -> ObjectCloud:
        """Replace like :meth:`replace` for fields the caller has validated."""
        new = object.__new__(ObjectCloud)
        fields = new.__dict__
        fields.update(self.__dict__)
        fields.update(changes)
        return new

    def __repr__(self) -> str:
        parts = [f"n_points={self.n_points}"]
        for name in ("occluded", "view_set", "instance_id", "viewed_face"):
            value = getattr(self, name)
            if value is not None:
                parts.append(f"{name}={value!r}")
        if self.transform is not None:
            parts.append("normalized=True")
        if self.n_slices is not None:
            parts.append(f"n_slices={self.n_slices}")
        if self.diagrams is not None:
            parts.append("diagrams=True")
        return f"ObjectCloud({', '.join(parts)})"

    def __reduce__(self):
        values = {f: getattr(self, f) for f in self.__dataclass_fields__}
        return (_rebuild, (values,))


def _rebuild(values: dict) -> ObjectCloud:
    return ObjectCloud(**values)


def _as_2col_tuple(value: Any, name: str, copy: bool = True) -> tuple:
    """Return a sequence of (m, 2) arrays as a tuple of float arrays (read-only copies).

    With ``copy=False`` float64 (m, 2) arrays are taken as they are (for a
    caller that only reads them).
    """
    if isinstance(value, np.ndarray) or not hasattr(value, "__iter__"):
        raise TypeError(f"{name} must be a sequence of (m, 2) arrays, one per slice")
    out = []
    for i, item in enumerate(value):
        if (
            not copy
            and isinstance(item, np.ndarray)
            and item.dtype == np.float64
            and item.ndim == 2
            and item.shape[1] == 2
        ):
            out.append(item)
            continue
        arr = _numeric_array(item, f"{name}[{i}]")
        if arr.size == 0:
            arr = arr.reshape(0, 2)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise ValueError(f"{name}[{i}] must have shape (m, 2), got {arr.shape}")
        out.append(_readonly(arr))
    return tuple(out)


def as_object_cloud(obj: Any, index: int | None = None) -> ObjectCloud:
    """Return an :class:`ObjectCloud` from a record or from a plain ``(n, 3)`` array.

    Parameters
    ----------
    obj : ObjectCloud or array-like of shape (n_points, 3)
        The cloud.
    index : int, default=None
        Position of the cloud in its batch, for error messages.

    Returns
    -------
    cloud : ObjectCloud

    Examples
    --------
    >>> from skslice._cloud import as_object_cloud
    >>> as_object_cloud([[0.0, 0.0, 1.0]])
    ObjectCloud(n_points=1)
    """
    if isinstance(obj, ObjectCloud):
        return obj
    name = "points" if index is None else f"X[{index}]"
    return ObjectCloud(check_points(obj, name))


def check_batch(X: Any, what: str = "clouds") -> list:
    """``X`` as a list, with a clear error for a non-sequence or an empty batch."""
    if X is None:
        raise TypeError(f"X is None; expected a list of {what}")
    if isinstance(X, (str, bytes, dict)):
        raise TypeError(f"X must be a list of {what}, got {type(X).__name__}")
    if isinstance(X, ObjectCloud):
        raise TypeError(f"X must be a list of {what}; wrap a single cloud as [cloud]")
    if isinstance(X, np.ndarray) and X.ndim == 2 and X.shape[1] == 3 and X.dtype != object:
        raise TypeError(
            f"X is one (n, 3) array; pass a list of {what} (e.g. [points]) so that "
            "each cloud is one sample"
        )
    try:
        items = list(X)
    except TypeError:
        raise TypeError(f"X must be a list of {what}, got {type(X).__name__}") from None
    if not items:
        raise ValueError(f"X is empty: expected at least one of the {what}")
    return items


def _joined_rows(arrays: list) -> np.ndarray | None:
    """Return one read-only view of 2-D float arrays lying back to back in one buffer, or None.

    Records made together (the normalised points of a group, the slices of a
    cloud) are views of one array, in order: their concatenation is then that
    array's rows, without a copy. Empty arrays are skipped.
    """
    full = [a for a in arrays if a.shape[0]]
    if not full:
        return None
    first = full[0]
    base = first.base
    if base is None or first.ndim != 2 or first.dtype != np.float64:
        return None
    width = first.shape[1]
    row = 8 * width
    at = first.__array_interface__["data"][0]
    for a in full:
        if (
            a.base is not base
            or a.ndim != 2
            or a.shape[1] != width
            or a.dtype != np.float64
            or a.strides != (row, 8)
            or a.__array_interface__["data"][0] != at
        ):
            return None
        at += a.shape[0] * row
    n = sum(a.shape[0] for a in full)
    if any(a.ndim != 2 or a.shape[1] != width for a in arrays):
        return None
    return np.lib.stride_tricks.as_strided(first, (n, width), (row, 8), writeable=False)
