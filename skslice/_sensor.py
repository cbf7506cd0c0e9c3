"""What the sensor and the annotation do to a rendered frame, fitted to annotated real frames."""

from __future__ import annotations

import numbers
import warnings
from collections.abc import Iterable
from typing import Any

import numpy as np
from scipy import ndimage
from sklearn.base import BaseEstimator, _fit_context
from sklearn.utils._param_validation import Interval

from ._camera import Intrinsics
from ._noise import valid_depth
from ._random import as_generator

__all__ = ["SensorModel"]

#: The fitted parameters, in the order of ``SensorModel.params_``.
FITTED = (
    "table_band",
    "table_band_spread",
    "incidence_angle",
    "incidence_width",
    "dropout",
    "erosion",
    "top_erosion",
    "far_erosion",
    "sigma_coef",
)

#: Contour pixels lower than this (metres) above the table form the silhouette's base: the
#: table band acts there, not the erosion (the object meets the table without a depth edge).
BASE = 0.005

#: Smallest image gradient of the height above the table (metres per pixel) that gives an
#: instance a "top" direction for ``top_erosion`` (a flat top face seen from straight above
#: has none).
MIN_UP_GRADIENT = 1e-4

#: ``top_erosion`` of the fit (:meth:`SensorModel.fit`) on the development frames (0.043,
#: rounded), the value of :meth:`SensorModel.dev_fit` (the other fitted values are the bundled
#: defaults).
DEV_TOP_EROSION = 0.04

#: Depth step (metres) to the background at which ``far_erosion`` reaches 1 - 1/e of its
#: value: on the development frames the silhouette's loss beyond the drop-out grows with the
#: step and levels off above a few centimetres.
FAR_STEP = 0.02


