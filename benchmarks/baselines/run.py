"""PointNet, DGCNN and SimpleView against skslice's library, on the same data, side by side.

Run from the repository root::

    python -m benchmarks.baselines.run [--quick | --medium | --full] [--out FILE.md]

Every method is trained on the same training views (those of
:func:`skslice.training.train_library`, see :mod:`benchmarks.baselines.data`)
and tested on

- held-out viewpoints: ``viewpoint_grid(step, step, offset=(10, 10))``
  rendered with :func:`skslice.render_view`;
- the same views with 30-50 % of each hidden
  (``occlude_views(..., hidden=(0.3, 0.5), random_state=2)``);
- synthetic cluttered scenes of the same objects
  (:func:`skslice.datasets.make_cluttered_scenes`, OCID-like camera, sensor
  noise), object clouds by :func:`skslice.scene.extract_objects`, accuracy by
  hidden fraction (the scenes' ground truth);
- real OCID frames, as ``skslice evaluate-ocid`` (per-sequence protocol): one
  model per sequence trained on the sequence's annotated objects that have a
  bundled mesh; object clouds by :func:`skslice.evaluation.frame_clouds`, as
  :func:`skslice.evaluation.evaluate_ocid` extracts them.

The table (accuracy, training time, inference time per object) is printed and
written, with the configuration, to the ``--out`` Markdown file.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from skslice.datasets import BENCHMARK_OBJECTS  # the ten objects of the library benchmarks

# Epochs per network: at the full preset each network gets about the same wall-clock
# training budget on two idle cores (~15 min on the synthetic training views: per batch of
# 32 clouds of 256 points, PointNet ~0.07-0.09 s, DGCNN ~0.6 s, SimpleView ~0.19 s).
PRESETS = {
    # few objects, coarse grids: about 2.5 minutes on two idle cores (tested)
    "quick": dict(
        objects=4,
        step=60.0,
        test_step=60.0,
        ocid_step=60.0,
        points=256,
        epochs={"PointNet": 8, "DGCNN": 2, "SimpleView": 4},
        scenes=20,
    ),
    # the quick training views, more epochs, bench_library's held-out grid
    "medium": dict(
        objects=4,
        step=60.0,
        test_step=30.0,
        ocid_step=60.0,
        points=256,
        epochs={"PointNet": 30, "DGCNN": 6, "SimpleView": 15},
        scenes=60,
    ),
    # the library's own defaults (20 degree grid, 12,960 views of the ten objects) and
    # bench_library's held-out grid; about 75 minutes on two idle cores
    "full": dict(
        objects=10,
        step=20.0,
        test_step=30.0,
        ocid_step=20.0,
        points=256,
        epochs={"PointNet": 25, "DGCNN": 4, "SimpleView": 12},
        scenes=400,
    ),
}
#: Hidden-fraction bins of the cluttered-scene test (left-closed, the last one closed).
HIDDEN_BINS = [(0.0, 0.1), (0.1, 0.3), (0.3, 0.5), (0.5, 1.0)]
METHODS = ["PointNet", "DGCNN", "SimpleView", "skslice library"]


def _log(*parts) -> None:
    print(*parts, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------
# torch training and prediction
# ---------------------------------------------------------------------------
def fit_network(name, X, y, classes, cfg):
    """Train baseline ``name`` on clouds X with labels y; returns (model, seconds)."""
    import torch

    from .data import to_arrays
    from .models import MODELS

    torch.manual_seed(cfg["seed"])
    rng = np.random.default_rng(cfg["seed"])
    index = {c: i for i, c in enumerate(classes)}
    target = torch.as_tensor(np.array([index[v] for v in y]), dtype=torch.long)
    model = MODELS[name](len(classes))
    opt = torch.optim.Adam(model.parameters(), lr=cfg["lr"], weight_decay=1e-4)
    epochs, bs = cfg["epochs"][name], cfg["batch_size"]
    steps = epochs * int(np.ceil(len(X) / bs))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg["lr"], total_steps=steps)
    t0 = time.perf_counter()
    model.train()
    for epoch in range(epochs):
        # a fresh draw of points every epoch (the augmentation), plus a little jitter
        pts = torch.from_numpy(to_arrays(X, cfg["n_points"], rng))
        if cfg.get("rotate"):  # a random turn of each view about the optical axis (z)
            a = torch.from_numpy(rng.uniform(0.0, 2 * np.pi, len(X))).float()
            c, s_ = torch.cos(a), torch.sin(a)
            x, y_ = pts[:, :, 0], pts[:, :, 1]
            pts = torch.stack(
                [
                    c[:, None] * x - s_[:, None] * y_,
                    s_[:, None] * x + c[:, None] * y_,
                    pts[:, :, 2],
                ],
                dim=2,
            )
        pts = pts + 0.01 * torch.randn_like(pts)
        order = torch.randperm(len(X))
        total = 0.0
        for s in range(0, len(X), bs):
            b = order[s : s + bs]
            if len(b) < 2:  # batch norm needs two samples
                continue
            opt.zero_grad()
            loss = torch.nn.functional.cross_entropy(model(pts[b]), target[b])
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(b)
        _log(
            f"  {name} epoch {epoch + 1}/{epochs}: loss {total / len(X):.3f} "
            f"({time.perf_counter() - t0:.0f} s)"
        )
    return model, time.perf_counter() - t0


def predict_network(model, X, classes, cfg) -> tuple[np.ndarray, float]:
    """Predicted names of clouds X and seconds per object (sampling included)."""
    import torch

    from .data import to_arrays

    if not X:
        return np.array([], dtype=object), float("nan")
    model.eval()
    t0 = time.perf_counter()
    pts = torch.from_numpy(to_arrays(X, cfg["n_points"], np.random.default_rng(cfg["seed"] + 7)))
    out = []
    with torch.no_grad():
        for s in range(0, len(X), 64):
            out.append(model(pts[s : s + 64]).argmax(dim=1).numpy())
    pred = np.asarray(classes, dtype=object)[np.concatenate(out)]
    return pred, (time.perf_counter() - t0) / len(X)


# ---------------------------------------------------------------------------
# the library
# ---------------------------------------------------------------------------
def fit_library(meshes, cfg):
    from skslice.training import TrainingConfig, train_library

    t0 = time.perf_counter()
    config = TrainingConfig(
        azimuth_step=cfg["step_used"], elevation_step=cfg["step_used"], random_state=cfg["seed"]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe = train_library(meshes, config)
    return pipe, time.perf_counter() - t0


def predict_library(pipe, X) -> tuple[np.ndarray, float]:
    from skslice.evaluation import recognise_clouds

    if not X:
        return np.array([], dtype=object), float("nan")
    t0 = time.perf_counter()
    rows = recognise_clouds(pipe, list(X))
    dt = (time.perf_counter() - t0) / len(X)
    return np.array([r["object"] for r in rows], dtype=object), dt


# ---------------------------------------------------------------------------
# the tests
# ---------------------------------------------------------------------------
def train_all(meshes, cfg, step):
    """Every method trained on the views of ``meshes`` at ``step``: {method: (predict, s)}."""
    from .data import training_views

    t0 = time.perf_counter()
    X, y, tcfg = training_views(
        meshes, azimuth_step=step, elevation_step=step, random_state=cfg["seed"]
    )
    render_s = time.perf_counter() - t0
    classes = sorted(meshes)
    _log(f"  {len(X)} training views of {len(classes)} objects ({render_s:.0f} s to render)")
    fitted = {}
    for name in METHODS[:-1]:
        if name not in cfg["methods"]:
            continue
        model, secs = fit_network(name, X, y, classes, cfg)
        fitted[name] = (lambda Z, m=model: predict_network(m, Z, classes, cfg), secs)
    if "skslice library" in cfg["methods"]:
        _log("  skslice library")
        pipe, secs = fit_library(meshes, dict(cfg, step_used=step))
        # train_library renders the same views itself: count only its fitting
        fitted["skslice library"] = (lambda Z: predict_library(pipe, Z), max(secs - render_s, 0.0))
    return fitted, len(X), render_s, tcfg


def synthetic_tests(cfg, results):
    from skslice.datasets import load_meshes, occlude_views

    from .data import held_out_views

    names = BENCHMARK_OBJECTS[: cfg["objects"]]
    meshes = load_meshes(names)
    _log(f"synthetic: {len(names)} objects, training grid {cfg['step']:g} deg")
    fitted, n_train, render_s, tcfg = train_all(meshes, cfg, cfg["step"])
    Xt, yt = held_out_views(meshes, cfg["test_step"], cfg["test_step"], offset=(10.0, 10.0))
    Xo = occlude_views(Xt, hidden=(0.3, 0.5), random_state=2)
    for method, (predict, secs) in fitted.items():
        p_clean, dt = predict(Xt)
        p_occ, _ = predict(Xo)
        r = results.setdefault(method, {})
        r["clean"] = (float(np.mean(p_clean == yt)), len(yt))
        r["occluded"] = (float(np.mean(p_occ == yt)), len(yt))
        r["train_s"] = secs
        r["infer_ms"] = dt * 1e3
    scenes = scene_tests(cfg, results, meshes, fitted) if cfg["scenes"] else None
    return {
        "objects": names,
        "n_train_views": n_train,
        "render_s": round(render_s, 1),
        "n_test_views": len(yt),
        "training_config": tcfg.to_dict(),
        "scenes": scenes,
    }


def hidden_bins(hidden: np.ndarray) -> np.ndarray:
    """Index into HIDDEN_BINS of each hidden fraction (bins left-closed, the last one closed)."""
    hidden = np.asarray(hidden, dtype=float)
    if ((hidden < 0) | (hidden > 1)).any():
        raise ValueError("hidden fractions must lie in [0, 1]")
    inner = [hi for _, hi in HIDDEN_BINS[:-1]]
    return np.minimum(np.searchsorted(inner, hidden, side="right"), len(HIDDEN_BINS) - 1)


def scene_clouds(meshes, n_scenes: int, seed: int):
    """Object clouds of ``n_scenes`` cluttered scenes: (clouds, names, hidden, info).

    Scenes as ``skslice demo`` makes them (4 to all objects each, sensor noise);
    objects with no visible pixel are left out, and so are objects that
    :func:`skslice.scene.extract_objects` does not return (too few pixels),
    which are counted in ``info``.
    """
    from skslice import DepthNoise
    from skslice.datasets import make_cluttered_scenes
    from skslice.evaluation import scene_instances

    t0 = time.perf_counter()
    scenes = make_cluttered_scenes(
        meshes,
        n_scenes,
        n_objects=(min(4, len(meshes)), len(meshes)),
        random_state=seed,
        noise=DepthNoise(),
    )
    found = scene_instances(scenes)
    extracted = [i for i in found if i.cloud is not None]
    clouds = [i.cloud for i in extracted]
    names = [i.object for i in extracted]
    hidden = [i.hidden_fraction for i in extracted]
    visible, missed = len(found), len(found) - len(extracted)
    info = {
        "scenes": n_scenes,
        "seed": seed,
        "visible_objects": visible,
        "not_extracted": missed,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    return clouds, np.asarray(names, dtype=object), np.asarray(hidden, dtype=float), info


def scene_tests(cfg, results, meshes, fitted):
    """Every fitted method on the objects of synthetic cluttered scenes, by hidden fraction."""
    clouds, truth, hidden, info = scene_clouds(meshes, cfg["scenes"], seed=cfg["seed"] + 11)
    bins = hidden_bins(hidden)
    info["per_bin"] = [int(np.sum(bins == i)) for i in range(len(HIDDEN_BINS))]
    _log(
        f"  scenes: {len(clouds)} objects extracted from {cfg['scenes']} scenes "
        f"(by hidden fraction: {info['per_bin']}, {info['not_extracted']} not extracted)"
    )
    for method, (predict, _) in fitted.items():
        pred, _ = predict(clouds)
        ok = pred == truth
        r = results.setdefault(method, {})
        r["scenes"] = (float(np.mean(ok)), len(ok))
        r["scenes_by_hidden"] = [
            (
                float(np.mean(ok[bins == i])) if np.any(bins == i) else float("nan"),
                int(np.sum(bins == i)),
            )
            for i in range(len(HIDDEN_BINS))
        ]
    return info


def ocid_tests(cfg, results, root: Path):
    from skslice.datasets import load_meshes, mesh_names
    from skslice.evaluation import UNMESHED_OBJECTS, frame_clouds, ocid_sequences

    available = set(mesh_names())
    sequences = ocid_sequences(root, root / "annotations.tsv")
    info = []
    totals = {m: [0, 0] for m in METHODS}
    train_s = {m: 0.0 for m in METHODS}
    for seq, frames in sequences.items():
        rel = seq.relative_to(root).as_posix()
        names = sorted({n for f in frames for n in f.objects.values()})
        meshed = [n for n in names if n in available]
        if len(meshed) < 2:
            info.append({"sequence": rel, "skipped": f"{len(meshed)} object(s) with a mesh"})
            continue
        _log(f"OCID {rel}: {len(meshed)} objects, training grid {cfg['ocid_step']:g} deg")
        fitted, n_train, _, _ = train_all(load_meshes(meshed), cfg, cfg["ocid_step"])
        clouds, truth = [], []
        for frame in frames:
            present = set(frame.instance_ids)
            wanted = {i: o for i, o in frame.objects.items() if i in present and o in available}
            if not wanted:
                continue
            by_id, _ = frame_clouds(frame.depth, frame.labels, ignore=frame.ignore)
            for i, o in sorted(wanted.items()):
                if i in by_id:
                    clouds.append(by_id[i])
                    truth.append(o)
                else:  # not extracted: counted as wrong for every method
                    clouds.append(None)
                    truth.append(o)
        keep = [c for c in clouds if c is not None]
        truth = np.asarray(truth, dtype=object)
        mask = np.array([c is not None for c in clouds])
        for method, (predict, secs) in fitted.items():
            pred = np.full(len(truth), None, dtype=object)
            p, _ = predict(keep)
            pred[mask] = p
            totals[method][0] += int(np.sum(pred == truth))
            totals[method][1] += len(truth)
            train_s[method] += secs
        info.append(
            {
                "sequence": rel,
                "objects": meshed,
                "n_train_views": n_train,
                "instances": len(truth),
                "not_extracted": int((~mask).sum()),
                "skipped_unmeshed": sorted(set(names) - set(meshed) & set(UNMESHED_OBJECTS)),
            }
        )
    for m in cfg["methods"]:
        k, n = totals[m]
        results.setdefault(m, {})["ocid"] = (k / n if n else float("nan"), n)
        results[m]["ocid_train_s"] = train_s[m]
    return info


# ---------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------
TESTS = [
    ("clean", "held-out views"),
    ("occluded", "held-out, 30-50 % hidden"),
    ("scenes", "cluttered scenes"),
    ("ocid", "OCID frames"),
]


def _cell(acc_n) -> str:
    acc, n = acc_n
    return "-" if not n else f"{100 * acc:.1f} % (n={n})"


def table(results) -> str:
    head = (
        "| method | "
        + " | ".join(t for _, t in TESTS)
        + " | training s (synthetic) | training s (OCID) | inference ms/object |"
    )
    lines = [head, "|" + "---|" * (len(TESTS) + 4)]
    for m in METHODS:
        r = results.get(m, {})
        cells = [_cell(r[key]) if key in r else "-" for key, _ in TESTS]
        cells += [
            f"{r['train_s']:.0f}" if "train_s" in r else "-",
            f"{r['ocid_train_s']:.0f}" if "ocid_train_s" in r else "-",
            f"{r['infer_ms']:.1f}" if "infer_ms" in r else "-",
        ]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _bin_title(i: int) -> str:
    lo, hi = HIDDEN_BINS[i]
    return f"{100 * lo:.0f}-{100 * hi:.0f} % hidden"


def hidden_table(results) -> str:
    """Accuracy on the cluttered scenes by hidden fraction (empty when not run)."""
    if not any("scenes_by_hidden" in results.get(m, {}) for m in METHODS):
        return ""
    head = "| method | " + " | ".join(_bin_title(i) for i in range(len(HIDDEN_BINS))) + " |"
    lines = [head, "|" + "---|" * (len(HIDDEN_BINS) + 1)]
    for m in METHODS:
        by = results.get(m, {}).get("scenes_by_hidden")
        cells = [_cell(c) for c in by] if by else ["-"] * len(HIDDEN_BINS)
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def findings(results) -> list[str]:
    ours = results.get("skslice library", {})
    compared = [(key, title, (lambda r, k=key: r.get(k))) for key, title in TESTS]
    compared += [
        (
            f"bin{i}",
            f"cluttered scenes, {_bin_title(i)}",
            (lambda r, i=i: r["scenes_by_hidden"][i] if "scenes_by_hidden" in r else None),
        )
        for i in range(len(HIDDEN_BINS))
    ]
    out = []
    for _, title, get in compared:
        mine = get(ours)
        if not mine or not mine[1]:
            continue
        for m in METHODS[:-1]:
            theirs = get(results.get(m, {}))
            if theirs and theirs[1] and theirs[0] > mine[0]:
                out.append(
                    f"**{m} beats the skslice library on {title}: "
                    f"{100 * theirs[0]:.1f} % against {100 * mine[0]:.1f} % "
                    f"(n={theirs[1]}).**"
                )
    if not out:
        out.append(
            "No baseline beats the skslice library on the accuracy of any test of this run."
        )
    for key, what in (
        ("infer_ms", "inference time per object"),
        ("train_s", "training time (synthetic)"),
    ):
        if key not in ours:
            continue
        for m in METHODS[:-1]:
            theirs = results.get(m, {}).get(key)
            if theirs is not None and theirs < ours[key]:
                unit = "ms" if key == "infer_ms" else "s"
                out.append(
                    f"**{m} beats the skslice library on {what}: {theirs:.1f} {unit} "
                    f"against {ours[key]:.1f} {unit}.**"
                )
    return out


CAVEATS = [
    "- The networks are small versions of the papers' (widths in "
    "`benchmarks/baselines/models.py`), trained from scratch with Adam (one-cycle learning "
    "rate, peak 1e-3, weight decay 1e-4, batch 32) for the epochs in the configuration below, "
    "a fresh draw of points every epoch and 1 cm-scale jitter as the only augmentation; the "
    "papers train for 200-250 epochs on ModelNet40. The epochs give each network about the "
    "same wall-clock budget on this machine (DGCNN's step costs ~7 PointNet steps), so this "
    "compares the methods at a training budget of minutes on two CPU cores, not at their best.",
    "- The library's training time is `train_library`'s total minus the time to render the "
    "views (it renders them itself, the same views); the baselines' is their training loop.",
    "- Cluttered scenes: `make_cluttered_scenes` of the synthetic test's objects (OCID-like "
    "camera, `DepthNoise()`), clouds from `extract_objects` (objects it does not return are "
    "left out, for every method alike); the hidden fraction is the scenes' ground truth "
    "(`1 - visible / alone` pixels, the image border counting as hidden).",
    "- OCID: the frames bundled in `../shared/data/ocid` (one sequence); the paper's Table I "
    "averages nine sequences (slicing + SVM 66.0 %, DGCNN 43.0 %, SimpleView 51.6 %).",
]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_const", const="quick", dest="preset")
    g.add_argument("--medium", action="store_const", const="medium", dest="preset")
    g.add_argument("--full", action="store_const", const="full", dest="preset", help="the default")
    ap.add_argument("--objects", type=int, help="how many of the ten objects (synthetic tests)")
    ap.add_argument("--step", type=float, help="training viewpoint grid step, degrees")
    ap.add_argument("--test-step", type=float, help="held-out grid step, degrees")
    ap.add_argument("--ocid-step", type=float, help="training grid step for OCID sequences")
    ap.add_argument("--epochs", type=int, help="training epochs of every network")
    ap.add_argument("--scenes", type=int, help="cluttered scenes (0: no scene test)")
    ap.add_argument("--points", type=int, help="points per cloud (baselines)")
    ap.add_argument(
        "--methods",
        nargs="+",
        choices=["PointNet", "DGCNN", "SimpleView", "library"],
        help="run only these methods (default: all four)",
    )
    ap.add_argument(
        "--rotate",
        action="store_true",
        help="augment the networks' training views with random turns about the optical axis",
    )
    ap.add_argument("--threads", type=int, default=2, help="torch threads")
    ap.add_argument(
        "--ocid-root",
        default=None,
        help="OCID-layout folder with annotations.tsv (default: "
        "$SKSLICE_SHARED_DATA/ocid, else ../shared/data/ocid)",
    )
    ap.add_argument("--no-ocid", action="store_true")
    ap.add_argument("--out", default="benchmarks/results/baselines.md")
    args = ap.parse_args(argv)
    if any(m != "library" for m in (args.methods or METHODS)):
        try:
            import torch
        except ImportError:
            print("the networks need torch: pip install -e .[baselines]", file=sys.stderr)
            return 1
        torch.set_num_threads(args.threads)
    preset = args.preset or "full"
    cfg = dict(PRESETS[preset])
    for key in ("objects", "step", "test_step", "ocid_step", "points", "scenes"):
        if getattr(args, key) is not None:
            cfg[key] = getattr(args, key)
    cfg["rotate"] = bool(args.rotate)
    cfg["methods"] = [
        ("skslice library" if m == "library" else m) for m in (args.methods or METHODS)
    ]
    if args.epochs is not None:
        cfg["epochs"] = {m: args.epochs for m in cfg["epochs"]}
    if not 2 <= cfg["objects"] <= len(BENCHMARK_OBJECTS):
        ap.error(f"--objects must be between 2 and {len(BENCHMARK_OBJECTS)}")
    cfg.update(n_points=cfg.pop("points"), seed=0, lr=1e-3, batch_size=32, threads=args.threads)
    repo = Path(__file__).resolve().parents[2]
    shared = Path(os.environ.get("SKSLICE_SHARED_DATA") or repo.parent / "shared" / "data")
    root = Path(args.ocid_root) if args.ocid_root else shared / "ocid"

    t_start = time.perf_counter()
    results: dict = {}
    synth = synthetic_tests(cfg, results)
    _log(table(results))  # the synthetic results, before the longer OCID part
    ocid = None
    if not args.no_ocid and (root / "annotations.tsv").is_file():
        ocid = ocid_tests(cfg, results, root)
    elif not args.no_ocid:
        _log(f"no OCID data at {root}: OCID test skipped")
    total = time.perf_counter() - t_start

    tab = table(results)
    print(tab)
    by_hidden = hidden_table(results)
    if by_hidden:
        print(by_hidden)
    notes = findings(results)
    for n in notes:
        print(n)
    config = {
        "preset": preset,
        **cfg,
        "synthetic": synth,
        "ocid": ocid,
        "ocid_root": str(root),
        "seconds": round(total, 1),
        "torch": sys.modules["torch"].__version__ if "torch" in sys.modules else None,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {args.threads} torch threads",
    }
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        flag = "" if preset == "full" else " --" + preset
        text = [
            f"# Baselines against the skslice library ({preset} configuration)",
            "",
            f"Produced by `python -m benchmarks.baselines.run{flag}` "
            f"in {total / 60:.1f} min. Accuracy with the number of test objects; training time "
            "excludes rendering the training views (shared by all methods); inference time "
            "per object on the held-out views, from the object cloud (sampling and "
            "normalisation, or the descriptor, included).",
            "",
            tab,
            "",
            *(["## Cluttered scenes by hidden fraction", "", by_hidden, ""] if by_hidden else []),
            "## Findings",
            "",
            *notes,
            "",
            "## Caveats",
            "",
            *CAVEATS,
            "",
            "## Configuration",
            "",
            "```json",
            json.dumps(config, indent=2, default=str),
            "```",
            "",
        ]
        out.write_text("\n".join(text))
        _log(f"written {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
