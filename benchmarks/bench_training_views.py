r"""Which training views? The viewpoint grid against table-top frames, with a sensor model.

One table, one run. For each training configuration (:class:`skslice.training.TrainingConfig`
fields), the library's accuracy on

- held-out synthetic views (``render_view`` at the 30 degree grid offset by 10 degrees, no noise);
- objects of synthetic cluttered scenes (``make_cluttered_scenes`` of the same objects, clouds
  by ``extract_objects``), by hidden fraction, three times: with ``DepthNoise()``, through the
  fitted ``SensorModel(far_erosion=0)`` and through ``SensorModel(far_erosion=0.78)`` (the
  scenes that look like the real camera's frames, without and with the far rim's erosion);
- the real dev OCID frames, per sequence, in both protocols: a library of the sequence's
  annotated objects that have a mesh, and one library of all the objects;

with the time to render the training views, describe them and fit the library of all objects.

The library of a sequence is fit on the views of its objects taken from the training set of all
objects (the same views a library of those objects alone gets, up to the random cuts of
``occlude_views``): the descriptor stages before the persistence image are computed once.

Run (heavy: about 6-8 minutes per configuration with the 25 bundled objects on two cores)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_training_views \
        --out benchmarks/results/training_views.md

``--objects 6 --scenes 40 --configs grid table`` for a quick look. ``--seeds 1 2`` runs every
configuration once per training seed (``random_state``: the noise, the mixed set's draw, the
occluded cuts, the focal jitter) and adds a table of the mean and min-max over the seeds of
every column; ``--tests-cache FILE`` keeps the tests (deterministic) between runs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

from skslice import (
    DepthNoise,
    Intrinsics,
    SensorModel,
    render_view,
    slicing_pipeline,
    viewpoint_grid,
)
from skslice.datasets import BUNDLED_MESHES, load_meshes, make_cluttered_scenes, read_ocid
from skslice.scene import extract_objects
from skslice.training import TrainingConfig, training_set

ROOT = Path(__file__).resolve().parents[1]
#: The real dev frames: ``$SKSLICE_SHARED_DATA/ocid``, else ``shared/data/ocid`` beside the
#: repository or one level further up.
_NEAR = [p / "shared" / "data" / "ocid" for p in (ROOT.parent, ROOT.parents[1])]
OCID = (
    Path(os.environ["SKSLICE_SHARED_DATA"]) / "ocid"
    if "SKSLICE_SHARED_DATA" in os.environ
    else next((p for p in _NEAR if p.is_dir()), _NEAR[0])
)

#: The sensor model the configurations "+ model" train with: the fit to the dev frames without
#: the far rim's erosion (the bundled default up to 0.2.0).
MODEL = SensorModel(far_erosion=0.0)

#: The same with the far erosion fitted on the dev frames (``SensorModel(far_erosion=1).fit``).
FAR_MODEL = SensorModel(far_erosion=0.78)

#: The far erosion with the table band fitted through it (3.8 mm against 4.1 mm).
FAR_BAND_MODEL = SensorModel(far_erosion=0.78, table_band=0.0038)

#: name -> training configuration fields.
CONFIGS = {
    "grid": {"views": "grid"},
    "grid+model": {"views": "grid", "noise": MODEL, "noise_fraction": 1.0},
    "table+model": {"views": "table", "noise": MODEL},
    "table+occluders+model": {"views": "table+occluders", "noise": MODEL},
    "table+occluders+model+focal": {
        "views": "table+occluders",
        "noise": MODEL,
        "focal_jitter": 0.03,
    },
    "grid+mixed-model": {"views": "grid", "noise": MODEL, "noise_fraction": 0.5},
    "grid+wide-cut": {"views": "grid", "occluded_hidden": (0.2, 0.8)},
    "grid+mixed-model+wide-cut": {
        "views": "grid",
        "noise": MODEL,
        "noise_fraction": 0.5,
        "occluded_hidden": (0.2, 0.8),
    },
    "grid+2-copies": {"views": "grid", "occluded_copies": 2},
    # the exact grid and n_views modelled table views per mesh
    "grid+table-model-54": {
        "views": "grid+table",
        "noise": MODEL,
        "noise_fraction": 0.0,
        "n_views": 54,
    },
    "grid+table-model-108": {
        "views": "grid+table",
        "noise": MODEL,
        "noise_fraction": 0.0,
        "n_views": 108,
    },
    # the same through the model with the far rim's erosion, and with the band fitted through it
    "grid+table-far-model-108": {
        "views": "grid+table",
        "noise": FAR_MODEL,
        "noise_fraction": 0.0,
        "n_views": 108,
    },
    "grid+table-far-band-model-108": {
        "views": "grid+table",
        "noise": FAR_BAND_MODEL,
        "noise_fraction": 0.0,
        "n_views": 108,
    },
    # measured at a58d1a2, where focal_jitter acted on the table views only (since c3e4ac4 it
    # jitters the grid part too)
    "grid+table+occluders-model-54+focal": {
        "views": "grid+table+occluders",
        "noise": MODEL,
        "noise_fraction": 0.0,
        "n_views": 54,
        "focal_jitter": 0.03,
    },
    "grid+focal": {"views": "grid", "focal_jitter": 0.03},
    "grid+focal-0.05": {"views": "grid", "focal_jitter": 0.05},
}

#: The noise models of the two scene test sets.
SCENE_NOISE = {"scenes": DepthNoise(), "scenes_model": MODEL, "scenes_far": FAR_MODEL}

#: Column labels of the scene test sets.
SCENE_LABELS = {
    "scenes": "scenes",
    "scenes_model": "model scenes",
    "scenes_far": "far-model scenes",
}

#: Focal-length scales the real frames are also read with (per-sequence protocol).
FOCAL_SHIFTS = (0.97, 1.03)

#: Hidden-fraction bins of the scene column (left-closed; the last one closed).
HIDDEN_BINS = ((0.0, 0.1), (0.1, 0.3), (0.3, 0.5), (0.5, 1.0))


def _log(*parts) -> None:
    print(time.strftime("%H:%M:%S"), *parts, flush=True)


def held_out(meshes) -> tuple[list, np.ndarray]:
    X, y = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(30, 30, offset=(10, 10)):
            X.append(render_view(mesh, az, el, name=name))
            y.append(name)
    return X, np.asarray(y)


def scene_objects(meshes, n_scenes: int, seed: int = 11, noise=None):
    """Clouds, names and hidden fractions of the objects extracted from synthetic scenes."""
    scenes = make_cluttered_scenes(
        meshes,
        n_scenes,
        n_objects=(4, min(10, len(meshes))),
        random_state=seed,
        noise=DepthNoise() if noise is None else noise,
    )
    X, y, hidden = [], [], []
    for scene in scenes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = {
                c.instance_id: c
                for c in extract_objects(
                    scene.depth, scene.labels, scene.intrinsics, ignore=scene.ignore
                )
            }
        for obj in scene.objects:
            if obj.label_id in found:
                X.append(found[obj.label_id])
                y.append(obj.name)
                hidden.append(obj.hidden_fraction)
    return X, np.asarray(y), np.asarray(hidden)


def real_objects(available, focal_scale: float = 1.0) -> dict:
    """Per sequence: (clouds or None when not extracted, names) of annotated meshed instances.

    ``focal_scale`` scales OCID's assumed focal length (the clouds shrink across the optical
    axis by that factor): the sensitivity to the focal length OCID does not give.
    """
    K0 = Intrinsics.ocid()
    K = Intrinsics(K0.fx * focal_scale, K0.fy * focal_scale, K0.cx, K0.cy, K0.width, K0.height)
    out: dict = {}
    for frame in read_ocid(OCID):
        seq = frame.sequence.relative_to(OCID).as_posix()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = {
                c.instance_id: c
                for c in extract_objects(frame.depth, frame.labels, K, ignore=frame.ignore)
            }
        X, y = out.setdefault(seq, ([], []))
        for i, name in sorted(frame.objects.items()):
            if name in available and i in frame.instance_ids:
                X.append(found.get(i))
                y.append(name)
    return {k: (X, np.asarray(y)) for k, (X, y) in out.items()}


def _predict(head, tail, X) -> np.ndarray:
    """Predictions, with None for clouds that were not extracted (counted wrong)."""
    keep = [i for i, c in enumerate(X) if c is not None]
    pred = np.full(len(X), None, dtype=object)
    if keep:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pred[keep] = tail.predict(head.transform([X[i] for i in keep]))
    return pred


def run_config(name, options, meshes, tests, n_jobs, seed=None) -> dict:
    if seed is not None:
        options = {**options, "random_state": seed}
    cfg = TrainingConfig(**options)
    pipe = slicing_pipeline(n_jobs=n_jobs)
    head = pipe[:3]  # view normalisation, slices, diagrams: no fitted state
    t0 = time.perf_counter()
    X, y = training_set(meshes, cfg, n_jobs=n_jobs)
    t_render = time.perf_counter() - t0
    _log(f"{name}: {len(X)} training views rendered in {t_render:.0f} s")
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        D = head.fit_transform(X)
    t_head = time.perf_counter() - t0
    _log(f"{name}: diagrams in {t_head:.0f} s")
    row = {
        "config": name,
        "seed": cfg.random_state,
        "commit": _commit(),
        "started": time.strftime("%Y-%m-%d %H:%M"),
        "options": {k: repr(v) for k, v in options.items()},
        "n_train": len(X),
        "render_s": round(t_render, 1),
    }
    libraries = {"all": sorted(meshes)}
    for seq, (_, names) in tests["real"].items():
        libraries[seq] = sorted(set(names))
    for lib_name, objects in libraries.items():
        sel = np.isin(y, objects)
        tail = slicing_pipeline(n_jobs=n_jobs)[3:]
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tail.fit([D[i] for i in np.nonzero(sel)[0]], y[sel])
        t_fit = time.perf_counter() - t0
        _log(f"{name}: library {lib_name} ({len(objects)} objects) fit in {t_fit:.0f} s")
        if lib_name == "all":
            row["describe_s"] = round(t_head, 1)
            row["fit_s"] = round(t_fit, 1)
            row["train_s"] = round(t_render + t_head + t_fit, 1)
            Xh, yh = tests["held_out"]
            row["held_out"] = _score(_predict(head, tail, Xh), yh)
            for key in SCENE_NOISE:
                Xs, ys, hs = tests[key]
                ps = _predict(head, tail, Xs)
                row[key] = _score(ps, ys)
                bins = np.searchsorted([b[1] for b in HIDDEN_BINS[:-1]], hs, side="right")
                row[f"{key}_by_hidden"] = [
                    _score(ps[bins == b], ys[bins == b]) for b in range(len(HIDDEN_BINS))
                ]
            for seq, (Xr, yr) in tests["real"].items():
                row[f"real_all:{seq}"] = _score(_predict(head, tail, Xr), yr)
        else:
            Xr, yr = tests["real"][lib_name]
            row[f"real_seq:{lib_name}"] = _score(_predict(head, tail, Xr), yr)
            for s in FOCAL_SHIFTS:
                Xf, yf = tests[f"real@{s}"][lib_name]
                k, n = row.get(f"real_seq@{s}", (0, 0))
                k2, n2 = _score(_predict(head, tail, Xf), yf)
                row[f"real_seq@{s}"] = (k + k2, n + n2)
    _log(f"{name}: {json.dumps(row)}")
    return row


def _commit() -> str:
    import subprocess

    try:
        out = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return out.stdout.strip()


def _score(pred, truth) -> tuple[int, int]:
    return int(np.sum(pred == truth)), len(truth)


def _cell(score) -> str:
    k, n = score
    return f"{100 * k / n:.1f} % ({k}/{n})" if n else "-"


def _columns(r, seqs, short) -> list:
    """Return a row's ``(header, score)`` pairs, score ``(k, n)`` or None where not measured."""
    cols = [("held-out views", r.get("held_out"))]
    for key, label in SCENE_LABELS.items():
        by_hidden = r.get(f"{key}_by_hidden", [None] * len(HIDDEN_BINS))
        cols.append((f"{label}, all", r.get(key)))
        cols += [
            (f"{label} {int(a * 100)}-{int(b * 100)} %", sc)
            for (a, b), sc in zip(HIDDEN_BINS, by_hidden)
        ]
    cols += [(f"real {short[s]}, per sequence", r[f"real_seq:{s}"]) for s in seqs]
    cols += [(f"real {short[s]}, all objects", r[f"real_all:{s}"]) for s in seqs]
    cols += [(f"real per sequence, focal x{s:g}", r[f"real_seq@{s}"]) for s in FOCAL_SHIFTS]
    return cols


