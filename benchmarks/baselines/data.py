"""The data of the comparison: skslice's training views and tests, as fixed-size point arrays.

Training views are made exactly as :func:`skslice.training.train_library` makes
them (:func:`skslice.training.training_set` of a
:class:`skslice.training.TrainingConfig`: ``make_training_views`` plus
``occluded_copies`` copies through ``occlude_views`` seeded
``random_state + 1 + copy``). A record's ``mirror`` (which skslice's
ViewNormalizer applies later) is applied here to the points: x negated for
mirror 1 and 3, y for 2 and 3, in the camera frame.

Each cloud becomes ``n_points`` points drawn uniformly (without replacement
when the cloud has enough, else with), centred on their mean and scaled into
the unit sphere, as PointNet, DGCNN and SimpleView normalise their inputs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from skslice import render_view, viewpoint_grid
from skslice.training import TrainingConfig, training_set

__all__ = ["held_out_views", "mirrored_points", "to_arrays", "training_views"]


def training_views(meshes: Mapping, **options) -> tuple[list, np.ndarray, TrainingConfig]:
    """Return the views of ``train_library(meshes, TrainingConfig(**options))``: (X, y, config)."""
    cfg = TrainingConfig(**options)
    X, y = training_set(meshes, cfg)
    return X, y, cfg


def held_out_views(
    meshes: Mapping,
    azimuth_step: float = 30.0,
    elevation_step: float = 30.0,
    offset=(10.0, 10.0),
    distance: float = 1.0,
) -> tuple[list, np.ndarray]:
    """Return views of every mesh from ``viewpoint_grid(azimuth_step, elevation_step, offset)``."""
    X, y = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(azimuth_step, elevation_step, offset=offset):
            X.append(render_view(mesh, az, el, distance, name=name))
            y.append(name)
    return X, np.asarray(y)


def mirrored_points(cloud) -> np.ndarray:
    """Return the cloud's points (n, 3) with its ``mirror`` augmentation applied (camera frame).

    ``cloud`` is an :class:`~skslice.ObjectCloud` or an (n, 3) array (no mirror).
    """
    p = np.asarray(getattr(cloud, "points", cloud), dtype=np.float64)
    m = int(getattr(cloud, "mirror", 0) or 0)
    if m:
        p = p.copy()
        if m in (1, 3):
            p[:, 0] = -p[:, 0]
        if m in (2, 3):
            p[:, 1] = -p[:, 1]
    return p


def to_arrays(clouds: Sequence, n_points: int, rng: np.random.Generator) -> np.ndarray:
    """(len(clouds), n_points, 3) float32: clouds sampled, centred, scaled into the unit sphere."""
    out = np.empty((len(clouds), n_points, 3), dtype=np.float32)
    for i, c in enumerate(clouds):
        p = mirrored_points(c)
        if len(p) == 0:
            raise ValueError(f"cloud {i} has no points")
        idx = rng.choice(len(p), n_points, replace=len(p) < n_points)
        q = p[idx]
        q = q - q.mean(axis=0)
        r = np.sqrt((q * q).sum(axis=1)).max()
        out[i] = q / r if r > 0 else q
    return out
