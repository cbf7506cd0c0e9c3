"""The sim-to-real gap: real OCID object clouds against renders of their meshes by the same camera.

For every annotated instance of the development frames (../shared/data/ocid: cuboid seqC and mixed
seqA) whose object has a bundled mesh: the real cloud (``skslice.scene.extract_objects``) against
the render of the mesh registered to it (``skslice.scene.match_mesh``: the mesh in one of its
stable resting poses on the plane of ``fit_table_plane`` or on an object below, yaw and position
searched coarse-to-fine by a four-degree-of-freedom point-to-plane ICP, a six-degree one for
leaning objects), rendered by the same camera into the real frame (closer real objects hide it)
and extracted by the same ``extract_objects``. Writes

- ``benchmarks/results/sim2real.md``: per instance and overall, the ratios real / render of point
  count, extents along the object's box axes, depth range, and the lowest height above the
  support, for the plain render, the render through ``DepthNoise(grazing_angle=70,
  edge_dropout=0.5)`` (the ``--noise`` of earlier measurements) and through ``SensorModel()`` (the
  bundled default, itself the fit of ``SensorModel.fit`` on these frames: printed alongside) and
  through ``SensorModel.dev_fit()`` (the default with the fitted ``top_erosion``) and the default
  with the fitted ``far_erosion`` (and other values of it), the main ones also over ``--seeds``
  seeds of the model (mean and standard deviation); where, by depth rank and silhouette ring,
  the modelled clouds keep pixels the real ones lack; the silhouette's rings lost by the depth
  step to the background (far rim and other sides); the
  share of the rendered surface missing in the real cloud by incidence angle and by height above
  the support; the focal length that fits the frames best (registration cost against focal
  length, a cluster bootstrap over objects for its uncertainty);
- ``benchmarks/results/sim2real.png``: real, rendered and modelled pixels of a few instances.

    PYTHONPATH=. flock /tmp/skslice-heavy.lock python benchmarks/bench_sim2real.py [--quick]

``--quick``: the first frame of each sequence and three focal lengths (a smoke run);
``--seeds N``: seeds of the model for the table over seeds (default 5).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from _shared import OCID  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
KEYS = ("n_points", "extent_long", "extent_short", "extent_up", "depth_range")
FOCALS = np.arange(530.0, 610.1, 10.0)
ANGLE_BINS = np.arange(0.0, 90.1, 10.0)
DEV = "SensorModel.dev_fit()"
GOOD = "cost <= 5 mm"
#: Variants of the model that are not fits: what moves the depth range, and what else.
SENSITIVITY = {
    "SensorModel(sigma_coef=0)": {"sigma_coef": 0.0},
    "SensorModel(top_erosion=1)": {"top_erosion": 1.0},
    "SensorModel(top_erosion=2)": {"top_erosion": 2.0},
}
HEIGHT_BINS = np.array([0.0, 0.005, 0.010, 0.015, 0.020, 0.030, 0.050, 0.080, 0.3])
#: Values of ``far_erosion`` set by hand, beside the fitted one.
FAR_VALUES = (0.5, 1.5)
#: Depth steps (metres) from a silhouette's contour to the background just outside it.
STEP_EDGES = (-np.inf, 0.005, 0.01, 0.02, 0.04, np.inf)


def registered(frames, meshes, K, quick=False):
    """One MeshMatch per annotated instance with a mesh, with its frame's sequence name."""
    from skslice.scene import fit_table_plane, match_mesh

    out = []
    seen = set()
    for frame in frames:
        seq = frame.sequence.name
        if quick and seq in seen:
            continue
        seen.add(seq)
        wanted = {i: n for i, n in frame.objects.items() if n in meshes}
        if not wanted:
            continue
        plane = fit_table_plane(frame.depth, frame.labels, K)
        for iid, name in sorted(wanted.items()):
            t = time.perf_counter()
            m = match_mesh(
                frame.depth,
                frame.labels,
                iid,
                meshes[name],
                K,
                plane=plane,
                name=name,
                ignore=frame.ignore,
            )
            out.append(
                {"seq": seq, "frame": frame, "match": m, "seconds": time.perf_counter() - t}
            )
            print(
                f"  {seq} {frame.stem[-8:]} {iid:2d} {name:24s} cost {m.cost * 1e3:5.2f} mm "
                f"support {m.support * 1e3:5.1f} mm{' tilted' if m.tilted else ''} "
                f"({out[-1]['seconds']:.1f} s)",
                flush=True,
            )
    return out


def ratios(stats):
    r, q = stats["real"], stats["render"]
    if r is None or q is None:
        return None
    row = {k: r[k] / q[k] for k in KEYS}
    row["lowest_real"], row["lowest_render"] = r["lowest"], q["lowest"]
    return row


