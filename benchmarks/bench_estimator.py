r"""Which boosted-trees settings? Accuracy and fit time of the library's classifier.

One run, one table. The training views of ``skslice train`` (the default
:class:`skslice.training.TrainingConfig`) of the 25 bundled objects are rendered and turned
into diagrams once; for each setting of ``HistGradientBoostingClassifier`` the library
(persistence images, slice PCA, one model per slice count, calibration) is fitted on them and
scored, as in ``benchmarks/bench_training_views.py``, on

- held-out synthetic views (30 degree grid offset by 10 degrees, no noise);
- the objects of synthetic cluttered scenes (``DepthNoise()``), by hidden fraction;
- the real dev OCID frames, per sequence, in both protocols (a library of the sequence's
  meshed objects; one library of all objects), and with the focal length scaled by 0.97
  and 1.03 (per-sequence protocol);

with the wall time of fitting the library of all objects (``--n-jobs`` workers).

Run (heavy: about 3 minutes per setting on two cores, plus the tests)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_estimator \
        --out benchmarks/results/estimator.md
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier

from benchmarks.bench_training_views import (
    FOCAL_SHIFTS,
    HIDDEN_BINS,
    OCID,
    _cell,
    _commit,
    _log,
    _score,
    held_out,
    real_objects,
    scene_objects,
)
from skslice import slicing_pipeline
from skslice.datasets import BUNDLED_MESHES, load_meshes, read_ocid
from skslice.training import TrainingConfig, training_groups, training_set

#: name -> HistGradientBoostingClassifier parameters (random_state=0 and the others'
#: defaults: early stopping on 10 % of the views above 10,000 views).
SETTINGS = {
    "100 iterations, 255 bins (before)": {"max_iter": 100},
    "100 iterations, 63 bins": {"max_iter": 100, "max_bins": 63},
    "60 iterations, 63 bins": {"max_iter": 60, "max_bins": 63},
    "lr 0.2": {"max_iter": 100, "learning_rate": 0.2},
}


def _described(head, X) -> list:
    """Return the diagrams of the clouds, None where a cloud was not extracted."""
    keep = [i for i, c in enumerate(X) if c is not None]
    out = [None] * len(X)
    if keep:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i, d in zip(keep, head.transform([X[i] for i in keep])):
                out[i] = d
    return out


def _predict(tail, D) -> np.ndarray:
    keep = [i for i, d in enumerate(D) if d is not None]
    pred = np.full(len(D), None, dtype=object)
    if keep:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pred[keep] = tail.predict([D[i] for i in keep])
    return pred


def _fit_tail(params, D, y, groups, n_jobs):
    est = HistGradientBoostingClassifier(random_state=0, **params)
    tail = slicing_pipeline(n_jobs=n_jobs, library__estimator=est)[3:]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tail.fit(D, y, library__groups=groups)
    return tail, time.perf_counter() - t0


def run_setting(name, params, train, tests, n_jobs) -> dict:
    """Fit the libraries of one setting on the described training views and score them."""
    D, y, groups = train
    row = {"setting": name, "params": params, "commit": _commit(), "n_train": len(D)}
    tail, row["fit_s"] = _fit_tail(params, D, y, groups, n_jobs)
    _log(f"{name}: library of all objects fit in {row['fit_s']:.0f} s")
    row["n_iter"] = [int(getattr(e, "n_iter_", 0)) for e in tail[-1].estimators_.values()]
    row["held_out"] = _score(_predict(tail, tests["held_out"][0]), tests["held_out"][1])
    Ds, ys, hs = tests["scenes"]
    ps = _predict(tail, Ds)
    row["scenes"] = _score(ps, ys)
    bins = np.searchsorted([b[1] for b in HIDDEN_BINS[:-1]], hs, side="right")
    row["scenes_by_hidden"] = [
        _score(ps[bins == b], ys[bins == b]) for b in range(len(HIDDEN_BINS))
    ]
    for seq, (Dr, yr) in tests["real"].items():
        row[f"real_all:{seq}"] = _score(_predict(tail, Dr), yr)
    for seq, (_, yr) in tests["real"].items():
        sel = np.isin(y, sorted(set(yr)))
        rows = np.flatnonzero(sel)
        tail_s, _ = _fit_tail(params, [D[i] for i in rows], y[sel], groups[sel], n_jobs)
        row[f"real_seq:{seq}"] = _score(_predict(tail_s, tests["real"][seq][0]), yr)
        k = n = 0
        for s in FOCAL_SHIFTS:
            Df, yf = tests[f"real@{s}"][seq]
            k2, n2 = _score(_predict(tail_s, Df), yf)
            k, n = k + k2, n + n2
        row[f"real_seq@shifted:{seq}"] = (k, n)
    _log(f"{name}: {json.dumps(row)}")
    return row


def table(rows, tests) -> str:
    seqs = list(tests["real"])
    short = {s: "/".join(s.split("/")[-2:]) for s in seqs}
    head = ["HistGradientBoosting", "held-out views", "scenes, all"]
    head += [f"scenes {int(a * 100)}-{int(b * 100)} %" for a, b in HIDDEN_BINS]
    head += [f"real {short[s]}, per sequence" for s in seqs]
    head += [f"real {short[s]}, all objects" for s in seqs]
    head += [f"real {short[s]}, per sequence, focal x0.97 and x1.03" for s in seqs]
    head += ["fit s (all objects)", "iterations (per slice count)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["setting"], _cell(r["held_out"]), _cell(r["scenes"])]
        cells += [_cell(s) for s in r["scenes_by_hidden"]]
        cells += [_cell(r[f"real_seq:{s}"]) for s in seqs]
        cells += [_cell(r[f"real_all:{s}"]) for s in seqs]
        cells += [_cell(r[f"real_seq@shifted:{s}"]) for s in seqs]
        cells += [f"{r['fit_s']:.0f}", " ".join(str(n) for n in r["n_iter"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _tests(meshes, n_scenes: int, head) -> dict:
    tests = {}
    X, y = held_out(meshes)
    tests["held_out"] = (_described(head, X), y)
    Xs, ys, hs = scene_objects(meshes, n_scenes)
    tests["scenes"] = (_described(head, Xs), ys, hs)
    for key, scale in [("real", 1.0)] + [(f"real@{s}", s) for s in FOCAL_SHIFTS]:
        tests[key] = {
            seq: (_described(head, Xr), yr)
            for seq, (Xr, yr) in real_objects(set(meshes), scale).items()
        }
    return tests


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", type=int, default=len(BUNDLED_MESHES))
    ap.add_argument("--scenes", type=int, default=300)
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--step", type=float, default=None, help="grid step of the training views")
    ap.add_argument("--out", type=Path, default=None, help="write the table (markdown) here")
    args = ap.parse_args(argv)
    real_names = set()
    for frame in read_ocid(OCID):
        real_names |= set(frame.objects.values())
    first = list(BUNDLED_MESHES)[: args.objects]
    meshes = load_meshes([n for n in BUNDLED_MESHES if n in first or n in real_names])
    head = slicing_pipeline(n_jobs=args.n_jobs)[:3]  # no fitted state
    cfg = TrainingConfig()
    if args.step is not None:
        cfg = cfg.replace(azimuth_step=args.step, elevation_step=args.step)
    X, y = training_set(meshes, cfg, n_jobs=args.n_jobs)
    groups = training_groups(len(X), cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        D = head.fit_transform(X)
    del X
    _log(f"{len(meshes)} objects, {len(D)} training views described; building the tests")
    tests = _tests(meshes, args.scenes, head)
    _log(
        f"tests: {len(tests['held_out'][1])} held-out views, {len(tests['scenes'][1])} scene "
        "objects, real: " + ", ".join(f"{k} {len(v[1])}" for k, v in tests["real"].items())
    )
    rows = []
    for name in args.settings:
        rows.append(run_setting(name, SETTINGS[name], (D, y, groups), tests, args.n_jobs))
        text = table(rows, tests)
        if args.out is not None:
            args.out.write_text(text + "\n")
            args.out.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    print(table(rows, tests))


if __name__ == "__main__":
    main()
