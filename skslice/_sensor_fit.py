"""The estimates behind :meth:`skslice.SensorModel.fit_matches`: render against real, per pixel."""

from __future__ import annotations

import numpy as np
from scipy import ndimage, optimize

from ._sensor import BASE, _far_rim, _nearest_outside, _step_weight, _top_rim

__all__ = ["estimate_parameters", "pixel_table"]

#: Pixels this many rings or more inside the rendered silhouette are "interior".
INTERIOR = 4
#: Rings of the silhouette (inside and outside) that measure the erosion.
RINGS = 4
#: Heights (metres) considered for the table band.
BAND_RANGE = 0.04
#: Interior pixels below BAND_RANGE an instance needs to measure its own band.
MIN_BAND_PIXELS = 30
#: Height above the band (metres) from which pixels measure the drop-out by incidence.
ABOVE_BAND = 0.005
#: Percentile of the heights above the support that is an instance's "lowest" point.
LOWEST_PERCENTILE = 1.0
#: Bisection steps of an instance's band (BAND_RANGE / 2**9: better than 0.1 mm).
BAND_STEPS = 9
#: Bins of the depth-step weight ``1 - exp(-step / FAR_STEP)`` of far-rim pixels, for the fit
#: of ``far_erosion``.
STEP_BINS = (0.0, 0.25, 0.5, 0.75, 1.0 + 1e-9)


def pixel_table(match) -> dict:
    """Per rendered pixel of one match: missing, incidence angle, height, ring; and the ring-out.

    Returns a dict of 1-D arrays over the rendered pixels (``missing``,
    ``angle`` in degrees, ``height`` in metres, ``ring`` inside the
    silhouette, ``z`` render depth, ``dz`` real minus render depth, NaN where
    the real pixel has no reading), and ``outside``: for rings 1..RINGS just
    outside the silhouette, (real pixels, pixels) counts.
    """
    render, real = match.render, match.real
    height = match.height
    contour = render & (ndimage.distance_transform_cdt(render, metric="taxicab") == 1)
    # rings counted from the silhouette's sides and top, not from its base on the support,
    # which belongs to the table band
    side = contour & (height >= BASE)
    ring_in = np.where(render, ndimage.distance_transform_cdt(~side, metric="taxicab") + 1, 0)
    ring_out = ndimage.distance_transform_cdt(~render, metric="taxicab")
    top = _top_rim(render, height) & side
    # the pixels nearest to the top (as near to it as to any side) are the top's rings
    ring_top = np.where(render, ndimage.distance_transform_cdt(~top, metric="taxicab") + 1, 0)
    is_top = render & top.any() & (ring_top <= ring_in)
    cos = np.clip(match.cos_incidence, 0.0, 1.0)
    v0, v1, u0, u1 = match.window
    zr = match.frame_depth[v0:v1, u0:u1]
    sel = render
    out_counts = []
    free = ~match.hidden & ~render
    # outside: nearest silhouette pixel on the top or on the other sides
    _, (ir, ic) = ndimage.distance_transform_edt(~render, return_indices=True)
    near_top = is_top[ir, ic] & top.any()
    out_top = []
    for k in range(1, RINGS + 1):
        ring = free & (ring_out == k)
        out_counts.append((int((ring & real).sum()), int(ring.sum())))
        out_top.append(
            [(int((ring & real & t).sum()), int((ring & t).sum())) for t in (near_top, ~near_top)]
        )
    far_of, w_of, out_far = _far_classes(match, side, ring_out, free)
    dz = np.where(real & (zr > 0), zr - match.depth, np.nan)
    vv, uu = np.nonzero(sel)
    return {
        "missing": ~real[sel],
        "angle": np.degrees(np.arccos(cos[sel])),
        "height": height[sel],
        "ring": ring_in[sel],
        "z": match.depth[sel],
        "dz": dz[sel],
        "u": uu.astype(np.float64),
        "v": vv.astype(np.float64),
        "top": is_top[sel],
        "outside": np.array(out_counts),
        "outside_top": np.array(out_top),
        "far": far_of[sel],
        "far_weight": w_of[sel],
        "outside_far": out_far,
    }