def geo(values):
    v = np.asarray([x for x in values if x is not None and np.isfinite(x) and x > 0])
    return float(np.exp(np.mean(np.log(v)))) if len(v) else float("nan")


def missing_tables(rows):
    """Missing share of the rendered surface by incidence angle and by height above the support."""
    angle, height, miss, seq = [], [], [], []
    for r in rows:
        m = r["match"]
        sel = m.render
        angle.append(np.degrees(np.arccos(np.clip(m.cos_incidence[sel], 0, 1))))
        height.append(m.height[sel])
        miss.append(~m.real[sel])
        seq.append(np.full(sel.sum(), r["seq"]))
    angle, height, miss, seq = map(np.concatenate, (angle, height, miss, seq))
    out = {}
    for name, values, bins in (("angle", angle, ANGLE_BINS), ("height", height, HEIGHT_BINS)):
        table = []
        for lo, hi in itertools.pairwise(bins):
            cell = []
            for s in ("seqC", "seqA", None):
                sel = (values >= lo) & (values < hi) & ((seq == s) if s else True)
                cell.append((int(sel.sum()), float(miss[sel].mean()) if sel.any() else np.nan))
            table.append((lo, hi, cell))
        out[name] = table
    return out


def focal_scan(rows, meshes, focals):
    """Registration cost of every instance at every focal length (starting from its match)."""
    from skslice import Intrinsics
    from skslice.scene import fit_table_plane, match_mesh

    cost = np.full((len(rows), len(focals)), np.nan)
    dist = np.full((len(rows), len(focals)), np.nan)
    planes = {}
    for j, f in enumerate(focals):
        K = Intrinsics(fx=f, fy=f)
        for i, r in enumerate(rows):
            frame, m = r["frame"], r["match"]
            key = (id(frame), j)
            if key not in planes:
                planes[key] = fit_table_plane(frame.depth, frame.labels, K)
            mf = match_mesh(
                frame.depth,
                frame.labels,
                m.instance_id,
                meshes[m.name],
                K,
                plane=planes[key],
                init=m,
                ignore=frame.ignore,
            )
            cost[i, j], dist[i, j] = mf.cost, mf.distance
        print(f"  f = {f:.0f} px: mean cost {np.nanmean(cost[:, j]) * 1e3:.3f} mm", flush=True)
    return cost, dist


def parabola_min(x, y):
    """Return the minimum of a parabola through the lowest point of (x, y) and its neighbours."""
    k = int(np.nanargmin(y))
    k = min(max(k, 1), len(x) - 2)
    a, b, _ = np.polyfit(x[k - 1 : k + 2], y[k - 1 : k + 2], 2)
    if a <= 0:
        return float(x[int(np.nanargmin(y))])
    return float(np.clip(-b / (2 * a), x[0], x[-1]))


def focal_estimate(cost, focals, objects, rng):
    total = parabola_min(focals, np.nansum(cost, axis=0))
    per = np.array([parabola_min(focals, c) for c in cost])
    names = sorted(set(objects))
    groups = [np.flatnonzero(np.asarray(objects) == n) for n in names]
    boot = []
    for _ in range(1000):
        pick = np.concatenate([groups[i] for i in rng.integers(0, len(groups), len(groups))])
        boot.append(parabola_min(focals, np.nansum(cost[pick], axis=0)))
    return total, float(np.std(boot)), per, np.percentile(boot, [2.5, 97.5])


def figure(rows, model, path, picks):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # one instance per object asked for (its first registration), in the order asked
    chosen = [next((r for r in rows if r["match"].name == name), None) for name in picks]
    chosen = [r for r in chosen if r is not None]
    fig, axes = plt.subplots(len(chosen), 4, figsize=(10, 2.6 * len(chosen)))
    axes = np.atleast_2d(axes)
    for row_axes, r in zip(axes, chosen):
        m = r["match"]
        d_model, lab_model = m.frame(model, random_state=0)
        v0, v1, u0, u1 = m.window
        modelled = (lab_model[v0:v1, u0:u1] == m.instance_id) & (d_model[v0:v1, u0:u1] > 0)
        real_z = np.where(m.real, m.frame_depth[v0:v1, u0:u1], np.nan)
        render_z = np.where(m.render, m.depth, np.nan)
        model_z = np.where(modelled, d_model[v0:v1, u0:u1], np.nan)
        lo = np.nanmin([np.nanmin(real_z), np.nanmin(render_z)])
        hi = np.nanmax([np.nanmax(real_z), np.nanmax(render_z)])
        for ax, img, title in zip(
            row_axes[:3],
            (real_z, render_z, model_z),
            ("real (labelled, with depth)", "render", "render + SensorModel"),
        ):
            ax.imshow(img, cmap="viridis", vmin=lo, vmax=hi, interpolation="nearest")
            ax.set_title(title, fontsize=8)
        over = np.zeros(m.render.shape + (3,))
        over[m.render & m.real] = (0.75, 0.75, 0.75)
        over[m.render & ~m.real] = (0.85, 0.1, 0.1)
        over[~m.render & m.real] = (0.1, 0.3, 0.9)
        row_axes[3].imshow(over, interpolation="nearest")
        row_axes[3].set_title("red: rendered, not real; blue: real only", fontsize=8)
        row_axes[0].set_ylabel(f"{m.name}\n({r['seq']})", fontsize=8)
        for ax in row_axes:
            ax.set_xticks([])
            ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def fmt(x, nd=3):
    return "–" if x is None or not np.isfinite(x) else f"{x:.{nd}f}"


