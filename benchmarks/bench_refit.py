r"""The library's models refitted on every training view after calibration, or not.

The library that :func:`skslice.training.train_library` fits holds 20 % of the viewpoints of
every object out (``calibration_fraction``; a viewpoint with its mirrorings and occluded
copies, :func:`~skslice.training.training_groups`) to take the answer's temperature and the
automatic unknown thresholds. ``ObjectUnityLibrary(refit=True)`` then refits the models on
every view; ``refit=False`` leaves those viewpoints out of the models. This fits both on the
same descriptors of the default training set (``TrainingConfig()``, the 25 bundled objects),
with the groups and view kinds ``train_library`` passes, and answers 1,800 other views (the
30 degree grid offset by 10 degrees, whole and exact: ``bench_training_views.held_out``):
right answers, expected calibration error (10 bins), wrong answers with probability >= 0.9,
views answered unknown at ``unknown_threshold="auto"``, the temperature and thresholds, and
the time of each fit. One run.

Run (heavy: about 5 minutes for the descriptors, then the two fits, on two cores)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_refit --cache /tmp/refit.joblib

``--cache FILE`` keeps the descriptors (joblib) between runs; ``--folds 5`` adds a library
whose temperature and thresholds are cross-fitted over 5 folds of the viewpoints
(``calibration_folds=5``), its models fitted on every view.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import joblib
import numpy as np

from benchmarks.bench_training_views import held_out
from skslice import expected_calibration_error, slicing_pipeline
from skslice.datasets import load_meshes, mesh_names
from skslice.training import TrainingConfig, training_groups, training_set, training_view_kinds


def descriptors(n_jobs: int) -> dict:
    """Return the training views' and the held-out views' diagrams, labels, groups and kinds."""
    meshes = load_meshes(mesh_names())
    cfg = TrainingConfig()
    X, y = training_set(meshes, cfg, n_jobs=n_jobs)
    head = slicing_pipeline(n_jobs=n_jobs)[:3]
    D = head.fit_transform(X)
    del X
    Xt, yt = held_out(meshes)
    return {
        "D": D,
        "y": y,
        "Dt": head.transform(Xt),
        "yt": yt,
        "g": training_groups(len(y), cfg),
        "k": training_view_kinds(len(y), cfg),
    }


def measure(d: dict, refit: bool, n_jobs: int, folds: int | None = None) -> dict:
    """Fit the image and library steps with ``refit`` (and ``calibration_folds=folds``).

    Then answer the held-out views.
    """
    t0 = time.perf_counter()
    params = {"library__refit": refit, "library__calibration_folds": folds}
    tail = slicing_pipeline(n_jobs=n_jobs, **params)[3:]
    tail.fit(d["D"], d["y"], library__groups=d["g"], library__view_kinds=d["k"])
    seconds = time.perf_counter() - t0
    lib = tail.named_steps["library"]
    F = tail[:-1].transform(d["Dt"])
    pred = lib.predict(F)
    conf = lib.predict_confidence(F)
    right = pred == d["yt"]
    return {
        "refit": refit if folds is None else f"folds={folds}",
        "n": int(right.size),
        "right": int(right.sum()),
        "ece": expected_calibration_error(right, conf),
        "wrong_confident": int(np.sum(~right & (conf >= 0.9))),
        "unknown_at_auto": int(np.sum(conf < lib.auto_threshold_)),
        "temperature": lib.temperature_,
        "auto_threshold": lib.auto_threshold_,
        "fit_seconds": seconds,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--cache", default=None, help="joblib file of the descriptors")
    ap.add_argument(
        "--refit",
        nargs="*",
        default=["off", "on"],
        choices=["off", "on"],
        help="the libraries with one calibration split: refit=False, refit=True (default both)",
    )
    ap.add_argument(
        "--folds",
        type=int,
        nargs="*",
        default=[],
        help="also a library cross-fitted over each of these fold counts (calibration_folds)",
    )
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    if args.cache and Path(args.cache).exists():
        d = joblib.load(args.cache)
    else:
        d = descriptors(args.n_jobs)
        if args.cache:
            joblib.dump(d, args.cache)
    print(f"{len(d['y'])} training views, {len(d['yt'])} held-out views", flush=True)
    cols = ["refit", "n", "right", "ece", "wrong_confident", "unknown_at_auto"]
    cols += ["temperature", "auto_threshold", "fit_seconds"]
    rows = [measure(d, refit == "on", args.n_jobs) for refit in args.refit]
    rows += [measure(d, True, args.n_jobs, k) for k in args.folds]
    print("| " + " | ".join(cols) + " |")
    print("|" + " --- |" * len(cols))
    for r in rows:
        print(
            "| "
            + " | ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols)
            + " |"
        )


if __name__ == "__main__":
    main()