def _far_classes(match, side: np.ndarray, ring_out: np.ndarray, free: np.ndarray) -> tuple:
    """Per rendered pixel: whether its nearest side pixel is on the far rim, and that one's step.

    The far rim and the step weight are the model's (``_far_rim``,
    ``_step_weight``), the step measured to the real depth just outside the
    render. Returns the two window arrays and, for rings 1..RINGS outside the
    silhouette whose nearest rendered pixel belongs to the far rim, (real
    pixels, pixels) per bin of ``STEP_BINS``.
    """
    render = match.render
    v0, v1, u0, u1 = match.window
    nearest = _nearest_outside(render)
    far = _far_rim(render, match.depth, match.height, nearest) & side
    weight = _step_weight(render, match.depth, match.frame_depth[v0:v1, u0:u1], nearest)
    _, (jr, jc) = ndimage.distance_transform_cdt(~side, metric="taxicab", return_indices=True)
    far_of = render & far[jr, jc] & side.any()
    w_of = np.where(render, weight[jr, jc], 0.0)
    _, (ir, ic) = ndimage.distance_transform_edt(~render, return_indices=True)
    near_far, near_w = far_of[ir, ic], w_of[ir, ic]
    bins = np.digitize(near_w, STEP_BINS) - 1
    out = np.zeros((RINGS, len(STEP_BINS) - 1, 2), dtype=np.int64)
    for k in range(1, RINGS + 1):
        ring = free & (ring_out == k) & near_far
        for b in range(len(STEP_BINS) - 1):
            cell = ring & (bins == b)
            out[k - 1, b] = int((cell & match.real).sum()), int(cell.sum())
    return far_of, w_of, out


def _threshold(h: np.ndarray, miss: np.ndarray) -> float:
    """Return the height below which pixels are missing and above which present (fewest errors)."""
    cand = np.arange(0.0, BAND_RANGE + 1e-9, 0.0005)
    order = np.argsort(h)
    hs, ms = h[order], miss[order]
    kept_below = np.r_[0, np.cumsum(~ms)]
    miss_below = np.r_[0, np.cumsum(ms)]
    idx = np.searchsorted(hs, cand)
    err = kept_below[idx] + ms.sum() - miss_below[idx]
    best = np.flatnonzero(err == err.min())
    return float(cand[best].mean())


def _band(tables: list) -> tuple[float, float, dict]:
    """Table band: per instance, the best height threshold; their median and spread."""
    per = []
    for t in tables:
        sel = t["base_ok"] & (t["height"] < BAND_RANGE)
        if sel.sum() >= MIN_BAND_PIXELS:
            per.append(_threshold(t["height"][sel], t["missing"][sel]))
    h = np.concatenate([t["height"][t["base_ok"]] for t in tables])
    miss = np.concatenate([t["missing"][t["base_ok"]] for t in tables])
    sel = h < BAND_RANGE
    edges = np.arange(0.0, BAND_RANGE + 1e-9, 0.002)
    counts, _ = np.histogram(h[sel], bins=edges)
    missed, _ = np.histogram(h[sel & miss], bins=edges)
    stats = {"edges": edges, "pixels": counts, "missing": missed, "per_instance": np.array(per)}
    if not per:
        return 0.0, 0.0, stats
    q25, q50, q75 = np.percentile(per, [25, 50, 75])
    return float(q50), float((q75 - q25) / 1.349), stats