def summary_rows(per, variants, seqs):
    lines = [
        "| variant | sequence | instances | "
        + " | ".join(KEYS)
        + " | lowest real / render (mm, median) | lowest (ratio of the medians) |",
        "| --- | --- | --- | " + " | ".join("---" for _ in KEYS) + " | --- | --- |",
    ]
    for v in variants:
        for s in seqs:
            rr = [p[v] for p in per if chosen(p, s) and p[v] is not None]
            low_r = np.median([x["lowest_real"] for x in rr]) * 1e3
            low_q = np.median([x["lowest_render"] for x in rr]) * 1e3
            lines.append(
                f"| {v} | {s} | {len(rr)} | "
                + " | ".join(fmt(geo([x[k] for x in rr])) for k in KEYS)
                + f" | {low_r:.1f} / {low_q:.1f} | {low_r / low_q:.3f} |"
            )
    return lines


def chosen(p, seq):
    """Whether an instance's row belongs to a group: "all", a sequence or GOOD."""
    return seq == "all" or p["seq"] == seq or (seq == GOOD and p["good"])


def lowest_ratio(per, variant, seq="all"):
    """Median real lowest point over median modelled lowest point."""
    rr = [p[variant] for p in per if p[variant] is not None and chosen(p, seq)]
    return np.median([x["lowest_real"] for x in rr]) / np.median([x["lowest_render"] for x in rr])


def within(per, variant, seq):
    """Which ratios of a variant lie within 5 % of 1 (geometric means; lowest: the medians)."""
    out = []
    for k in KEYS:
        g = geo([p[variant][k] for p in per if p[variant] and chosen(p, seq)])
        out.append(f"{k} {'yes' if abs(g - 1) <= 0.05 else 'no'}")
    low = lowest_ratio(per, variant, seq)
    return ", ".join(out) + f", lowest {'yes' if abs(low - 1) <= 0.05 else 'no'}"


DEPTH_BINS = ((0.0, 0.05), (0.05, 0.8), (0.8, 0.95), (0.95, 1.0001))
RING_BINS = (("ring 1", 1, 1), ("rings 2–4", 2, 4), ("ring 5 and in", 5, 10**6))


def far_end(rows, model):
    """Missing share of the rendered pixels, real and modelled, by depth rank and silhouette ring.

    Depth rank: the share of the instance's rendered pixels nearer to the camera; ring: taxicab
    distance to the outside of the rendered silhouette (1: its contour). The modelled share is
    that of the render through ``model`` (seed: the instance's index).
    """
    from scipy import ndimage

    cells = {}
    for i, r in enumerate(rows):
        m = r["match"]
        v0, v1, u0, u1 = m.window
        d, lab = m.frame(model, random_state=i)
        kept = (lab[v0:v1, u0:u1] == m.instance_id) & (d[v0:v1, u0:u1] > 0)
        ring = ndimage.distance_transform_cdt(m.render, metric="taxicab")[m.render]
        z = m.depth[m.render]
        rank = np.searchsorted(np.sort(z), z) / len(z)
        real_miss, model_miss = ~m.real[m.render], ~kept[m.render]
        for lo, hi in DEPTH_BINS:
            for name, r0, r1 in RING_BINS:
                sel = (rank >= lo) & (rank < hi) & (ring >= r0) & (ring <= r1)
                c = cells.setdefault((lo, name), [0, 0, 0])
                c[0] += int(sel.sum())
                c[1] += int(real_miss[sel].sum())
                c[2] += int(model_miss[sel].sum())
    return cells


