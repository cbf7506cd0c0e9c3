"""A seeded noise model of a structured-light depth sensor."""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._camera import Intrinsics
from ._random import as_generator

__all__ = ["DepthNoise"]


def valid_depth(depth: Any, mask: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Return a depth image as float64 with 0 where there is no reading, and its reading mask.

    A pixel has a reading when its depth is finite and positive and, with
    ``mask``, the mask is true there.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.ndim != 2:
        raise ValueError(f"depth must be a 2-D image, got shape {depth.shape}")
    valid = np.isfinite(depth) & (depth > 0)
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != depth.shape:
            raise ValueError(f"mask has shape {mask.shape}, depth {depth.shape}")
        valid &= mask
    return np.where(valid, depth, 0.0), valid


@dataclass(frozen=True)
class DepthNoise:
    """A seeded noise model of a structured-light depth sensor (Kinect / Xtion).

    Applied in this order: pixels at depth edges and at grazing angles are
    dropped (found on the clean image); then Gaussian noise with standard
    deviation ``sigma_coef * z**2`` is added to the depth; then the depth is
    quantised in disparity, ``d = focal_baseline / z`` rounded to multiples of
    ``disparity_step`` pixels (a depth step of about
    ``disparity_step * z**2 / focal_baseline``); finally it is rounded to
    ``depth_unit`` (OCID stores whole millimetres).

    The defaults follow Khoshelham & Elberink, "Accuracy and resolution of
    Kinect depth data for indoor mapping applications", Sensors 12(2), 2012:
    the random error grows with the square of the distance, to about 4 cm at
    5 m (``sigma_coef = 0.04 / 5**2 = 1.6e-3`` per metre, 1.6 mm at 1 m), and
    the disparity is measured in 1/8 pixel steps with a focal length of about
    580 px and a 7.5 cm baseline (here 570.3 px, OCID's focal length), which
    gives a depth resolution of about 7 cm at 5 m and 2.9 mm at 1 m. The noise
    is independent from pixel to pixel (real sensors' is spatially correlated).

    Parameters
    ----------
    sigma_coef : float, default=1.6e-3
        Standard deviation of the depth noise at 1 m, in metres; it scales with
        ``z**2``. 0 disables it.
    disparity_step : float, default=0.125
        Disparity quantisation step in pixels; 0 disables quantisation.
    focal_baseline : float, default=570.3 * 0.075
        Focal length (pixels) times projector-camera baseline (metres).
    depth_unit : float, default=0.001
        The depth is rounded to multiples of this (metres); 0 disables it.
    grazing_angle : float, default=None
        Drop pixels whose surface normal is more than this many degrees from
        the viewing ray (the sensor gets no pattern back there). None: keep.
    edge_dropout : float, default=0.0
        Probability of dropping a pixel at a depth edge: a pixel with a
        4-neighbour that has no reading or whose depth differs by more than
        ``edge_jump``.
    edge_jump : float, default=0.02
        Depth difference (metres) between neighbours that counts as an edge.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import DepthNoise
    >>> depth = np.full((4, 4), 1.0)
    >>> noisy, mask = DepthNoise()(depth, random_state=0)
    >>> bool(mask.all()), bool(np.abs(noisy - 1.0).max() < 0.02)
    (True, True)
    """

    sigma_coef: float = 1.6e-3
    disparity_step: float = 0.125
    focal_baseline: float = 570.3 * 0.075
    depth_unit: float = 0.001
    grazing_angle: float | None = None
    edge_dropout: float = 0.0
    edge_jump: float = 0.02

    def __post_init__(self) -> None:
        for name in ("sigma_coef", "disparity_step", "depth_unit", "edge_dropout"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not np.isfinite(v) or v < 0:
                raise ValueError(f"DepthNoise.{name} must be a number >= 0, got {v!r}")
        for name in ("focal_baseline", "edge_jump"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not np.isfinite(v) or v <= 0:
                raise ValueError(f"DepthNoise.{name} must be a positive number, got {v!r}")
        if self.edge_dropout > 1:
            raise ValueError(f"DepthNoise.edge_dropout is a probability, got {self.edge_dropout}")
        g = self.grazing_angle
        if g is not None and (not isinstance(g, numbers.Real) or not 0 < g <= 90):
            raise ValueError(f"DepthNoise.grazing_angle must be in (0, 90] degrees, got {g!r}")

    def sigma(self, z: Any) -> np.ndarray:
        """Return the standard deviation of the depth noise at some depths.

        Parameters
        ----------
        z : float or array-like
            Depths in metres.

        Returns
        -------
        sigma : ndarray of the shape of ``z``
            ``sigma_coef * z**2``, in metres.
        """
        return self.sigma_coef * np.asarray(z, dtype=np.float64) ** 2

    def quantization_step(self, z: Any) -> np.ndarray:
        """Return the approximate depth quantisation step at some depths.

        Parameters
        ----------
        z : float or array-like
            Depths in metres.

        Returns
        -------
        step : ndarray of the shape of ``z``
            ``disparity_step * z**2 / focal_baseline``, in metres: the depth change of one
            disparity step at that depth.
        """
        return self.disparity_step * np.asarray(z, dtype=np.float64) ** 2 / self.focal_baseline

    def _edges(self, depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Pixels of ``mask`` with a 4-neighbour inside the array that is missing or far."""
        edge = np.zeros_like(mask)
        jump = self.edge_jump
        for a, b in (
            ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
            ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
            ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
            ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ):
            edge[a] |= ~mask[b] | (np.abs(depth[a] - depth[b]) > jump)
        return edge & mask

    def _apply(
        self,
        depth: np.ndarray,
        mask: np.ndarray,
        cos_incidence: np.ndarray | None,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray]:
        depth = np.where(mask, depth, 0.0)
        keep = mask.copy()
        if self.edge_dropout > 0:
            edge = self._edges(depth, mask)
            keep &= ~(edge & (rng.random(mask.shape) < self.edge_dropout))
        if self.grazing_angle is not None and cos_incidence is not None:
            keep &= cos_incidence >= np.cos(np.radians(self.grazing_angle))
        z = depth[keep]
        if self.sigma_coef > 0:
            z = z + rng.standard_normal(z.shape) * self.sigma(z)
        z = np.maximum(z, 1e-6)
        if self.disparity_step > 0:
            d = self.focal_baseline / z
            d = np.maximum(np.round(d / self.disparity_step), 1.0) * self.disparity_step
            z = self.focal_baseline / d
        if self.depth_unit > 0:
            z = np.round(z / self.depth_unit) * self.depth_unit
        keep[keep] = z > 0
        out = np.zeros_like(depth)
        out[keep] = z[z > 0]
        return out, keep

    def __call__(
        self,
        depth: Any,
        mask: Any = None,
        *,
        normals: Any = None,
        intrinsics: Intrinsics | None = None,
        random_state: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply the noise to a depth image.

        Parameters
        ----------
        depth : array-like of shape (height, width)
            Depth along the optical axis in metres; 0 or non-finite: no reading.
        mask : array-like of shape (height, width) of bool, default=None
            The pixels with a reading; None: the pixels with a finite depth > 0.
        normals : array-like of shape (height, width, 3), default=None
            Camera-frame surface normals, needed for the grazing-angle test
            (without them no pixel is dropped for its angle).
        intrinsics : Intrinsics, default=None
            The camera, for the viewing rays of the grazing-angle test; None:
            OCID's focal length with the principal point at the image centre.
        random_state : int, numpy Generator or None
            The seed.

        Returns
        -------
        depth : ndarray of shape (height, width)
            The noisy depth, 0 where there is no reading.
        mask : ndarray of shape (height, width) of bool
            The pixels that still have a reading.
        """
        depth, valid = valid_depth(depth, mask)
        cos = None
        if normals is not None and self.grazing_angle is not None:
            n = np.asarray(normals, dtype=np.float64)
            if n.shape != depth.shape + (3,):
                raise ValueError(f"normals must have shape {depth.shape + (3,)}, got {n.shape}")
            h, w = depth.shape
            if intrinsics is None:
                intrinsics = Intrinsics(cx=(w - 1) / 2, cy=(h - 1) / 2, width=w, height=h)
            if (intrinsics.height, intrinsics.width) != (h, w):
                raise ValueError("intrinsics do not match the depth image size")
            rays = intrinsics.pixel_rays()
            rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
            norm = np.linalg.norm(n, axis=-1)
            cos = np.abs((n * rays).sum(-1)) / np.where(norm > 0, norm, 1.0)
        return self._apply(depth, valid, cos, as_generator(random_state))