def _incidence(tables: list, band: float) -> tuple[tuple, dict]:
    """Maximum-likelihood logistic drop-out curve (with a floor) in the incidence angle."""
    a = np.concatenate([t["angle"][t["clear"]] for t in tables])
    y = np.concatenate([t["missing"][t["clear"]] for t in tables]).astype(np.float64)

    def nll(p):
        floor = 1 / (1 + np.exp(-p[2]))
        x = np.clip((a - p[0]) / np.exp(p[1]), -50, 50)
        q = floor + (1 - floor) / (1 + np.exp(-x))
        q = np.clip(q, 1e-9, 1 - 1e-9)
        return -np.sum(y * np.log(q) + (1 - y) * np.log(1 - q))

    best = None
    for a0 in (60.0, 70.0, 80.0, 88.0):
        r = optimize.minimize(
            nll,
            [a0, np.log(5.0), -3.0],
            method="Nelder-Mead",
            options={"xatol": 1e-3, "fatol": 1e-3, "maxiter": 2000},
        )
        if best is None or r.fun < best.fun:
            best = r
    angle = float(np.clip(best.x[0], 1.0, 90.0))
    width = float(np.clip(np.exp(best.x[1]), 0.1, 45.0))
    floor = float(1 / (1 + np.exp(-best.x[2])))
    edges = np.arange(0.0, 90.0 + 1e-9, 10.0)
    counts, _ = np.histogram(a, bins=edges)
    missed, _ = np.histogram(a[y > 0], bins=edges)
    return (angle, width, floor), {"edges": edges, "pixels": counts, "missing": missed}


def _erosion(tables: list, drop) -> tuple[float, dict]:
    """Missing share per inner ring beyond the drop-out, less real share per outer ring."""
    excess, inner = [], []
    for k in range(1, RINGS + 1):
        sel = [t["ring"] == k for t in tables]
        miss = np.concatenate([t["missing"][s & t["above"]] for t, s in zip(tables, sel)])
        ang = np.concatenate([t["angle"][s & t["above"]] for t, s in zip(tables, sel)])
        if len(miss) == 0:
            excess.append(0.0)
            inner.append(0.0)
            continue
        pred = float(np.mean(drop(ang)))
        obs = float(np.mean(miss))
        inner.append(obs)
        excess.append(max((obs - pred) / max(1 - pred, 1e-9), 0.0))
    out = np.sum([t["outside"] for t in tables], axis=0)
    extra = out[:, 0] / np.maximum(out[:, 1], 1)
    value = float(max(np.sum(excess) - np.sum(extra), 0.0))
    return value, {
        "inner_missing": np.array(inner),
        "inner_excess": np.array(excess),
        "outer_real": extra,
    }


def _sigma(tables: list, values: dict) -> tuple[float, dict]:
    """Depth noise at 1 m from interior residuals, less a plane per instance and quantisation."""
    res, zz = [], []
    for t in tables:
        s = t["clear"] & np.isfinite(t["dz"]) & (t["angle"] < 60)
        if s.sum() < 30:
            continue
        A = np.c_[np.ones(s.sum()), t["u"][s], t["v"][s]]
        d = t["dz"][s]
        keep = np.abs(d - np.median(d)) < 0.02
        coef = np.linalg.lstsq(A[keep], d[keep], rcond=None)[0]
        r = d - A @ coef
        res.append(r[np.abs(r) < 0.02])
        zz.append(t["z"][s][np.abs(r) < 0.02])
    if not res:
        return float(values["sigma_coef"]), {}
    r, z = np.concatenate(res), np.concatenate(zz)
    mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
    z2 = float(np.mean(z**2))
    step = values["disparity_step"] * z2 / values["focal_baseline"]
    quant = step**2 / 12 + values["depth_unit"] ** 2 / 12
    sigma = float(np.sqrt(max(mad**2 - quant, 0.0)) / z2)
    return sigma, {"residual_spread": mad, "mean_z": float(np.sqrt(z2)), "n_pixels": len(r)}


def _lowest(cloud, match) -> float:
    """Height above the match's support below which ``LOWEST_PERCENTILE`` % of the points lie."""
    h = match.support_plane.distance(cloud.points)
    return float(np.percentile(h, LOWEST_PERCENTILE))