def far_end_table(cells):
    L = [
        "## Where the modelled clouds keep too much",
        "",
        "Missing share of the rendered pixels (not hidden by a closer real object), in the real "
        "frame and through `SensorModel()` (one seed), by depth rank within the instance (0: "
        "nearest to the camera) and by ring of the rendered silhouette (1: its contour):",
        "",
        "| depth rank | ring | pixels | real missing | modelled missing |",
        "| --- | --- | --- | --- | --- |",
    ]
    for (lo, name), (n, a, b) in cells.items():
        L.append(
            f"| {lo:.2f}–{min(hi_of(lo), 1.0):.2f} | {name} | {n} | "
            f"{fmt(a / n if n else np.nan)} | {fmt(b / n if n else np.nan)} |"
        )
    return L + [""]


def hi_of(lo):
    return next(h for a, h in DEPTH_BINS if a == lo)


def step_table(rows, models):
    """Rings of the silhouette lost, real and modelled, by the depth step to the background.

    Per contour pixel of the rendered silhouette above its base (5 mm): the depth step to the
    real frame's depth at the nearest pixel outside the render (no reading: the last class), and
    whether it lies on the far rim (its outward direction within 45° of the direction in which
    the rendered depth, a plane fitted over the instance, grows). Each rendered pixel belongs to
    its nearest contour pixel; the rings lost are the missing shares of rings 1–4 summed, the
    real ones less the real shares of the rings 1–4 just outside (misregistration moves pixels
    out as well as in). Modelled: the render through each model (seed: the instance's index).
    """
    from scipy import ndimage

    from skslice import SensorModel

    # every mechanism off but the far erosion, one ring, every step unbounded: the far rim itself
    probe = SensorModel(
        table_band=0.0,
        incidence_angle=None,
        dropout=0.0,
        erosion=0.0,
        far_erosion=1.0,
        sigma_coef=0.0,
        disparity_step=0.0,
        depth_unit=0.0,
    )
    n_cls = len(STEP_EDGES)  # the step classes and "no reading"
    inner = np.zeros((2, n_cls, 4, 2 + len(models)))
    outer = np.zeros((2, n_cls, 4, 2))
    for i, r in enumerate(rows):
        m = r["match"]
        if not m.cost <= 0.005:
            continue
        render, height = m.render, m.height
        v0, v1, u0, u1 = m.window
        contour = render & (ndimage.distance_transform_cdt(render, metric="taxicab") == 1)
        side = contour & (height >= 0.005)
        if not side.any():
            continue
        # the far rim as the model finds it: the pixels its far erosion eats from a ring-1 mask
        far = far_rim(probe, m) & side
        _, (ir, ic) = ndimage.distance_transform_edt(render, return_indices=True)
        outside = m.frame_depth[v0:v1, u0:u1][ir, ic]
        step = outside - m.depth
        cls = np.where(outside > 0, np.digitize(step, STEP_EDGES[1:-1]), n_cls - 1)
        _, (jr, jc) = ndimage.distance_transform_cdt(~side, metric="taxicab", return_indices=True)
        ring = np.where(render, ndimage.distance_transform_cdt(~side, metric="taxicab") + 1, 0)
        own_cls, own_far = cls[jr, jc], far[jr, jc].astype(int)
        kept = []
        for mod in models.values():
            d, lab = m.frame(mod, random_state=i)
            kept.append((lab[v0:v1, u0:u1] == m.instance_id) & (d[v0:v1, u0:u1] > 0))
        ring_out = ndimage.distance_transform_cdt(~render, metric="taxicab")
        _, (kr, kc) = ndimage.distance_transform_edt(~render, return_indices=True)
        free = ~m.hidden & ~render
        for k in range(1, 5):
            sel = render & (ring == k) & (height >= 0.005)
            idx = (own_far[sel], own_cls[sel], np.full(sel.sum(), k - 1))
            np.add.at(inner[..., 0], idx, 1)
            np.add.at(inner[..., 1], idx, (~m.real)[sel])
            for j, kk in enumerate(kept):
                np.add.at(inner[..., 2 + j], idx, (~kk)[sel])
            out = free & (ring_out == k)
            near = (render[kr, kc]) & out
            oidx = (own_far[kr, kc][near], own_cls[kr, kc][near], np.full(near.sum(), k - 1))
            np.add.at(outer[..., 0], oidx, 1)
            np.add.at(outer[..., 1], oidx, m.real[near])
    return inner, outer


def far_rim(model, match):
    """Return the far rim of a match's render: what ``far_erosion=1`` alone erodes."""
    _, keep = model.apply_view(match.depth, match.render, None, match.height, random_state=0)
    return match.render & ~keep


