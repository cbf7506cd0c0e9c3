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
the time of each fit (the image step and the library, and the library alone), and the
temperatures the library's calibration answers of whole views alone and of occluded copies
alone would take (``T_whole``, ``T_occluded``; ``ece_at_T_whole``: the ECE of the 1,800 views,
all whole, at ``T_whole``). One run. ``benchmarks/results/refit.md`` holds the runs.

Run (heavy: about 5 minutes for the descriptors, then the two fits, on two cores)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_refit --cache /tmp/refit.joblib

``--cache FILE`` keeps the descriptors (joblib) between runs; ``--folds 5`` adds a library
whose temperature and thresholds are cross-fitted over 5 folds of the viewpoints
(``calibration_folds=5``), its models fitted on every view; ``--refit on`` (or ``off``, or
nothing) chooses the libraries of one split. Peak memory about 19 GB.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import joblib
import numpy as np

from benchmarks.bench_training_views import held_out
from skslice import ObjectUnityLibrary, expected_calibration_error, slicing_pipeline
from skslice._calibration import TemperatureScaling
from skslice._library import MIN_TEMPERATURE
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


class RecordingLibrary(ObjectUnityLibrary):
    """The library, keeping the answers its temperature was fitted on (``answers_``)."""

    def _calibrate_answers(self, batch, features, width, y, held, kinds, consulted=None):
        out = super()._calibrate_answers(batch, features, width, y, held, kinds, consulted)
        rows = np.flatnonzero(held)
        whole = np.array([o is not True for o in np.asarray(batch.occluded, dtype=object)])
        if out is not None:
            self.answers_ = (out["answer"], np.searchsorted(self.classes_, y[rows]), whole[rows])
        return out


def kind_temperatures(lib) -> dict:
    """Return the temperature fitted on the whole and on the occluded calibration answers."""
    answer, index, whole = lib.answers_
    out = {}
    for name, rows in (("whole", whole), ("occluded", ~whole)):
        if rows.any():
            scaling = TemperatureScaling(bounds=(MIN_TEMPERATURE, 50.0))
            out[name] = scaling.fit(answer[rows], index[rows]).temperature_
    return out


def measure(d: dict, refit: bool, n_jobs: int, folds: int | None = None) -> dict:
    """Fit the image and library steps with ``refit`` (and ``calibration_folds=folds``).

    Then answer the held-out views; also with the temperature the whole calibration views
    alone would take (they are whole views, as the held-out ones).
    """
    t0 = time.perf_counter()
    tail = slicing_pipeline(n_jobs=n_jobs)[3:]
    tail.set_params(library=RecordingLibrary(n_jobs=n_jobs, refit=refit, calibration_folds=folds))
    F = tail[:-1].fit_transform(d["D"], d["y"])
    t1 = time.perf_counter()
    tail[-1].fit(F, d["y"], groups=d["g"], view_kinds=d["k"])
    t2 = time.perf_counter()
    lib = tail.named_steps["library"]
    F = tail[:-1].transform(d["Dt"])
    pred = lib.predict(F)
    conf = lib.predict_confidence(F)
    right = pred == d["yt"]
    by_kind = kind_temperatures(lib)
    T = lib.temperature_
    lib.temperature_ = by_kind["whole"]
    ece_whole = expected_calibration_error(right, lib.predict_confidence(F))
    lib.temperature_ = T
    return {
        "refit": refit if folds is None else f"folds={folds}",
        "n": int(right.size),
        "right": int(right.sum()),
        "ece": expected_calibration_error(right, conf),
        "wrong_confident": int(np.sum(~right & (conf >= 0.9))),
        "unknown_at_auto": int(np.sum(conf < lib.auto_threshold_)),
        "temperature": lib.temperature_,
        "auto_threshold": lib.auto_threshold_,
        "fit_seconds": t2 - t0,
        "library_seconds": t2 - t1,
        "T_whole": by_kind["whole"],
        "T_occluded": by_kind.get("occluded", float("nan")),
        "ece_at_T_whole": ece_whole,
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
    cols += ["temperature", "auto_threshold", "fit_seconds", "library_seconds"]
    cols += ["T_whole", "T_occluded", "ece_at_T_whole"]
    rows = [measure(d, r == "on", args.n_jobs) for r in args.refit]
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