def _modelled_cloud(match, params: dict, seed: int):
    """Return the match's render through the model of ``params``, as the real cloud is made.

    The render goes through :meth:`MeshMatch.frame` and
    :func:`~skslice.scene.extract_objects`, the path of the real cloud, in the
    render's pixel window (extraction of one instance does not look further).
    None when extraction skips the instance.
    """
    import warnings

    from ._camera import Intrinsics
    from ._sensor import SensorModel
    from .scene import extract_objects

    model = SensorModel(**params)
    depth, labels = match.frame(model, random_state=seed)
    v0, v1, u0, u1 = match.window
    K = match.intrinsics
    Kw = Intrinsics(K.fx, K.fy, K.cx - u0, K.cy - v0, u1 - u0, v1 - v0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        clouds = extract_objects(
            depth[v0:v1, u0:u1], labels[v0:v1, u0:u1], Kw, ignore=match.ignore
        )
    return next((c for c in clouds if c.instance_id == match.instance_id), None)


def _modelled_lowest(match, params: dict, band: float, seed: int) -> float:
    """Return the lowest point of the match's render through the model with a fixed ``band``."""
    cloud = _modelled_cloud(match, {**params, "table_band": band, "table_band_spread": 0.0}, seed)
    return np.nan if cloud is None else _lowest(cloud, match)


def _real_cloud(match):
    import warnings

    from .scene import extract_objects

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        clouds = extract_objects(
            match.frame_depth, match.frame_labels, match.intrinsics, ignore=match.ignore
        )
    return next((c for c in clouds if c.instance_id == match.instance_id), None)


def _real_lowest(match) -> float:
    cloud = _real_cloud(match)
    return np.nan if cloud is None else _lowest(cloud, match)


def _top_erosion(tables: list, drop) -> tuple[float, dict]:
    """Extra erosion of the silhouette's top: its inner rings' excess loss over the other sides'.

    Per ring k = 1..RINGS, counted from the top of the rendered silhouette
    (:func:`skslice._sensor._top_rim`) for the pixels nearest to it and from
    the other sides (not the base) for the rest: the missing share beyond the
    drop-out curve (as for the erosion); the top's sum over the rings less
    the other sides', less the same difference of the real share of the
    rings just outside (misregistration moves pixels out of one side and
    into another).
    """
    inner = []
    for k in range(1, RINGS + 1):
        cell = []
        for top in (True, False):
            sel = [t["above"] & (t["ring"] == k) & (t["top"] == top) for t in tables]
            miss = np.concatenate([t["missing"][s] for t, s in zip(tables, sel)])
            ang = np.concatenate([t["angle"][s] for t, s in zip(tables, sel)])
            if len(miss) == 0:
                cell.append(np.nan)
                continue
            pred = float(np.mean(drop(ang)))
            cell.append(max((float(np.mean(miss)) - pred) / max(1 - pred, 1e-9), 0.0))
        inner.append(cell)
    out = np.sum([t["outside_top"] for t in tables], axis=0)  # (ring, top/other, real/all)
    share = out[..., 0] / np.maximum(out[..., 1], 1)
    inner = np.array(inner)
    ok = np.all(np.isfinite(inner), axis=1)
    gain = inner[ok, 0] - inner[ok, 1]
    value = float(max(np.sum(gain) - np.sum(share[:, 0] - share[:, 1]), 0.0))
    return value, {
        "inner_excess": inner,
        "outer_real": share,
        "pixels_top": int(
            sum(np.sum(t["top"] & t["above"] & (t["ring"] <= RINGS)) for t in tables)
        ),
    }


def _far_erosion(tables: list, drop, erosion: float) -> tuple[float, dict]:
    """Far erosion: the far rim's rings lose ``erosion + far_erosion * weight`` (least squares).

    Per bin of the depth-step weight of the far rim's pixels (``STEP_BINS``):
    the missing share beyond the drop-out curve summed over the inner rings
    1..RINGS (counted from the sides and top of the silhouette, pixels whose
    nearest side pixel is on the far rim), less the real share of the rings
    just outside (misregistration), is the rings the bin loses; the fit is
    the slope through ``erosion`` at weight 0, weighted by the bin's pixels.
    """
    nbins = len(STEP_BINS) - 1
    net, n_px, w_mean = np.full(nbins, np.nan), np.zeros(nbins), np.full(nbins, np.nan)
    out = np.sum([t["outside_far"] for t in tables], axis=0)
    for b in range(nbins):
        lost, ok = 0.0, True
        for k in range(1, RINGS + 1):
            sel = [
                t["above"]
                & t["far"]
                & (t["ring"] == k)
                & (t["far_weight"] >= STEP_BINS[b])
                & (t["far_weight"] < STEP_BINS[b + 1])
                for t in tables
            ]
            miss = np.concatenate([t["missing"][s] for t, s in zip(tables, sel)])
            if len(miss) == 0:
                ok = False
                break
            ang = np.concatenate([t["angle"][s] for t, s in zip(tables, sel)])
            pred = float(np.mean(drop(ang)))
            lost += (float(np.mean(miss)) - pred) / max(1 - pred, 1e-9)
            if k == 1:
                n_px[b] = len(miss)
                w_mean[b] = float(
                    np.mean(np.concatenate([t["far_weight"][s] for t, s in zip(tables, sel)]))
                )
        if ok:
            net[b] = lost - float(np.sum(out[:, b, 0] / np.maximum(out[:, b, 1], 1)))
    use = np.isfinite(net) & (n_px > 0)
    den = float(np.sum(n_px[use] * w_mean[use] ** 2))
    value = 0.0
    if den > 0:
        value = float(np.sum(n_px[use] * w_mean[use] * (net[use] - erosion)) / den)
    return max(value, 0.0), {
        "bins": np.array(STEP_BINS),
        "rings_lost": net,
        "pixels": n_px,
        "weight": w_mean,
    }


def _instance_band(match, params: dict, seed: int) -> tuple[float, float]:
    """Find the band that gives the modelled render the real cloud's lowest point (bisection).

    Returns ``(band, real lowest)``; the band is NaN when the instance does not
    measure one (no real or modelled cloud), 0 when even no band leaves the
    render's lowest point above the real one, BAND_RANGE when a band of
    BAND_RANGE still leaves it below.
    """
    target = _real_lowest(match)
    if not np.isfinite(target):
        return np.nan, target
    lo, hi = 0.0, BAND_RANGE
    low0 = _modelled_lowest(match, params, lo, seed)
    if not np.isfinite(low0):
        return np.nan, target
    if low0 >= target:
        return 0.0, target
    if _modelled_lowest(match, params, hi, seed) <= target:
        return BAND_RANGE, target
    for _ in range(BAND_STEPS):
        mid = (lo + hi) / 2
        low = _modelled_lowest(match, params, mid, seed)
        if np.isfinite(low) and low < target:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2, target


def _band_through_extraction(matches: list, tables: list, params: dict) -> tuple:
    """Table band and spread such that the modelled renders' lowest points are the real ones.

    Per instance with at least MIN_BAND_PIXELS interior rendered pixels below
    BAND_RANGE (an instance whose render does not reach down to the support
    cannot measure the band), the band of :func:`_instance_band` with the
    other parameters as fitted; their median. The spread is 0: the bands of
    single instances scatter (``scatter``, the interquartile range / 1.349,
    registration error included), but a band drawn at random per instance
    does not give each instance its own, and since the band acts one-sided
    (clipped at 0; a pixel row of a side face is about 4 mm high at 1 m) a
    spread raises the modelled lowest points above the real ones.
    """
    per, lowest = [], []
    for i, (m, t) in enumerate(zip(matches, tables)):
        if (t["interior"] & (t["height"] < BAND_RANGE)).sum() < MIN_BAND_PIXELS:
            continue
        b, low = _instance_band(m, params, seed=i)
        if np.isfinite(b):
            per.append(b)
            lowest.append(low)
    stats = {"per_instance": np.array(per), "real_lowest": np.array(lowest)}
    if not per:
        return 0.0, 0.0, stats
    q25, q50, q75 = np.percentile(per, [25, 50, 75])
    stats["scatter"] = float((q75 - q25) / 1.349)
    return float(q50), 0.0, stats


def estimate_parameters(matches: list, values: dict) -> tuple[dict, dict]:
    """Return the fitted parameters and the statistics behind them, from registered instances.

    A provisional table band and the drop-out curve are estimated in turn,
    twice: the band from the interior pixels that the current curve does not
    expect to lose (drop probability below one half), the curve from the
    interior pixels above the band (and the band's spread). The erosion and
    the depth noise follow. The band applied is then fitted again through the
    path the real clouds take: per instance, the band that gives the render,
    through the model with the other parameters fitted and through
    :func:`~skslice.scene.extract_objects`, the real cloud's lowest point
    (the height under which 1 % of the points lie), without top erosion, and
    with the fitted far erosion only when the model fitted applies one
    (``values["far_erosion"] > 0``: the bundled model's band is fitted
    without it). The top erosion is the extra loss of the silhouette's top
    rings over its other sides' (:func:`_top_erosion`), the far erosion that
    of the far rim by its depth step (:func:`_far_erosion`).
    """
    tables = [pixel_table(m) for m in matches]
    for t in tables:
        t["interior"] = t["ring"] >= INTERIOR
        t["base_ok"] = t["interior"].copy()
    for _ in range(2):
        band, spread, band_stats = _band(tables)
        for t in tables:
            t["above"] = t["height"] >= band + spread + ABOVE_BAND
            t["clear"] = t["interior"] & t["above"]
        (angle, width, floor), inc_stats = _incidence(tables, band)

        def drop(theta, angle=angle, width=width, floor=floor):
            x = np.clip((np.asarray(theta) - angle) / width, -50, 50)
            return floor + (1 - floor) / (1 + np.exp(-x))

        for t in tables:
            t["base_ok"] = t["interior"] & (drop(t["angle"]) < 0.5)
    erosion, ero_stats = _erosion(tables, drop)
    top, top_stats = _top_erosion(tables, drop)
    far, far_stats = _far_erosion(tables, drop, erosion)
    # the band goes through the far erosion when the model fitted applies one
    far_on = far if values["far_erosion"] > 0 else 0.0
    sigma, sig_stats = _sigma(tables, values)
    params = {
        "incidence_angle": angle,
        "incidence_width": width,
        "dropout": floor,
        "erosion": erosion,
        "sigma_coef": sigma,
    }
    fixed = {k: values[k] for k in ("disparity_step", "focal_baseline", "depth_unit")}
    band_stats["threshold"], band_stats["threshold_spread"] = band, spread
    band_stats["threshold_per_instance"] = band_stats.pop("per_instance")
    band, spread, path_stats = _band_through_extraction(
        matches, tables, {**fixed, **params, "top_erosion": 0.0, "far_erosion": far_on}
    )
    band_stats.update(path_stats)
    params = {
        "table_band": band,
        "table_band_spread": spread,
        "incidence_angle": angle,
        "incidence_width": width,
        "dropout": floor,
        "erosion": erosion,
        "top_erosion": top,
        "far_erosion": far,
        "sigma_coef": sigma,
    }
    stats = {
        "height": band_stats,
        "incidence": inc_stats,
        "rings": ero_stats,
        "depth": sig_stats,
        "top": top_stats,
        "far": far_stats,
        "n_pixels": int(sum(len(t["missing"]) for t in tables)),
    }
    return params, stats