def _short(tests) -> tuple[list, dict]:
    seqs = list(tests["real"])
    return seqs, {s: s.split("/")[-2] + "/" + s.split("/")[-1] for s in seqs}


def _label(r) -> str:
    return r["config"] if r.get("seeded") is None else f"{r['config']} (seed {r['seed']})"


def table(rows, tests) -> str:
    seqs, short = _short(tests)
    head = ["training views"] + [h for h, _ in _columns(rows[0], seqs, short)]
    head += ["train s (all objects)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [_label(r)] + [_cell(sc) if sc else "-" for _, sc in _columns(r, seqs, short)]
        cells += [
            f"{r['train_s']:.0f} ({r['render_s']:.0f} + {r['describe_s']:.0f} + {r['fit_s']:.0f})"
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def spread_table(rows, tests) -> str:
    """Return, per configuration, the mean and min-max over its seeds of every column.

    A cell reads ``mean % [min-max of the counts]/n``; rows of one configuration with
    the same seed are counted once (the last).
    """
    seqs, short = _short(tests)
    groups: dict = {}
    for r in rows:
        groups.setdefault(r["config"], {})[r.get("seed", 0)] = r
    head = ["training views", "seeds"] + [h for h, _ in _columns(rows[0], seqs, short)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, by_seed in groups.items():
        cols = [_columns(r, seqs, short) for r in by_seed.values()]
        cells = [name, " ".join(str(s) for s in sorted(by_seed))]
        for j in range(len(cols[0])):
            scores = [c[j][1] for c in cols if c[j][1] and c[j][1][1]]
            if not scores:
                cells.append("-")
                continue
            k = np.array([sc[0] for sc in scores])
            n = scores[0][1]
            cells.append(f"{100 * k.mean() / n:.1f} % [{k.min()}-{k.max()}]/{n}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--objects",
        type=int,
        default=len(BUNDLED_MESHES),
        help="the first N bundled objects plus those of the real frames",
    )
    ap.add_argument("--scenes", type=int, default=300)
    ap.add_argument(
        "--configs",
        nargs="*",
        default=list(CONFIGS),
        choices=list(CONFIGS),
        help="the configurations to run (none: only tabulate the --previous rows)",
    )
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument(
        "--step",
        type=float,
        default=None,
        help="grid step of every configuration (default: the configuration's)",
    )
    ap.add_argument(
        "--n-views",
        type=int,
        default=None,
        help="table views per mesh (default: the configuration's)",
    )
    ap.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="run every configuration once per training seed (random_state)",
    )
    ap.add_argument(
        "--tests-cache",
        type=Path,
        default=None,
        help="pickle of the tests: read when it exists, else written",
    )
    ap.add_argument("--out", type=Path, default=None, help="write the table (markdown) here")
    ap.add_argument(
        "--previous",
        type=Path,
        nargs="*",
        default=[],
        help="JSON rows of earlier runs with the same tests, put first in the table",
    )
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    real_names = set()
    for frame in read_ocid(OCID):
        real_names |= set(frame.objects.values())
    names = [
        n for n in BUNDLED_MESHES if n in list(BUNDLED_MESHES)[: args.objects] or n in real_names
    ]
    meshes = load_meshes(names)
    tests = _tests(meshes, args)
    _log(
        f"tests: {len(tests['held_out'][1])} held-out views, "
        + ", ".join(f"{len(tests[k][1])} {k}" for k in SCENE_NOISE)
        + f" objects of {args.scenes} scenes each, real: "
        + ", ".join(f"{k} {len(v[1])}" for k, v in tests["real"].items())
    )
    size = {}
    if args.step is not None:
        size.update(azimuth_step=args.step, elevation_step=args.step)
    if args.n_views is not None:
        size["n_views"] = args.n_views
    rows = [r for path in args.previous for r in json.loads(path.read_text())]
    for c in args.configs:
        for seed in args.seeds or [None]:
            row = run_config(c, {**CONFIGS[c], **size}, meshes, tests, args.n_jobs, seed)
            row["seeded"] = seed
            rows.append(row)
            _write(args, rows, tests, meshes, t_start)
    if not args.configs:
        _write(args, rows, tests, meshes, t_start)
    print(table(rows, tests))
    if any(r.get("seeded") is not None for r in rows):
        print(spread_table(rows, tests))


def _tests(meshes, args) -> dict:
    """Return the test sets (read from ``args.tests_cache`` when it holds them)."""
    import pickle

    key = (sorted(meshes), args.scenes, FOCAL_SHIFTS, tuple(SCENE_NOISE))
    if args.tests_cache is not None and args.tests_cache.exists():
        cached = pickle.loads(args.tests_cache.read_bytes())
        if cached["key"] == key:
            _log(f"tests read from {args.tests_cache}")
            return cached["tests"]
    _log(f"{len(meshes)} objects; building the tests")
    tests = {"held_out": held_out(meshes), "real": real_objects(set(meshes))}
    for name, noise in SCENE_NOISE.items():
        tests[name] = scene_objects(meshes, args.scenes, noise=noise)
    for s in FOCAL_SHIFTS:
        tests[f"real@{s}"] = real_objects(set(meshes), s)
    if args.tests_cache is not None:
        args.tests_cache.write_bytes(pickle.dumps({"key": key, "tests": tests}))
    return tests


def _write(args, rows, tests, meshes, t_start) -> None:
    """Return the table so far (markdown) and the rows (JSON), after every configuration."""
    text = table(rows, tests)
    total = (time.perf_counter() - t_start) / 60
    if args.out is not None:
        cfgs = "\n".join(
            f"- `{r['config']}`: `TrainingConfig("
            + ", ".join(f"{k}={v}" for k, v in r["options"].items())
            + f")` (code {r.get('commit', '?')}, started {r.get('started', '?')})"
            for r in rows
        )
        args.out.write_text(
            "# Training views: grid against table-top frames\n\n"
            f"Produced by `python -m benchmarks.bench_training_views` ({len(meshes)} objects, "
            f"{args.scenes} scenes, {args.n_jobs} jobs; this run {total:.1f} min).\n\n"
            f"{cfgs}\n\n{text}\n\n"
            "Train s: render + describe + fit, for the library of all objects.\n"
            + (
                "\nOver the seeds (mean, [min-max] of the counts):\n\n"
                f"{spread_table(rows, tests)}\n"
                if any(r.get("seeded") is not None for r in rows)
                else ""
            )
        )
        args.out.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