def step_table_lines(inner, outer, names):
    labels = ["< 5 mm", "5–10 mm", "10–20 mm", "20–40 mm", "> 40 mm", "no reading"]
    L = [
        "## Rings lost by the depth step to the background",
        "",
        "Rings of the rendered silhouette lost (missing shares of rings 1–4 summed; real: less "
        "the real shares of the 4 rings just outside, which misregistration fills), by the depth "
        "step from the contour to the real depth just outside the render, on the far rim (outward "
        "direction within 45° of the rendered depth's gradient) and on the other sides above the "
        "base; the instances registered with a cost <= 5 mm, one seed of each model:",
        "",
        "| contour | step | contour pixels | real (inner − outer) | " + " | ".join(names) + " |",
        "| --- | --- | --- | --- | " + " | ".join("---" for _ in names) + " |",
    ]
    for f, side in ((1, "far rim"), (0, "other sides")):
        for c, lab in enumerate(labels):
            n = inner[f, c, :, 0]
            if n[0] < 20:
                continue
            share = inner[f, c, :, 1:] / np.maximum(n[:, None], 1)
            out = outer[f, c, :, 1] / np.maximum(outer[f, c, :, 0], 1)
            real = share[:, 0].sum() - out.sum()
            L.append(
                f"| {side} | {lab} | {int(n[0])} | {share[:, 0].sum():.2f} − {out.sum():.2f} = "
                f"{real:.2f} | " + " | ".join(f"{x:.2f}" for x in share[:, 1:].sum(0)) + " |"
            )
    return L + [""]


def over_seeds(rows, models, n_seeds):
    """Six ratios (all instances and cost <= 5 mm) per model, over seeds of the model."""
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        for name, mod in models.items():
            runs = []
            for s in range(n_seeds):
                per = []
                for i, r in enumerate(rows):
                    p = {"seq": r["seq"], "good": r["match"].cost <= 0.005}
                    p[name] = ratios(r["match"].compare(mod, random_state=i + 1000 * s))
                    per.append(p)
                runs.append(
                    [
                        [geo([p[name][k] for p in per if p[name] and chosen(p, g)]) for k in KEYS]
                        + [lowest_ratio(per, name, g)]
                        for g in ("all", GOOD)
                    ]
                )
            out[name] = np.array(runs)  # (seed, group, ratio)
            print(f"  {name}: {np.round(out[name].mean(0), 3).tolist()}", flush=True)
    return out


def seeds_lines(table, n_seeds):
    L = [
        "## Over seeds of the model",
        "",
        f"Ratios real / model as above, mean ± standard deviation over {n_seeds} seeds of the "
        "model (seed s: instance i gets i + 1000 s; the tables above are seed 0):",
        "",
        "| model | instances | " + " | ".join(KEYS) + " | lowest | all six within 5 % |",
        "| --- | --- | " + " | ".join("---" for _ in KEYS) + " | --- | --- |",
    ]
    for name, a in table.items():
        for g, group in enumerate(("all", GOOD)):
            mean, sd = a[:, g].mean(0), a[:, g].std(0, ddof=1) if len(a) > 1 else 0 * a[0, g]
            ok = all(abs(x - 1) <= 0.05 for x in mean)
            L.append(
                f"| {name} | {group} | "
                + " | ".join(f"{m:.3f} ± {d:.3f}" for m, d in zip(mean, sd))
                + f" | {'yes' if ok else 'no'} |"
            )
    return L + [""]


