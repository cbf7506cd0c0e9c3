"""Training a library from meshes: the one place that sets the training-view options.

The command line (``skslice train``, ``demo``, ``evaluate-ocid``) trains every
library through :func:`train_library`, and :data:`TRAINING_DEFAULTS` holds the
viewpoint grid, mirroring and noise it uses unless told otherwise, so that a
retuned default reaches every command at once.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._noise import DepthNoise
from ._pipeline import slicing_pipeline

__all__ = ["TRAINING_DEFAULTS", "train_library", "training_config", "training_set"]

#: Options of the training views (:func:`skslice.datasets.make_training_views`)
#: used by :func:`train_library` when not given: 20 degree steps (162
#: viewpoints per mesh) with the four mirrorings, and ``occluded_copies``
#: copies of every view with part of it hidden by
#: :func:`skslice.datasets.occlude_views` (what makes occluded objects
#: recognisable: see the Notes of :class:`skslice.ObjectUnityLibrary`).
TRAINING_DEFAULTS: dict[str, Any] = {
    "occluded_copies": 1,
    "azimuth_step": 20.0,
    "elevation_step": 20.0,
    "mirror": True,
    "noise": None,
    "view_sets": "viewpoint",
    "distance": 1.0,
    "random_state": 0,
}


def training_config(**options) -> dict:
    """The full training configuration: :data:`TRAINING_DEFAULTS` updated by ``options``.

    Options set to None keep their default, except ``noise``, where None means
    no noise; ``view_sets="none"`` means no view sets (one view-independent
    set). Unknown names raise a ValueError.

    Examples
    --------
    >>> from skslice._train import training_config
    >>> training_config(azimuth_step=30)["azimuth_step"]
    30.0
    """
    unknown = sorted(set(options) - set(TRAINING_DEFAULTS))
    if unknown:
        raise ValueError(
            f"unknown training options {unknown}; known: {sorted(TRAINING_DEFAULTS)}"
        )
    cfg = dict(TRAINING_DEFAULTS)
    for key, value in options.items():
        if value is not None or key == "noise":
            cfg[key] = value
    for key in ("azimuth_step", "elevation_step", "distance"):
        cfg[key] = float(cfg[key])
        if not cfg[key] > 0:
            raise ValueError(f"{key} must be positive, got {cfg[key]}")
    cfg["mirror"] = bool(cfg["mirror"])
    cfg["occluded_copies"] = int(cfg["occluded_copies"])
    if cfg["occluded_copies"] < 0:
        raise ValueError(f"occluded_copies must be >= 0, got {cfg['occluded_copies']}")
    if cfg["view_sets"] == "none":
        cfg["view_sets"] = None
    if cfg["noise"] is True:
        cfg["noise"] = DepthNoise()
    elif cfg["noise"] is False:
        cfg["noise"] = None
    return cfg


def describe_config(cfg: Mapping) -> dict:
    """A JSON-friendly copy of a training configuration (noise as its repr)."""
    out = dict(cfg)
    if out.get("noise") is not None:
        out["noise"] = repr(out["noise"])
    return out


def training_set(
    meshes: Mapping, cfg: Mapping, *, n_jobs: int | None = None, progress: bool = False
) -> tuple[list, np.ndarray]:
    """The training views of a configuration (:func:`training_config`): ``(X, y)``.

    The rendered views (:func:`~skslice.datasets.make_training_views`) followed
    by ``cfg["occluded_copies"]`` occluded copies of each
    (:func:`~skslice.datasets.occlude_views`, seeds ``random_state + 1, + 2, ...``).

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> from skslice._train import training_config, training_set
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> cfg = training_config(azimuth_step=180, elevation_step=160, mirror=False)
    >>> X, y = training_set(meshes, cfg)
    >>> len(X), sum(c.occluded is True for c in X)
    (16, 8)
    """
    from .datasets import make_training_views, occlude_views

    X, y = make_training_views(
        meshes,
        azimuth_step=cfg["azimuth_step"],
        elevation_step=cfg["elevation_step"],
        distance=cfg["distance"],
        view_sets=cfg["view_sets"],
        mirror=cfg["mirror"],
        noise=cfg["noise"],
        random_state=cfg["random_state"],
        n_jobs=n_jobs,
        progress=progress,
    )
    labels = np.asarray(y)
    base_seed = 0 if cfg["random_state"] is None else int(cfg["random_state"])
    copies = [
        occlude_views(X, random_state=base_seed + 1 + copy)
        for copy in range(cfg["occluded_copies"])
    ]
    return list(X) + [c for part in copies for c in part], np.tile(labels, 1 + len(copies))


def train_library(
    meshes: Mapping,
    *,
    azimuth_step: float | None = None,
    elevation_step: float | None = None,
    mirror: bool | None = None,
    noise: DepthNoise | bool | None = None,
    view_sets: str | None = None,
    distance: float | None = None,
    random_state: Any = None,
    occluded_copies: int | None = None,
    n_jobs: int | None = None,
    progress: bool = True,
    **pipeline_params,
):
    """Render training views of ``meshes`` and fit :func:`~skslice.slicing_pipeline` on them.

    Parameters
    ----------
    meshes : dict of str to open3d TriangleMesh
        The objects (at least two), keyed by name (as
        :func:`~skslice.datasets.load_meshes` returns them).
    azimuth_step, elevation_step, mirror, noise, view_sets, distance, random_state
        Options of :func:`~skslice.datasets.make_training_views`; None (for
        ``noise``: not given) takes :data:`TRAINING_DEFAULTS`. ``noise=True``
        means ``DepthNoise()``; ``view_sets="none"`` no view sets.
    occluded_copies : int, default=None
        Occluded copies of every training view added
        (:func:`~skslice.datasets.occlude_views`); None takes the default, 1.
    n_jobs : int, default=None
        Processes for rendering and for every pipeline step.
    progress : bool, default=True
        tqdm progress bars on stderr.
    **pipeline_params
        Passed to :func:`~skslice.slicing_pipeline` (e.g. ``slice__thickness``).

    Returns
    -------
    pipeline : Pipeline
        Fitted; ``pipeline.training_config_`` holds the training options used.

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> from skslice._train import train_library
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> pipe = train_library(meshes, azimuth_step=120, elevation_step=80, mirror=False,
    ...                      view_sets="none", progress=False)
    >>> [str(c) for c in pipe.classes_]
    ['058_golf_ball', '077_rubiks_cube']
    """
    from tqdm.auto import tqdm

    if len(meshes) < 2:
        raise ValueError(
            f"a library needs at least two objects, got {len(meshes)}: {sorted(meshes)}"
        )
    given = {
        "azimuth_step": azimuth_step,
        "elevation_step": elevation_step,
        "mirror": mirror,
        "view_sets": view_sets,
        "distance": distance,
        "random_state": random_state,
        "occluded_copies": occluded_copies,
    }
    if noise is not None:
        given["noise"] = noise
    cfg = training_config(**given)
    pipe = slicing_pipeline(n_jobs=n_jobs, **pipeline_params)
    X, y = training_set(meshes, cfg, n_jobs=n_jobs, progress=progress)
    # the steps one by one (what Pipeline.fit does without memory), to show progress
    steps = tqdm(
        pipe.steps, desc=f"fitting ({len(X)} views)", unit="step", disable=not progress,
        file=sys.stderr,
    )
    Xt = X
    for name, step in steps:
        steps.set_postfix_str(name)
        if name == pipe.steps[-1][0]:
            try:
                step.fit(Xt, y)
            except ValueError as exc:
                if "cross-validation" not in str(exc):
                    raise
                raise ValueError(
                    f"too few training views of some object in some view set to fit the "
                    f"library ({exc}); use a finer viewpoint grid than "
                    f"{cfg['azimuth_step']:g} x {cfg['elevation_step']:g} degrees, "
                    "mirroring, or no view sets"
                ) from None
        else:
            Xt = step.fit_transform(Xt, y)
    pipe.training_config_ = cfg
    return pipe
