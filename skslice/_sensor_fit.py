"""The estimates behind :meth:`skslice.SensorModel.fit_matches`: render against real, per pixel."""

from __future__ import annotations

import numpy as np
from scipy import ndimage, optimize

__all__ = ["estimate_parameters", "pixel_table"]

#: Pixels this many rings or more inside the rendered silhouette are "interior".
INTERIOR = 4
#: Contour pixels lower than this (metres) above the support form the silhouette's base.
BASE = 0.005
#: Rings of the silhouette (inside and outside) that measure the erosion.
RINGS = 4
#: Heights (metres) considered for the table band.
BAND_RANGE = 0.04
#: Interior pixels below BAND_RANGE an instance needs to measure its own band.
MIN_BAND_PIXELS = 30
#: Height above the band (metres) from which pixels measure the drop-out by incidence.
ABOVE_BAND = 0.005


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
    cos = np.clip(match.cos_incidence, 0.0, 1.0)
    v0, v1, u0, u1 = match.window
    zr = match.frame_depth[v0:v1, u0:u1]
    sel = render
    out_counts = []
    free = ~match.hidden & ~render
    for k in range(1, RINGS + 1):
        ring = free & (ring_out == k)
        out_counts.append((int((ring & real).sum()), int(ring.sum())))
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
        "outside": np.array(out_counts),
    }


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


def estimate_parameters(matches: list, values: dict) -> tuple[dict, dict]:
    """Return the fitted parameters and the statistics behind them, from registered instances.

    The table band and the drop-out curve are estimated in turn, twice: the
    band from the interior pixels that the current curve does not expect to
    lose (drop probability below one half), the curve from the interior
    pixels above the band.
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
    sigma, sig_stats = _sigma(tables, values)
    params = {
        "table_band": band,
        "table_band_spread": spread,
        "incidence_angle": angle,
        "incidence_width": width,
        "dropout": floor,
        "erosion": erosion,
        "sigma_coef": sigma,
    }
    stats = {
        "height": band_stats,
        "incidence": inc_stats,
        "rings": ero_stats,
        "depth": sig_stats,
        "n_pixels": int(sum(len(t["missing"]) for t in tables)),
    }
    return params, stats