def write_report(path, rows, per, missing, focal, fitted, model, elapsed, n_frames):
    total, sd, per_inst, ci = focal["estimate"]
    L = [
        "# Sim-to-real: real OCID clouds against renders of their meshes",
        "",
        "Written by `benchmarks/bench_sim2real.py` (numbers of one run; "
        f"{len(rows)} instances of {n_frames} frames, two sequences: cuboid seqC, mixed seqA; "
        f"bundled meshes; OCID intrinsics fx = fy = 570.3 px unless said; {elapsed:.0f} s).",
        "",
        "Registration: `skslice.scene.match_mesh` — the mesh in one of its 6 likeliest stable "
        "resting poses (convex hull faces) on the table plane of `fit_table_plane` or on a "
        "support above it, 12 starting yaws per pose, each refined by a point-to-plane ICP over "
        "yaw and position (4 degrees of freedom) on 600 real points; the 4 best refined on all "
        "points, also with 6 degrees of freedom (kept when 20 % better: a leaning object), "
        "rendered into the real frame (closer real objects hide the render) and scored by the "
        "mean distance of the real points to the rendered visible surface plus 1 cm × the share "
        "of rendered pixels where the sensor sees more than 2 cm behind the render. Both clouds "
        "go through the same `extract_objects`.",
        "",
        "Ratios are real / render, geometric means over instances; `extent_*`: range between "
        "the 1st and 99th percentiles along the registered object's long and short horizontal "
        "box axes and the table normal; `depth_range`: the same along the optical axis; "
        "`lowest`: height above the support under which 1 % of the points lie.",
        "",
        "## Overall",
        "",
    ]
    far_name = missing["far_name"]
    variants = ["render", "DepthNoise(70°, 0.5)", "SensorModel()", DEV, far_name]
    L += summary_rows(per, variants, ["seqC", "seqA", "all"])
    L += [
        "",
        f"The same for the {sum(p['good'] for p in per)} instances registered with a cost "
        "<= 5 mm (those the fit uses), and for variants of the model that are not fits "
        "(what changes the depth range; `SensorModel(sigma_coef=0)`: no depth noise, "
        "quantisation kept; `top_erosion` set by hand):",
        "",
    ]
    L += summary_rows(per, ["SensorModel()", DEV, far_name], [GOOD])
    L += summary_rows(per, list(SENSITIVITY) + missing["far_hand"], ["seqC", "seqA", "all", GOOD])[
        2:
    ]
    L.append("")
    for v in ("SensorModel()", DEV, far_name):
        for s in ("all", "seqC", "seqA"):
            L.append(f"Within 5 % of 1 with `{v}`, {s}: " + within(per, v, s) + ".")
            L.append("")
    L += seeds_lines(missing["seeds"], missing["n_seeds"])
    L += far_end_table(missing["far_end"])
    L += step_table_lines(*missing["steps"], list(missing["step_models"]))
    L += [
        "## Per instance (plain render → SensorModel())",
        "",
        "| seq | frame | id | object | cost (mm) | support (mm) | tilted | "
        + " | ".join(KEYS)
        + " | lowest real / render / model (mm) |",
        "| --- | --- | --- | --- | --- | --- | --- | "
        + " | ".join("---" for _ in KEYS)
        + " | --- |",
    ]
    for r, p in zip(rows, per):
        m = r["match"]
        a, b = p["render"], p["SensorModel()"]
        cells = [f"{fmt(a[k], 2)} → {fmt(b[k], 2)}" if a and b else "–" for k in KEYS]
        low = (
            f"{a['lowest_real'] * 1e3:.1f} / {a['lowest_render'] * 1e3:.1f} / "
            f"{b['lowest_render'] * 1e3:.1f}"
            if a and b
            else "–"
        )
        L.append(
            f"| {r['seq']} | {r['frame'].stem[-8:]} | {m.instance_id} | {m.name} | "
            f"{m.cost * 1e3:.2f} | {m.support * 1e3:.1f} | {'yes' if m.tilted else ''} | "
            + " | ".join(cells)
            + f" | {low} |"
        )
    L += [
        "",
        "## Missing rendered surface",
        "",
        "Share of the rendered pixels (not hidden by a closer real object) that are not "
        "labelled as the instance with a depth reading in the real frame.",
        "",
    ]
    for name, unit, scale in (
        ("angle", "incidence angle (°)", 1),
        ("height", "height above the support (mm)", 1e3),
    ):
        L += [
            f"| {unit} | seqC pixels | seqC missing | seqA pixels | seqA missing | all pixels "
            "| all missing |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for lo, hi, cell in missing[name]:
            L.append(
                f"| {lo * scale:g}–{hi * scale:g} | "
                + " | ".join(f"{n} | {fmt(x, 3)}" for n, x in cell)
                + " |"
            )
        L.append("")
    L += [
        "## Focal length",
        "",
        f"Registration cost (mean over the {len(rows)} instances) against the focal length "
        "(fx = fy; principal point at the image centre), each instance re-extracted, its table "
        "plane refitted and its registration refined from the 570.3 px pose:",
        "",
        "| f (px) | " + " | ".join(f"{f:.0f}" for f in focal["focals"]) + " |",
        "| --- | " + " | ".join("---" for _ in focal["focals"]) + " |",
        "| mean cost (mm) | "
        + " | ".join(f"{c * 1e3:.3f}" for c in np.nanmean(focal["cost"], axis=0))
        + " |",
        "| mean distance term (mm) | "
        + " | ".join(f"{c * 1e3:.3f}" for c in np.nanmean(focal["distance"], axis=0))
        + " |",
        "",
        f"**Estimate: f = {total:.1f} px ± {sd:.1f} px** (minimum of the summed cost, parabola "
        f"through the grid; ± the standard deviation of a bootstrap over the "
        f"{len(set(p['object'] for p in per))} objects, instances of one object resampled "
        f"together; 95 % interval {ci[0]:.1f}–{ci[1]:.1f} px). Per-instance minima: median "
        f"{np.median(per_inst):.1f} px, interquartile range "
        f"{np.percentile(per_inst, 25):.1f}–{np.percentile(per_inst, 75):.1f} px. "
        f"From the distance term alone (no free-space term): "
        f"{focal['estimate_distance'][0]:.1f} ± {focal['estimate_distance'][1]:.1f} px.",
        "",
        "## The sensor model fitted on these frames",
        "",
        f"`SensorModel().fit` on the same frames ({fitted.n_instances_} registrations with a "
        "cost <= 5 mm) against the bundled defaults:",
        "",
        "| parameter | fitted | bundled default |",
        "| --- | --- | --- |",
    ]
    for k, value in fitted.params_.items():
        L.append(f"| {k} | {value:.4g} | {getattr(model, k):.4g} |")
    L.append("")
    L += parameter_table(fitted)
    ff = missing["fitted_far"]
    L += [
        "`SensorModel(far_erosion=1).fit` on the same frames (the band fitted through the "
        "model with the far erosion on): "
        + ", ".join(f"{k} {v:.4g}" for k, v in ff.params_.items())
        + f"; the far rim's rings lost per step-weight bin "
        f"({', '.join(f'{w:.2f}' for w in ff.statistics_['far']['weight'])}): "
        f"{', '.join(f'{x:.2f}' for x in ff.statistics_['far']['rings_lost'])} "
        f"({', '.join(str(int(n)) for n in ff.statistics_['far']['pixels'])} ring-1 pixels).",
        "",
    ]
    path.write_text("\n".join(L) + "\n")
    return L


HOW = {
    "table_band": "per instance whose render reaches its support, the band that gives the "
    "render, through the model with the other fitted values and through extract_objects, the "
    "real cloud's lowest point (1st percentile of the heights; bisection in 0-4 cm); the median",
    "table_band_spread": "set to 0 (the scatter of the per-instance bands is given below)",
    "incidence_angle": "maximum-likelihood logistic (with a floor) of missing against incidence "
    "angle, interior pixels above a provisional band (the height that best separates missing "
    "from present interior pixels below 4 cm, plus its spread and 5 mm)",
    "incidence_width": "the same fit",
    "dropout": "the same fit (its floor)",
    "erosion": "missing share beyond the drop-out curve in the 4 outer rings of the rendered "
    "silhouette (counted from its sides and top), summed, less the real share of the 4 rings "
    "outside it",
    "top_erosion": "the same measure for the rings counted from the top of the rendered "
    "silhouette (its far rim; pixels nearer to it than to the other sides), less the other "
    "sides', less the difference of the real shares just outside",
    "far_erosion": "per bin of the depth-step weight 1 − exp(−step / 2 cm) of the far rim's "
    "contour pixels (outward direction within 45° of the rendered depth's gradient; step to the "
    "real depth just outside the render): the missing share beyond the drop-out curve of its 4 "
    "inner rings, summed, less the real share of the 4 rings just outside; the least-squares "
    "slope in the weight through the fitted erosion, weighted by pixels",
    "sigma_coef": "1.4826 MAD of real − rendered depth on interior pixels (a plane per "
    "instance removed), less the quantisation, / mean z²",
}


def parameter_table(fitted):
    st = fitted.statistics_
    n_band = len(st["height"]["per_instance"])
    L = [
        "## How each parameter was measured",
        "",
        "| parameter | fitted value | how measured | instances |",
        "| --- | --- | --- | --- |",
    ]
    for k in HOW:
        n = n_band if k.startswith("table_band") else fitted.n_instances_
        L.append(f"| {k} | {fitted.params_[k]:.4g} | {HOW[k]} | {n} |")
    h = st["height"]
    bands = np.asarray(h["per_instance"]) * 1e3
    L += [
        "",
        f"Per-instance bands (mm, {len(bands)} instances): median {np.median(bands):.1f}, "
        f"interquartile range {np.percentile(bands, 25):.1f}–{np.percentile(bands, 75):.1f} "
        f"(scatter {h['scatter'] * 1e3:.1f} mm), {int(np.sum(bands == 0))} at 0 (the render "
        "through the model without a band is already no lower than the real cloud). The "
        "provisional band of the pixel classification (the rule of the earlier fit, which took "
        f"it as the band): {h['threshold'] * 1e3:.1f} mm.",
    ]
    return L + [""]


def md_to_rst(lines):
    """Return the report's markdown (headings, paragraphs, pipe tables) as reStructuredText."""
    out, table = [], []

    def flush():
        if not table:
            return
        rows = [
            [c.strip() for c in r.strip().strip("|").split("|")]
            for r in table
            if not set(r.replace("|", "").strip()) <= {"-", " "}
        ]
        out.extend([".. list-table::", "   :header-rows: 1", ""])
        for row in rows:
            out.append("   * - " + (row[0] or " "))
            out.extend(f"     - {c or ' '}" for c in row[1:])
        out.append("")
        table.clear()

    for line in lines[1:]:
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("## "):
            title = line[3:]
            out += [title, "~" * len(title)]
        else:
            out.append(line.replace("`", "``").replace("````", "``"))
    flush()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", type=int, default=5, help="seeds of the table over seeds")
    args = ap.parse_args(argv)
    from skslice import DepthNoise, Intrinsics, SensorModel
    from skslice.datasets import load_meshes, read_ocid

    t0 = time.perf_counter()
    K = Intrinsics.ocid()
    meshes = load_meshes()
    frames = [f for f in read_ocid(OCID) if f.objects]
    print(f"registering ({len(frames)} annotated frames)", flush=True)
    rows = registered(frames, meshes, K, quick=args.quick)
    fitted = SensorModel().fit_matches([r["match"] for r in rows])
    print("fitted:", {k: round(v, 5) for k, v in fitted.params_.items()}, flush=True)
    model = SensorModel()
    # the fit with the far erosion on: its band goes through it
    fitted_far = SensorModel(far_erosion=1.0).fit_matches([r["match"] for r in rows])
    far = round(float(fitted_far.params_["far_erosion"]), 2)
    band = round(float(fitted_far.params_["table_band"]), 4)
    print(f"fitted with the far erosion on: far_erosion {far}, table_band {band}", flush=True)
    far_name = f"SensorModel(far_erosion={far:g}, table_band={band:g})"
    far_hand = {
        f"SensorModel(far_erosion={f:g})": SensorModel(far_erosion=f) for f in (far, *FAR_VALUES)
    }
    variants = {
        "render": None,
        "DepthNoise(70°, 0.5)": DepthNoise(grazing_angle=70, edge_dropout=0.5),
        "SensorModel()": model,
        DEV: SensorModel.dev_fit(),
        far_name: SensorModel(far_erosion=far, table_band=band),
        **{name: SensorModel(**kw) for name, kw in SENSITIVITY.items()},
        **far_hand,
    }
    per = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        for i, r in enumerate(rows):
            p = {"seq": r["seq"], "object": r["match"].name, "good": r["match"].cost <= 0.005}
            for name, mod in variants.items():
                p[name] = ratios(r["match"].compare(mod, random_state=i))
            per.append(p)
    missing = missing_tables(rows)
    missing["far_end"] = far_end(rows, model)
    missing["far_name"], missing["far_hand"] = far_name, list(far_hand)
    missing["fitted_far"] = fitted_far
    step_models = {"SensorModel()": model, far_name: variants[far_name]}
    missing["steps"], missing["step_models"] = step_table(rows, step_models), step_models
    print(f"over {args.seeds} seeds", flush=True)
    seeded = {"SensorModel()": model, far_name: variants[far_name], **far_hand}
    missing["seeds"] = over_seeds(rows, seeded, args.seeds)
    missing["n_seeds"] = args.seeds
    focals = FOCALS[::4] if args.quick else FOCALS
    print("focal length scan", flush=True)
    cost, dist = focal_scan(rows, meshes, focals)
    objects = [p["object"] for p in per]
    est = focal_estimate(cost, focals, objects, np.random.default_rng(0))
    est_d = focal_estimate(dist, focals, objects, np.random.default_rng(0))
    print(
        f"focal length {est[0]:.1f} +- {est[1]:.1f} px (distance only: {est_d[0]:.1f} +- "
        f"{est_d[1]:.1f})",
        flush=True,
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "_quick" if args.quick else ""
    figure(
        rows,
        model,
        RESULTS / f"sim2real{suffix}.png",
        [
            "036_wood_block",
            "004_sugar_box",
            "077_rubiks_cube",
            "053_mini_soccer_ball",
            "002_master_chef_can",
            "056_tennis_ball",
        ],
    )
    lines = write_report(
        RESULTS / f"sim2real{suffix}.md",
        rows,
        per,
        missing,
        {
            "focals": focals,
            "cost": cost,
            "estimate": est,
            "distance": dist,
            "estimate_distance": est_d,
        },
        fitted,
        model,
        time.perf_counter() - t0,
        len({id(r["frame"]) for r in rows}),
    )
    if not args.quick:
        fig = [
            "Real, rendered and modelled pixels of a few instances (depth in colour; in the "
            "last column, grey: rendered and real, red: rendered but not in the real "
            "annotation with depth, blue: real only):",
            "",
            ".. image:: ../benchmarks/results/sim2real.png",
            "   :alt: real against rendered pixels of six instances of both sequences",
            "",
        ]
        (ROOT / "docs" / "sim2real_results.inc").write_text(
            "\n".join(fig + md_to_rst(lines)) + "\n"
        )
    print((RESULTS / f"sim2real{suffix}.md").read_text())


if __name__ == "__main__":
    main()
