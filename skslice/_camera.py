"""Pinhole camera intrinsics, back-projection and projection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Intrinsics", "backproject"]


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera intrinsics.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels.
    cx, cy : float
        Principal point in pixels (column, row).
    width, height : int
        Image size in pixels.

    Examples
    --------
    >>> from skslice import Intrinsics
    >>> Intrinsics.ocid()
    Intrinsics(fx=570.3, fy=570.3, cx=319.5, cy=239.5, width=640, height=480)
    """

    fx: float = 570.3
    fy: float = 570.3
    cx: float = 319.5
    cy: float = 239.5
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            v = getattr(self, name)
            if not isinstance(v, (int, float, np.number)) or not np.isfinite(v):
                raise ValueError(f"Intrinsics.{name} must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if int(v) != v or v <= 0:
                raise ValueError(f"Intrinsics.{name} must be a positive integer, got {v!r}")
            object.__setattr__(self, name, int(v))

    @classmethod
    def ocid(cls) -> Intrinsics:
        """Return OCID's ASUS Xtion: fx = fy = 570.3, cx = 319.5, cy = 239.5, 640×480."""
        return cls()

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def pixel_rays(self) -> np.ndarray:
        """Return the unnormalised ray direction of every pixel.

        Returns
        -------
        rays : ndarray of shape (height, width, 3)
            ``((u - cx) / fx, (v - cy) / fy, 1)`` at row ``v``, column ``u``: a camera-frame
            direction whose z component is 1, so ``depth[..., None] * rays`` is the pixel's
            point in metres.
        """
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        return np.stack(
            [(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u)], axis=-1
        )

    def project(self, points: np.ndarray) -> np.ndarray:
        """Return the pixel coordinates of camera-frame points.

        Parameters
        ----------
        points : array-like of shape (n, 3)
            Points in the camera frame (x right, y down, z along the optical axis), in metres;
            z must be non-zero.

        Returns
        -------
        uv : ndarray of shape (n, 2)
            Column ``u`` and row ``v`` of each point's projection, in pixels (not rounded, not
            clipped to the image).
        """
        p = np.asarray(points, dtype=np.float64)
        return np.stack(
            [self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy], axis=1
        )


def backproject(depth: np.ndarray, mask: np.ndarray | None, intrinsics: Intrinsics) -> np.ndarray:
    """Camera-frame points (metres) of the pixels of ``mask`` with a depth reading.

    Parameters
    ----------
    depth : ndarray of shape (height, width)
        Depth along the optical axis in metres; 0 or non-finite means no reading.
    mask : ndarray of shape (height, width) of bool, or None
        The pixels to back-project; None means all.
    intrinsics : Intrinsics
        The camera.

    Returns
    -------
    points : ndarray of shape (n, 3)
        In row-major pixel order.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Intrinsics
    >>> from skslice._camera import backproject
    >>> K = Intrinsics(fx=1.0, fy=1.0, cx=0.0, cy=0.0, width=2, height=1)
    >>> backproject(np.array([[1.0, 2.0]]), None, K)
    array([[0., 0., 1.],
           [2., 0., 2.]])
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"depth has shape {depth.shape}, the intrinsics say "
            f"{(intrinsics.height, intrinsics.width)}"
        )
    valid = np.isfinite(depth) & (depth > 0)
    if mask is not None:
        valid &= np.asarray(mask, dtype=bool)
    v, u = np.nonzero(valid)
    z = depth[v, u]
    return np.stack(
        [(u - intrinsics.cx) * z / intrinsics.fx, (v - intrinsics.cy) * z / intrinsics.fy, z],
        axis=1,
    )