class SensorModel(BaseEstimator):
    """The sensor and the annotation of real frames, applied to rendered ones.

    A render keeps every surface the camera could see; a real frame of a
    structured-light sensor (Kinect / Xtion) annotated as OCID's are does
    not. Applied to a clean rendered frame (depth and instance labels), the
    model does, to the pixels of each object instance, in this order:

    1. **drop-out by incidence**: a pixel whose surface normal is ``theta``
       degrees from the viewing ray loses its reading with probability
       ``dropout + (1 - dropout) / (1 + exp(-(theta - incidence_angle) /
       incidence_width))`` (grazing surfaces return no pattern);
    2. **depth noise**: Gaussian with standard deviation ``sigma_coef * z**2``,
       disparity quantisation and rounding to ``depth_unit``
       (:class:`DepthNoise`);
    3. **erosion of the silhouette**: the outermost ``erosion`` pixels of each
       instance's mask (a fractional part: the next ring with that
       probability) are labelled as the nearest pixel outside it (the table
       where that pixel has no label); the depth stays. When the table plane
       is known the rings are counted from the sides and the top of the
       silhouette only, not from its base (contour pixels less than 5 mm above
       the table), where the object meets the table without a depth edge and
       the table band acts instead;
       **top erosion**: from the top of the silhouette (its far rim, seen
       from above the table: contour pixels whose outward direction in the
       image lies within 45° of the direction in which the object's height
       above the table grows, a plane fitted to the height over the
       instance's pixels; none without a table plane or when the height does
       not change across the image), ``erosion + top_erosion`` pixels are
       eroded, in the same way;
       **far erosion**: from the far rim of the silhouette (contour pixels
       above the base whose outward direction lies within 45° of the image
       direction in which the depth grows, a plane fitted to the depth over
       the instance's pixels), ``erosion + far_erosion * (1 - exp(-step /
       0.02 m))`` pixels are eroded, where ``step`` is how much farther the
       nearest pixel outside the silhouette lies (unbounded where it has no
       reading, or in a single view where nothing outside is known): a
       structured-light sensor and an annotation by depth differences lose
       the rim where the object stands in front of a distant background,
       not where it meets a surface at its own depth;
    4. **table band**: pixels within ``b`` metres of the table plane are
       labelled as the table (annotations made by depth differences to the
       empty table do not reach it); ``b`` is drawn per instance from a normal
       distribution of mean ``table_band`` and standard deviation
       ``table_band_spread``, clipped at 0.

    The defaults are the fit (:meth:`fit`) on the development frames: two
    real OCID sequences, 32 annotated instances with a mesh (the table in
    the documentation, "Sensor model"). Without ``fit`` the model applies its
    parameters; after ``fit`` it applies the fitted values ``params_``.

    Parameters
    ----------
    table_band : float, default=0.0041
        Mean height above the table (metres) below which object pixels are
        labelled as the table. 0 disables the band.
    table_band_spread : float, default=0.0
        Its standard deviation from instance to instance, metres (the fit
        sets 0, see :meth:`fit_matches`).
    incidence_angle : float or None, default=90.0
        Incidence angle (degrees) at which half the pixels lose their reading;
        None disables the drop-out by incidence.
    incidence_width : float, default=6.3
        Width (degrees) of the logistic drop-out curve around ``incidence_angle``.
    dropout : float, default=0.02
        Probability of losing a reading at any incidence.
    erosion : float, default=0.8
        Pixels eroded from each instance's silhouette (may be fractional).
    top_erosion : float, default=0.0
        Pixels eroded from the top of each instance's silhouette (its far
        rim) beyond ``erosion`` (may be fractional; 0: the top is eroded as
        the rest). The bundled default 0 is the model without this term;
        :meth:`dev_fit` gives the value fitted on the development frames.
    far_erosion : float, default=0.0
        Pixels eroded from the far rim of each instance's silhouette beyond
        ``erosion``, at a depth step to the background much larger than 2 cm
        (less at smaller steps; may be fractional). The bundled default 0 is
        the model without this term.
    sigma_coef : float, default=1.6e-3
        Standard deviation of the depth noise at 1 m (metres); grows with z².
    disparity_step : float, default=0.125
        Disparity quantisation step in pixels (0: none).
    focal_baseline : float, default=570.3 * 0.075
        Focal length (pixels) times baseline (metres) of the disparity.
    depth_unit : float, default=0.001
        Depth rounding (metres; 0: none).

    Attributes
    ----------
    params_ : dict
        The fitted values of ``table_band``, ``incidence_angle``,
        ``incidence_width``, ``dropout``, ``erosion``, ``top_erosion``,
        ``far_erosion`` and ``sigma_coef``.
    statistics_ : dict
        The measurements behind them: missing fraction by height and by
        incidence angle, per silhouette ring, depth residuals.
    n_instances_ : int
        Registered instances the fit used.

    See Also
    --------
    skslice.scene.match_mesh : The registration the fit relies on.
    DepthNoise : The depth noise alone.

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import Intrinsics, SensorModel
    >>> from skslice.scene import TablePlane
    >>> K = Intrinsics(fx=100.0, fy=100.0, cx=19.5, cy=19.5, width=40, height=40)
    >>> depth = np.full((40, 40), 1.0)
    >>> labels = np.full((40, 40), 2)
    >>> labels[10:30, 10:30], depth[10:30, 10:30] = 3, 0.9    # a box 10 cm above the floor
    >>> normals = np.zeros((40, 40, 3)); normals[..., 2] = -1.0
    >>> plane = TablePlane(np.array([0.0, 0.0, -1.0]), 1.0, 0, 1.0, 0.0, 0.0)
    >>> model = SensorModel(erosion=2, dropout=0.0)
    >>> d, lab = model.apply_frame(depth, labels, normals=normals, plane=plane, intrinsics=K,
    ...                            random_state=0)
    >>> int((lab == 3).sum())  # 20 x 20 pixels less two rings
    256
    """

    _parameter_constraints: dict = {
        "table_band": [Interval(numbers.Real, 0, None, closed="left")],
        "table_band_spread": [Interval(numbers.Real, 0, None, closed="left")],
        "incidence_angle": [Interval(numbers.Real, 0, 90, closed="right"), None],
        "incidence_width": [Interval(numbers.Real, 0, None, closed="neither")],
        "dropout": [Interval(numbers.Real, 0, 1, closed="left")],
        "erosion": [Interval(numbers.Real, 0, None, closed="left")],
        "top_erosion": [Interval(numbers.Real, 0, None, closed="left")],
        "far_erosion": [Interval(numbers.Real, 0, None, closed="left")],
        "sigma_coef": [Interval(numbers.Real, 0, None, closed="left")],
        "disparity_step": [Interval(numbers.Real, 0, None, closed="left")],
        "focal_baseline": [Interval(numbers.Real, 0, None, closed="neither")],
        "depth_unit": [Interval(numbers.Real, 0, None, closed="left")],
    }

    def __init__(
        self,
        table_band: float = 0.0041,
        table_band_spread: float = 0.0,
        incidence_angle: float | None = 90.0,
        incidence_width: float = 6.3,
        dropout: float = 0.02,
        erosion: float = 0.8,
        top_erosion: float = 0.0,
        far_erosion: float = 0.0,
        sigma_coef: float = 1.6e-3,
        disparity_step: float = 0.125,
        focal_baseline: float = 570.3 * 0.075,
        depth_unit: float = 0.001,
    ):
        self.table_band = table_band
        self.table_band_spread = table_band_spread
        self.incidence_angle = incidence_angle
        self.incidence_width = incidence_width
        self.dropout = dropout
        self.erosion = erosion
        self.top_erosion = top_erosion
        self.far_erosion = far_erosion
        self.sigma_coef = sigma_coef
        self.disparity_step = disparity_step
        self.focal_baseline = focal_baseline
        self.depth_unit = depth_unit

    @classmethod
    def dev_fit(cls, **params: Any) -> SensorModel:
        """Return the model with every parameter as fitted on the development frames.

        The bundled defaults are that fit made before ``top_erosion`` was
        added; this model adds its fitted value (0.04 pixels; the other
        fitted values are unchanged), the model to compare with the bundled
        default before it replaces it.

        Parameters
        ----------
        **params
            Parameters to set otherwise.

        Returns
        -------
        model : SensorModel
            Unfitted, with ``top_erosion`` set to the development fit.

        Examples
        --------
        >>> from skslice import SensorModel
        >>> SensorModel.dev_fit().top_erosion
        0.04
        >>> SensorModel.dev_fit() == SensorModel()
        False
        """
        return cls(**{"top_erosion": DEV_TOP_EROSION, **params})

    def __eq__(self, other: object) -> bool:
        """Return whether ``other`` is a model of the same class that applies the same values.

        Two models are equal when their parameters (:meth:`get_params`) are, and
        their fitted values ``params_`` (if any) too: what :meth:`apply_frame`
        does to a frame. The statistics behind a fit do not count.
        """
        if type(other) is not type(self):
            return NotImplemented
        return self.get_params(deep=False) == other.get_params(deep=False) and getattr(
            self, "params_", None
        ) == getattr(other, "params_", None)

    def __hash__(self) -> int:
        # one value per class: equal models hash alike, and a hash never changes with
        # set_params or fit (the model is mutable, as every scikit-learn estimator)
        return hash(type(self).__qualname__)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        return tags

    # -- the values applied --------------------------------------------------------------------
    def values(self) -> dict:
        """Return the values the model applies: ``params_`` once fitted, else the parameters.

        Returns
        -------
        values : dict
            Every parameter by name (``table_band``, ..., ``depth_unit``), the fitted ones
            (``params_``) replacing the constructor's once the model is fitted.

        Examples
        --------
        >>> from skslice import SensorModel
        >>> SensorModel(erosion=2.0).values()["erosion"]
        2.0
        """
        self._validate_params()
        out = {k: getattr(self, k) for k in self._parameter_constraints}
        out.update(getattr(self, "params_", {}))
        return out

    def drop_probability(self, angle: Any) -> np.ndarray:
        """Return the probability that a pixel loses its reading at an incidence angle.

        Parameters
        ----------
        angle : float or array-like
            Angles between the viewing ray and the surface normal, degrees (0: seen head-on).

        Returns
        -------
        probability : ndarray of the shape of ``angle``
            ``dropout + (1 - dropout) / (1 + exp(-(angle - incidence_angle) /
            incidence_width))``, in [dropout, 1]; ``dropout`` at every angle when
            ``incidence_angle`` is None.

        Examples
        --------
        >>> from skslice import SensorModel
        >>> float(SensorModel(incidence_angle=70.0, dropout=0.0).drop_probability(70.0))
        0.5
        """
        v = self.values()
        theta = np.asarray(angle, dtype=np.float64)
        if v["incidence_angle"] is None:
            return np.full(theta.shape, float(v["dropout"]))
        x = np.clip((theta - v["incidence_angle"]) / v["incidence_width"], -50, 50)
        return v["dropout"] + (1 - v["dropout"]) / (1 + np.exp(-x))

    # -- application ---------------------------------------------------------------------------
    def apply_frame(
        self,
        depth: Any,
        labels: Any,
        *,
        normals: Any = None,
        plane: Any = None,
        intrinsics: Intrinsics | None = None,
        instances: Iterable[int] | None = None,
        ignore: Iterable[int] = (0, 1, 2),
        table_label: int = 2,
        random_state: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply the model to the object pixels of a clean rendered frame.

        Parameters
        ----------
        depth : array-like of shape (height, width)
            Depth along the optical axis, metres; 0 = no reading.
        labels : array-like of shape (height, width) of int
            Instance labels.
        normals : array-like of shape (height, width, 3), default=None
            Camera-frame surface normals, for the drop-out by incidence (None:
            no such drop-out).
        plane : TablePlane, default=None
            The table plane in the camera frame (anything with a
            ``distance(points)`` method), for the table band (None: no band).
        intrinsics : Intrinsics, default=None
            The camera; None: OCID's focal length, principal point at the centre.
        instances : iterable of int, default=None
            The labels the model acts on; None: every label not in ``ignore``.
            Other pixels are returned unchanged.
        ignore : iterable of int, default=(0, 1, 2)
            Labels that are not objects.
        table_label : int, default=2
            The label given to pixels of the table band, and to eroded pixels
            whose nearest outside pixel has no label.
        random_state : int, numpy Generator or None
            The seed: the same seed and input give the same output.

        Returns
        -------
        depth : ndarray of shape (height, width)
            Metres, 0 where the reading was lost.
        labels : ndarray of shape (height, width) of int64
            0 where the reading was lost.
        """
        z, lab, K = _check(depth, labels, intrinsics)
        rng = as_generator(random_state)
        ids = (
            sorted({int(i) for i in np.unique(lab)} - {int(i) for i in ignore})
            if instances is None
            else [int(i) for i in instances]
        )
        rays = K.pixel_rays()
        cos = None if normals is None else _cos_incidence(normals, rays)
        height = None
        if plane is not None:
            height = plane.distance(rays * z[..., None])
        z_out, lab_out = z.copy(), lab.copy()
        for i in ids:
            silhouette = lab == i
            mask = silhouette & (z > 0)
            if not mask.any():
                continue
            zn, dropped, eroded, band = self._effects(z, mask, cos, height, rng, background=z)
            z_out[mask] = zn[mask]
            z_out[dropped] = 0.0
            lab_out[dropped] = 0
            if eroded.any():  # labelled as the nearest pixel outside the silhouette
                _, (ir, ic) = ndimage.distance_transform_cdt(
                    silhouette, metric="taxicab", return_indices=True
                )
                outside = lab[ir[eroded], ic[eroded]]
                lab_out[eroded] = np.where(outside == 0, table_label, outside)
            lab_out[band] = table_label
        return z_out, lab_out

    def _effects(self, z, mask, cos, height, rng, background=None):
        """Return the model's effects on one instance's pixels ``mask`` of a clean depth image.

        ``background``: the clean depth of the pixels outside ``mask`` (0: no
        reading), for the far erosion's depth steps; None: nothing known outside.
        Returns the noisy depth and the masks of the pixels that lose their
        reading, that are eroded off the silhouette and that fall in the table
        band (disjoint, all within ``mask``).
        """
        v = self.values()
        if cos is not None:
            p = self.drop_probability(np.degrees(np.arccos(np.clip(cos, 0.0, 1.0))))
        else:
            p = np.full(z.shape, float(v["dropout"]))
        dropped = mask & (rng.random(z.shape) < p)
        kept = mask & ~dropped
        zn = np.where(mask, z, 0.0)
        if kept.any():
            from ._noise import DepthNoise

            noise = DepthNoise(
                sigma_coef=v["sigma_coef"],
                disparity_step=v["disparity_step"],
                focal_baseline=v["focal_baseline"],
                depth_unit=v["depth_unit"],
            )
            zk, ok = noise(np.where(kept, z, 0.0), kept, random_state=rng)
            zn = np.where(kept, zk, zn)
            dropped |= kept & ~ok
        kept = mask & ~dropped
        eroded = np.zeros_like(mask)
        if v["erosion"] > 0:  # holes left by the drop-out are not edges of the silhouette
            base = None if height is None else height < BASE
            eroded = _ring_mask(mask, float(v["erosion"]), rng, base) & kept
        if v["top_erosion"] > 0 and height is not None:
            top = _top_rim(mask, height) & (height >= BASE)
            if top.any():
                depth_top = float(v["erosion"] + v["top_erosion"])
                eroded |= _ring_mask(mask, depth_top, rng, ~top) & kept
        if v["far_erosion"] > 0:
            nearest = _nearest_outside(mask)
            far = _far_rim(mask, z, height, nearest)
            if far.any():
                weight = _step_weight(mask, z, background, nearest)
                depth_far = v["erosion"] + v["far_erosion"] * weight
                eroded |= _variable_rings(mask, far, depth_far, rng) & kept
        band = np.zeros_like(mask)
        if height is not None and v["table_band"] > 0:
            # eroded pixels in the band are table too, not the neighbour they would go to
            b = max(v["table_band"] + v["table_band_spread"] * rng.standard_normal(), 0.0)
            band = kept & (height < b)
        eroded &= ~band
        return zn, dropped, eroded, band

    def apply_view(
        self,
        depth: np.ndarray,
        mask: np.ndarray,
        cos_incidence: Any,
        height: Any,
        random_state: Any = None,
        background: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the model on one object's rendered pixels, given incidence and height per pixel.

        The primitive behind :meth:`__call__` for renderers that know the
        geometry of each pixel (e.g. :func:`skslice.render_view`).

        Parameters
        ----------
        depth : ndarray of shape (height, width)
            Clean depth, metres.
        mask : ndarray of shape (height, width) of bool
            The object's pixels.
        cos_incidence : ndarray of shape (height, width) or None
            Cosine of the angle between viewing ray and surface normal (None:
            no drop-out by incidence, only ``dropout``).
        height : ndarray of shape (height, width) or None
            Height of each pixel's surface above the table (None: no band).
        random_state : int, numpy Generator or None, default=None
            The seed: the same seed and input give the same output.
        background : ndarray of shape (height, width), default=None
            Depth of what lies behind the object outside ``mask`` (metres; 0:
            no reading), for the depth steps of ``far_erosion``; None: nothing
            is known outside (every step counts as unbounded).

        Returns
        -------
        depth : ndarray
            Noisy depth, 0 outside the returned mask.
        mask : ndarray of bool
            The pixels that remain the object's.
        """
        z = np.asarray(depth, dtype=np.float64)
        mask = np.asarray(mask, dtype=bool) & (z > 0)
        zn, dropped, eroded, band = self._effects(
            z, mask, cos_incidence, height, as_generator(random_state), background=background
        )
        keep = mask & ~dropped & ~eroded & ~band
        return np.where(keep, zn, 0.0), keep

    def __call__(
        self,
        depth: Any,
        mask: Any = None,
        *,
        normals: Any = None,
        plane: Any = None,
        intrinsics: Intrinsics | None = None,
        random_state: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply the model to a rendered view of one object.

        As :meth:`apply_frame` with one instance, the pixels of ``mask``;
        pixels eroded or in the table band leave the mask (a view holds only
        the object).

        Parameters
        ----------
        depth : array-like of shape (height, width)
            Metres; 0 or non-finite = no reading.
        mask : array-like of shape (height, width) of bool, default=None
            The object's pixels; None: those with a finite depth > 0.
        normals, plane, intrinsics, random_state
            As for :meth:`apply_frame`.

        Returns
        -------
        depth : ndarray of shape (height, width)
            0 outside the returned mask.
        mask : ndarray of shape (height, width) of bool

        Examples
        --------
        >>> import numpy as np
        >>> from skslice import SensorModel
        >>> depth = np.zeros((30, 30)); depth[5:25, 5:25] = 1.0
        >>> d, mask = SensorModel(erosion=1.0, dropout=0.0)(depth, random_state=0)
        >>> int(mask.sum())  # 20 x 20 less one ring
        324
        """
        z, valid = valid_depth(depth, mask)
        _, _, K = _check(z, np.zeros(z.shape, dtype=np.int64), intrinsics)
        rays = K.pixel_rays()
        cos = None if normals is None else _cos_incidence(normals, rays)
        height = background = None
        if plane is not None:
            height = plane.distance(rays * z[..., None])
            background = _plane_depth(plane, rays)
        return self.apply_view(z, valid, cos, height, random_state, background=background)

    # -- fitting -------------------------------------------------------------------------------
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(
        self,
        frames: Iterable,
        meshes: dict,
        intrinsics: Intrinsics | None = None,
        max_cost: float = 0.005,
        **match_params: Any,
    ) -> SensorModel:
        """Estimate the parameters from annotated real frames and the meshes of their objects.

        Every annotated instance whose object has a mesh is registered to its
        mesh (:func:`skslice.scene.match_mesh`) and rendered by the frame's
        camera; the fit compares, pixel by pixel, the render with the real
        labels (see :meth:`fit_matches`).

        Parameters
        ----------
        frames : iterable of OCIDFrame
            Annotated frames (anything with ``depth``, ``labels``, ``objects``
            (label id -> object name) and ``ignore``).
        meshes : dict of str to open3d.geometry.TriangleMesh
            Meshes by object name; instances of other objects are left out.
        intrinsics : Intrinsics, default=None
            The camera; None: OCID's.
        max_cost : float, default=0.005
            Registrations whose cost (:attr:`MeshMatch.cost`) exceeds this
            (metres) are left out.
        **match_params
            Passed to :func:`~skslice.scene.match_mesh`.

        Returns
        -------
        self : SensorModel
            The fitted model (``params_``, ``statistics_``, ``n_instances_`` set).
        """
        from .scene import fit_table_plane, match_mesh

        if not isinstance(meshes, dict):
            raise TypeError(f"meshes must be a dict of name -> mesh, got {type(meshes).__name__}")
        matches = []
        for frame in frames:
            for attr in ("depth", "labels", "objects"):
                if not hasattr(frame, attr):
                    raise TypeError(
                        f"frames must be annotated frames (OCIDFrame) with depth, labels and "
                        f"objects; got {type(frame).__name__} without {attr!r}"
                    )
            wanted = {i: n for i, n in frame.objects.items() if n in meshes}
            if not wanted:
                continue
            plane = fit_table_plane(frame.depth, frame.labels, intrinsics)
            for iid, name in sorted(wanted.items()):
                if not (np.asarray(frame.labels) == iid).any():
                    continue
                matches.append(
                    match_mesh(
                        frame.depth,
                        frame.labels,
                        iid,
                        meshes[name],
                        intrinsics,
                        plane=plane,
                        name=name,
                        ignore=tuple(getattr(frame, "ignore", (0, 1, 2))),
                        **match_params,
                    )
                )
        return self._fit_matches(matches, max_cost)

    def fit_matches(self, matches: list, max_cost: float = 0.005) -> SensorModel:
        """Estimate the parameters from registered instances (:class:`~skslice.scene.MeshMatch`).

        The render's pixels seen by no closer real object are compared with the
        instance's real labelled pixels with depth ("missing": rendered, not in
        the real mask). From the interior (more than 3 pixels inside the
        rendered silhouette): a provisional table band, the height threshold
        that best separates missing from present pixels below 4 cm (fewest
        misclassified pixels); above it plus 5 mm, the drop-out curve is the
        maximum-likelihood logistic in the incidence angle (with a floor,
        ``dropout``). The erosion is the sum over the four outermost rings of
        the silhouette (counted from its sides and top) of the missing share
        beyond what the drop-out curve predicts, less the share of real pixels
        in the four rings just outside it (misregistration moves pixels both
        ways). ``top_erosion`` is the same measure for the rings counted
        from the top of the silhouette (the pixels nearer to its top than to
        its other sides), less that of the other sides, less the difference of
        the real shares of the rings just outside. ``sigma_coef`` comes from
        the robust spread (1.4826 MAD) of real minus rendered depth on the
        interior, after removing a plane per instance (registration error)
        and the variance of the quantisation, divided by the mean ``z**2``.

        The table band is then fitted through the path the real clouds take,
        as what is missing relative to the render there: per instance whose
        render reaches down to its support, the band that gives the render,
        through the model with the parameters above and through
        :func:`~skslice.scene.extract_objects`, the real cloud's lowest point
        (the height under which 1 % of its points lie; found by bisection
        between 0 and 4 cm); ``table_band`` is the median over instances. The
        per-instance bands scatter (``statistics_["height"]["scatter"]``), but
        ``table_band_spread`` is set to 0: a band drawn at random per instance
        does not give an instance its own, and as the band acts one-sided
        (clipped at 0) a spread lifts the modelled lowest points above the
        real ones. The band goes through the fitted far erosion when this model
        applies one (``far_erosion > 0``), not otherwise (the bundled band).

        ``far_erosion`` is, per bin of the far rim's depth-step weight
        ``1 - exp(-step / 2 cm)`` (the step to the real depth just outside the
        render), the rings lost beyond the drop-out on the far rim's four inner
        rings less the real share of the four rings just outside; the
        least-squares slope in the weight through ``erosion``.

        Parameters
        ----------
        matches : list of MeshMatch
            Registered instances (:func:`~skslice.scene.match_mesh`) with their renders
            and real frames.
        max_cost : float, default=0.005
            Matches of a larger cost are left out.

        Returns
        -------
        self : SensorModel
            The fitted model (``params_``, ``statistics_``, ``n_instances_`` set).
        """
        self._validate_params()
        return self._fit_matches(matches, max_cost)

    def _fit_matches(self, matches: list, max_cost: float) -> SensorModel:
        from ._sensor_fit import estimate_parameters

        used = [m for m in matches if np.isfinite(m.cost) and m.cost <= max_cost]
        if not used:
            raise ValueError(
                f"no registered instance to fit on ({len(matches)} given, none with a cost "
                f"<= {max_cost} m)"
            )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            params, stats = estimate_parameters(used, self.values())
        self.params_ = params
        self.statistics_ = stats
        self.n_instances_ = len(used)
        return self


def _check(depth: Any, labels: Any, intrinsics: Intrinsics | None):
    z = np.array(depth, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"depth must be a 2-D image, got shape {z.shape}")
    lab = np.array(labels)
    if lab.shape != z.shape:
        raise ValueError(f"labels have shape {lab.shape} but depth has shape {z.shape}")
    if not np.issubdtype(lab.dtype, np.integer):
        raise TypeError(f"labels must hold integer instance ids, got dtype {lab.dtype}")
    z[~np.isfinite(z) | (z < 0)] = 0.0
    h, w = z.shape
    K = (
        Intrinsics(cx=(w - 1) / 2, cy=(h - 1) / 2, width=w, height=h)
        if intrinsics is None
        else intrinsics
    )
    if not isinstance(K, Intrinsics):
        raise TypeError(f"intrinsics must be a skslice.Intrinsics, got {type(K).__name__}")
    if (K.height, K.width) != z.shape:
        raise ValueError(
            f"the intrinsics describe a {K.width}x{K.height} image, depth has shape {z.shape}"
        )
    return z, lab.astype(np.int64), K


def _plane_depth(plane: Any, rays: np.ndarray) -> np.ndarray:
    """Return the depth at which each ray meets the plane (0: it does not, in front of the camera).

    ``plane.distance`` is affine along a ray, ``h(z) = a z + b``; the plane lies where it is 0.
    """
    b = plane.distance(np.zeros_like(rays))
    a = plane.distance(rays) - b
    with np.errstate(divide="ignore", invalid="ignore"):
        z = -b / a
    return np.where(np.isfinite(z) & (z > 0), z, 0.0)


def _cos_incidence(normals: Any, rays: np.ndarray) -> np.ndarray:
    n = np.asarray(normals, dtype=np.float64)
    if n.shape != rays.shape:
        raise ValueError(f"normals must have shape {rays.shape}, got {n.shape}")
    norm = np.linalg.norm(n, axis=-1) * np.linalg.norm(rays, axis=-1)
    return np.abs((n * rays).sum(-1)) / np.where(norm > 0, norm, 1.0)


def _ring_mask(
    mask: np.ndarray, erosion: float, rng: np.random.Generator, base: np.ndarray | None = None
) -> np.ndarray:
    """Return the outer ``erosion`` rings of ``mask`` (a fractional part: the next ring at random).

    With ``base`` (pixels at the foot of the object), the rings are counted
    from the contour pixels outside ``base`` only.
    """
    whole = int(np.floor(erosion))
    frac = erosion - whole
    # 1 on the contour (a 4-neighbour outside), 2 on the next ring, ...
    ring = ndimage.distance_transform_cdt(mask, metric="taxicab")
    if base is not None:
        side = mask & (ring == 1) & ~base
        if not side.any():
            return np.zeros_like(mask)
        ring = np.where(mask, ndimage.distance_transform_cdt(~side, metric="taxicab") + 1, 0)
    eat = mask & (ring <= whole)
    if frac > 0:
        eat |= mask & (ring == whole + 1) & (rng.random(mask.shape) < frac)
    return eat


def _nearest_outside(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return, for every pixel, the row and column of the nearest pixel outside ``mask``."""
    _, (ir, ic) = ndimage.distance_transform_edt(mask, return_indices=True)
    return ir, ic


def _top_rim(mask: np.ndarray, height: np.ndarray, nearest=None) -> np.ndarray:
    """Return the contour pixels of ``mask`` at the top of the silhouette (its far rim).

    The top is where the outward direction (to the nearest pixel outside the
    mask) lies within 45° of the image direction in which the height above
    the table grows: the gradient of a plane fitted by least squares to the
    height over the mask's pixels. None when that gradient is below
    ``MIN_UP_GRADIENT`` metres per pixel. ``nearest``: :func:`_nearest_outside`
    of ``mask``, when already made.
    """
    vv, uu = np.nonzero(mask)
    h = np.asarray(height, dtype=np.float64)[vv, uu]
    A = np.c_[uu - uu.mean(), vv - vv.mean(), np.ones(len(uu))]
    gu, gv, _ = np.linalg.lstsq(A, h, rcond=None)[0]
    g = float(np.hypot(gu, gv))
    if not np.isfinite(g) or g < MIN_UP_GRADIENT:
        return np.zeros_like(mask)
    contour = mask & (ndimage.distance_transform_cdt(mask, metric="taxicab") == 1)
    ir, ic = _nearest_outside(mask) if nearest is None else nearest
    rows, cols = np.indices(mask.shape)
    du, dv = (ic - cols).astype(np.float64), (ir - rows).astype(np.float64)
    norm = np.hypot(du, dv)
    along = (du * gu + dv * gv) / np.where(norm > 0, norm * g, 1.0)
    return contour & (along >= np.cos(np.pi / 4) - 1e-9)


def _far_rim(
    mask: np.ndarray, depth: np.ndarray, height: np.ndarray | None, nearest=None
) -> np.ndarray:
    """Return the contour pixels of ``mask`` on the far side of the silhouette, above its base.

    As :func:`_top_rim` with the depth in place of the height: the contour
    pixels whose outward direction lies within 45° of the image direction in
    which the depth (a plane fitted over the mask) grows; with ``height``,
    only those at least ``BASE`` above the table. ``nearest``: as for
    :func:`_top_rim`.
    """
    far = _top_rim(mask, np.where(mask, depth, 0.0), nearest)
    return far if height is None else far & (np.asarray(height) >= BASE)


def _step_weight(
    mask: np.ndarray, depth: np.ndarray, background: np.ndarray | None, nearest=None
) -> np.ndarray:
    """Return ``1 - exp(-step / FAR_STEP)`` per pixel of ``mask``, the step to the background.

    ``step``: the depth of the nearest pixel outside ``mask`` in
    ``background`` less the pixel's own depth (negative steps count as 0; no
    reading there, or no ``background``: unbounded, a weight of 1).
    ``nearest``: as for :func:`_top_rim`.
    """
    if background is None:
        return np.ones(mask.shape)
    ir, ic = _nearest_outside(mask) if nearest is None else nearest
    outside = np.asarray(background, dtype=np.float64)[ir, ic]
    step = np.where(outside > 0, outside - depth, np.inf)
    return 1.0 - np.exp(-np.maximum(step, 0.0) / FAR_STEP)


def _variable_rings(
    mask: np.ndarray, rim: np.ndarray, depth: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Return the pixels of ``mask`` within ``depth`` rings of the nearest pixel of ``rim``.

    Rings are counted (taxicab) from the pixels of ``rim`` (1: the rim itself);
    the depth is that of the nearest rim pixel, its fractional part the
    probability of the next ring.
    """
    dist, (jr, jc) = ndimage.distance_transform_cdt(~rim, metric="taxicab", return_indices=True)
    ring = dist + 1
    d = np.asarray(depth, dtype=np.float64)[jr, jc]
    whole = np.floor(d)
    nxt = (ring == whole + 1) & (rng.random(mask.shape) < d - whole)
    return mask & ((ring <= whole) | nxt)
