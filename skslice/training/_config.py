"""The training configuration: how the training views of a library are made."""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .._noise import DepthNoise
from .._sensor import SensorModel

__all__ = ["TrainingConfig"]

_VIEW_SETS = ("viewpoint", "geometric", None)

#: The kinds of training views (:attr:`TrainingConfig.views`).
VIEWS = ("grid", "table", "table+occluders", "grid+table", "grid+table+occluders")


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value > 0:
        raise ValueError(f"TrainingConfig.{name} must be a positive number, got {value!r}")
    return float(value)


def _hidden_range(value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not 0 <= lo <= hi < 1:
        raise ValueError(
            "TrainingConfig.occluded_hidden must be (low, high) with 0 <= low <= high < 1, "
            f"got {value!r}"
        )
    return lo, hi


@dataclass(frozen=True)
class TrainingConfig:
    """How :func:`train_library` makes the training views, and the pipeline it fits.

    The defaults are skslice's ("grid+table"): the exact 20 degree viewpoint
    grid of the paper's protocol (162 viewpoints per mesh) and, besides it,
    108 table-top views per mesh rendered through the bundled
    :class:`~skslice.SensorModel` (the sensor and the annotation fitted to
    real frames) and cut out by the real frames' extraction; every view with
    the four mirrorings and the authors' viewpoint rule for view sets, and one
    copy of every view with part of it hidden by
    :func:`skslice.datasets.occlude_views` (what makes occluded objects
    recognisable: see the Notes of :class:`skslice.ObjectUnityLibrary`).
    Against the grid alone it is better on synthetic cluttered scenes and on
    real frames, and trains in about 2.5 times as long (the table "Training
    views" of the documentation). ``views="grid"`` is the grid alone, exactly
    as the paper trains (the grid views are exact unless ``noise_fraction`` >
    0).

    Parameters
    ----------
    occluded_copies : int, default=1
        Occluded copies of every training view added, seeds
        ``random_state + 1, + 2, ...``.
    azimuth_step, elevation_step : float, default=20.0
        Steps of the viewpoint grid, degrees
        (:func:`skslice.datasets.make_training_views`).
    mirror : bool, default=True
        Each view four times, once per mirroring.
    noise : DepthNoise, SensorModel or None, default=SensorModel()
        Depth-sensor noise of the table views, and of the share
        ``noise_fraction`` of the grid views (a :class:`~skslice.SensorModel`:
        the sensor and the annotation fitted to real frames); None: exact depth.
    view_sets : {"viewpoint", "geometric"} or None, default="viewpoint"
        The view set of each training view; None: one view-independent set.
    distance : float, default=1.0
        Camera distance from each mesh, metres.
    random_state : int or None, default=0
        Seed of the noise and of the occluded copies.
    views : str, default="grid+table"
        How the training views are made: "grid", the viewpoint sphere of the
        paper's protocol (:func:`skslice.datasets.make_training_views` with the
        grid steps and ``distance`` above); "table", whole synthetic table-top
        frames cut out by the real frames' extraction
        (:func:`skslice.datasets.make_table_views`, ``n_views`` per mesh);
        "table+occluders", the same with a share ``occluders`` of them having
        another mesh in front; "grid+table" and "grid+table+occluders", the
        union of the grid's training set and the table's (:meth:`parts`): the
        grid views through ``noise`` for a share ``noise_fraction`` of their
        viewpoints (0: all exact), the table views all through ``noise``,
        ``n_views`` table views per mesh besides the grid's.
    n_views : int, default=None
        Table views per mesh; None: for "table" and "table+occluders" as many
        as the viewpoint grid of ``azimuth_step`` x ``elevation_step`` has
        viewpoints (162 at 20 degrees), for the unions two thirds of that
        (rounded down: 108 at 20 degrees, 48 at 30), so that a coarser grid
        gives fewer table views too.
    occluders : float, default=0.5
        Share of the table views with an occluder, for the views ending in
        "+occluders".
    focal_jitter : float, default=0.0
        Grid and table views: the focal length of each render scaled by
        ``exp(u * focal_jitter)``, ``u`` uniform in [-1, 1], and the view
        back-projected with the nominal one (robustness to an unknown focal
        length: the cloud stretched across the optical axis, not in depth).
    label_band : float, default=0.0
        Table views: object pixels less than this many metres above the table
        are labelled table, as real annotations stop short of it.
    noise_fraction : float, default=0.0
        Grid views (also those of "grid+table"): the share of the
        viewpoints of each mesh rendered through ``noise``, drawn from
        ``random_state``; the others are exact (each
        view is the one ``noise`` or no noise gives alone, so a mixed set
        keeps the exact views' accuracy and learns the noise's look). 0: the
        grid exact, the noise on the table views only; 1 for a grid all
        through ``noise`` (``views="grid", noise=DepthNoise(),
        noise_fraction=1``). Table views are all through ``noise``: with
        "table" and "table+occluders" only 0 and 1 are accepted (both mean
        that).
    occluded_hidden : tuple of float, default=(0.2, 0.6)
        Range of the fraction of points each occluded copy hides
        (``hidden`` of :func:`skslice.datasets.occlude_views`).
    pipeline_params : dict, default={}
        Parameters of :func:`skslice.slicing_pipeline` (e.g.
        ``{"slice__thickness": 0.05}``); empty: its defaults.

    Examples
    --------
    >>> from skslice.training import TrainingConfig
    >>> cfg = TrainingConfig(azimuth_step=30)
    >>> cfg.azimuth_step, cfg.elevation_step, cfg.mirror
    (30.0, 20.0, True)
    >>> cfg.replace(mirror=False).mirror
    False
    >>> cfg = TrainingConfig()
    >>> cfg.views, cfg.noise, cfg.noise_fraction, cfg.table_options()["n_views"]
    ('grid+table', SensorModel(), 0.0, 108)
    >>> cfg.to_dict()["noise"]
    'SensorModel()'
    >>> TrainingConfig(views="grid").to_dict()["views"]  # the grid alone, exact views
    'grid'
    >>> TrainingConfig(noise_fraction=0.5, occluded_hidden=[0.2, 0.8]).occluded_hidden
    (0.2, 0.8)
    >>> [p.views for p in TrainingConfig(views="grid+table", n_views=54).parts()]
    ['grid', 'table']
    """

    occluded_copies: int = 1
    azimuth_step: float = 20.0
    elevation_step: float = 20.0
    mirror: bool = True
    noise: DepthNoise | SensorModel | None = field(default_factory=SensorModel)
    view_sets: str | None = "viewpoint"
    distance: float = 1.0
    random_state: int | None = 0
    views: str = "grid+table"
    n_views: int | None = None
    occluders: float = 0.5
    focal_jitter: float = 0.0
    label_band: float = 0.0
    noise_fraction: float = 0.0
    occluded_hidden: tuple[float, float] = (0.2, 0.6)
    pipeline_params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in ("azimuth_step", "elevation_step", "distance"):
            put(name, _positive(name, getattr(self, name)))
        copies = self.occluded_copies
        if isinstance(copies, bool) or not isinstance(copies, numbers.Integral) or copies < 0:
            raise ValueError(
                f"TrainingConfig.occluded_copies must be an integer >= 0, got {copies!r}"
            )
        put("occluded_copies", int(copies))
        if not isinstance(self.mirror, (bool, numbers.Integral)):
            raise TypeError(f"TrainingConfig.mirror must be a bool, got {self.mirror!r}")
        put("mirror", bool(self.mirror))
        if self.noise is True:
            put("noise", DepthNoise())
        elif self.noise is False:
            put("noise", None)
        elif self.noise is not None and not isinstance(self.noise, (DepthNoise, SensorModel)):
            raise TypeError(
                "TrainingConfig.noise must be a DepthNoise, a SensorModel or None, got "
                f"{self.noise!r}"
            )
        if self.view_sets == "none":
            put("view_sets", None)
        if self.view_sets not in _VIEW_SETS:
            raise ValueError(
                "TrainingConfig.view_sets must be 'viewpoint', 'geometric' or None, got "
                f"{self.view_sets!r}"
            )
        seed = self.random_state
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0
        ):
            raise ValueError(
                f"TrainingConfig.random_state must be an integer >= 0 or None, got {seed!r}"
            )
        put("random_state", None if seed is None else int(seed))
        if self.views not in VIEWS:
            raise ValueError(
                f"TrainingConfig.views must be one of {list(VIEWS)}, got {self.views!r}"
            )
        if self.views != "grid" and self.view_sets not in ("viewpoint", None):
            raise ValueError(
                f"TrainingConfig.view_sets={self.view_sets!r} is not available for table views "
                "(only 'viewpoint' or None)"
            )
        n = self.n_views
        if n is not None:
            if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
                raise ValueError(
                    f"TrainingConfig.n_views must be a positive integer or None, got {n!r}"
                )
            put("n_views", int(n))
        limits = (("occluders", 1.0), ("focal_jitter", 0.5), ("label_band", 0.2))
        for name, hi in limits + (("noise_fraction", 1.0),):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not 0 <= v <= hi:
                raise ValueError(
                    f"TrainingConfig.{name} must be a number in [0, {hi:g}], got {v!r}"
                )
            put(name, float(v))
        if 0 < self.noise_fraction < 1 and not self.views.startswith("grid"):
            raise ValueError(
                "TrainingConfig.noise_fraction between 0 and 1 is only available with grid "
                f"views (table views are all through the noise), got views={self.views!r}"
            )
        self._check_grid_noise()
        put("occluded_hidden", _hidden_range(self.occluded_hidden))
        if not isinstance(self.pipeline_params, Mapping):
            raise TypeError(
                "TrainingConfig.pipeline_params must be a dict of slicing_pipeline "
                f"parameters, got {self.pipeline_params!r}"
            )
        put("pipeline_params", dict(self.pipeline_params))

    def __hash__(self) -> int:
        return hash(repr(self))

    def replace(self, **changes: Any) -> TrainingConfig:
        """Return a copy with some fields changed (checked like the constructor's).

        Parameters
        ----------
        **changes
            New values of fields, by name (``azimuth_step=30``, ``views="table"``, ...).

        Returns
        -------
        config : TrainingConfig
            A new configuration; this one is unchanged (it is frozen).
        """
        return dataclasses.replace(self, **changes)

    def _check_grid_noise(self) -> None:
        """Refuse a noise that no view would go through: grid views with ``noise_fraction=0``.

        The default :class:`~skslice.SensorModel` is let through, as ``views="grid"`` alone
        (the paper's exact grid) carries it from the defaults.
        """
        if self.views != "grid" or self.noise_fraction > 0 or self.noise is None:
            return
        if isinstance(self.noise, SensorModel) and self.noise == SensorModel():
            return
        raise ValueError(
            f"TrainingConfig(views='grid', noise={type(self.noise).__name__}(...)) with "
            "noise_fraction=0 renders "
            "every grid view exact, so the noise would not be used: pass noise_fraction=1 (every "
            "view through the noise) or a share in between, or noise=None"
        )

    def parts(self) -> tuple[TrainingConfig, ...]:
        """Return the configurations of one kind of views whose training sets make this one's.

        Returns
        -------
        parts : tuple of TrainingConfig
            ``(self,)`` for "grid", "table" and "table+occluders"; for "grid+table" (and
            "grid+table+occluders") the grid's configuration (``views="grid"``, and
            ``noise=None`` when ``noise_fraction`` is 0: its views are exact) and the
            table's (``views="table"`` or "table+occluders", ``noise_fraction=1``,
            ``n_views`` the union's table views per mesh), every other field unchanged:
            :func:`~skslice.training.training_set` of the union is the grid's training set
            followed by the table's.
        """
        if not self.views.startswith("grid+"):
            return (self,)
        table = self.views.removeprefix("grid+")
        n_views = self.table_options()["n_views"]
        # with noise_fraction 0 no grid view goes through the noise: the grid part has none
        grid_noise = self.noise if self.noise_fraction > 0 else None
        return self.replace(views="grid", noise=grid_noise), self.replace(
            views=table, noise_fraction=1.0, n_views=n_views
        )

    def view_options(self) -> dict[str, Any]:
        """Return the options of :func:`skslice.datasets.make_training_views` this sets.

        Returns
        -------
        options : dict
            Keyword arguments of :func:`~skslice.datasets.make_training_views`:
            ``azimuth_step``, ``elevation_step``, ``distance``, ``view_sets``, ``mirror``,
            ``noise``, ``noise_fraction``, ``focal_jitter`` and ``random_state``.
        """
        return {
            "azimuth_step": self.azimuth_step,
            "elevation_step": self.elevation_step,
            "distance": self.distance,
            "view_sets": self.view_sets,
            "mirror": self.mirror,
            "noise": self.noise,
            "noise_fraction": self.noise_fraction,
            "focal_jitter": self.focal_jitter,
            "random_state": self.random_state,
        }

    def table_options(self) -> dict[str, Any]:
        """Return the options of :func:`skslice.datasets.make_table_views` this sets.

        Returns
        -------
        options : dict
            Keyword arguments of :func:`~skslice.datasets.make_table_views`: ``n_views``
            (``n_views``; when None the number of viewpoints of the grid, two thirds of
            it for a union with the grid),
            ``occluders`` (0 unless ``views="table+occluders"``), ``focal_jitter``,
            ``label_band``, ``noise``, ``mirror``, ``view_sets`` and ``random_state``.
        """
        from .._render import viewpoint_grid

        n_views = self.n_views
        if n_views is None:
            n_views = len(viewpoint_grid(self.azimuth_step, self.elevation_step))
            if self.views.startswith("grid+"):
                n_views = max(1, 2 * n_views // 3)
        return {
            "n_views": n_views,
            "occluders": self.occluders if self.views.endswith("+occluders") else 0.0,
            "focal_jitter": self.focal_jitter,
            "label_band": self.label_band,
            "noise": self.noise,
            "mirror": self.mirror,
            "view_sets": self.view_sets,
            "random_state": self.random_state,
        }

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-friendly form: the noise model and pipeline values as their repr.

        ``pipeline_params`` is left out when empty, so that the training
        options of a default configuration read as they always did.

        Returns
        -------
        config : dict
            Every field by name, with ``noise`` as its repr (when set), ``occluded_hidden``
            as a list and the values of ``pipeline_params`` as their reprs: what a library
            file's metadata records.
        """
        out: dict[str, Any] = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name != "pipeline_params"
        }
        if self.noise is not None:
            out["noise"] = repr(self.noise)
        out["occluded_hidden"] = list(self.occluded_hidden)
        if self.pipeline_params:
            out["pipeline_params"] = {k: repr(v) for k, v in self.pipeline_params.items()}
        return out
