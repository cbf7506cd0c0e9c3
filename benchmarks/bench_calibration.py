"""Calibration of the library's probabilities, its size check and unknown objects.

Libraries of the 10 ``skslice.datasets.BENCHMARK_OBJECTS`` (the default training views: 20° grid,
×4 mirrors, and 108 table views per mesh through ``SensorModel()``, one occluded copy of each
view; ``--views grid``: the grid alone), one per calibration method (none, i.e. the models fitted
on all views; temperature scaling; sigmoid; isotonic, each on 20 % of the viewpoints of every
object held out, a viewpoint with its mirrorings and occluded copies on one side), each with and
without the size check. Measured on

- held-out views: a 30° grid offset by 10°, each view clean and with 20-60 % hidden;
- synthetic cluttered scenes (with depth noise) of the 10 objects and of 4 objects the library
  does not know (``UNKNOWN``), object clouds cut out by ``skslice.scene.extract_objects``;
- the real dev frames in ../shared/data/ocid, a library per sequence of its annotated objects
  with a mesh (the ``evaluate-ocid`` protocol); instances of objects without a mesh are unknowns.

Reports expected calibration error (10 bins), Brier score, accuracy at coverage, wrong answers
with probability >= 0.9, and for unknown-object thresholds (fixed ones, and ``"auto"``: the
threshold that rejects at most 5 % of every kind of the library's own held-out views: whole and
occluded, of each part of the training set) the share of unknowns answered unknown and of known
objects rejected. ``--threshold-kinds`` compares how the
libraries are told the kinds of their views; ``--trees`` the classifier; ``--refit on
off`` the models refitted on every view after calibration or not
(``ObjectUnityLibrary(refit=...)``), ``--refit cv5`` the temperature and thresholds
cross-fitted over 5 folds (``calibration_folds=5``).

A method ``calibration:score[:inputs]`` (``temperature:learned:all``) fits a library with that
``unknown_score`` and the learned score's inputs of ``INPUTS``; every known-object score a library
can give (combined probability, learned, distance, sized) is compared on it.
``--sensor-scenes N`` adds scenes through ``SensorModel()``.

Run: ``python benchmarks/bench_calibration.py [--step 20] [--scenes 60] [--out FILE.json]``
(about 15 minutes on two cores: three methods on synthetic data, the default on the real frames;
``--real-methods`` adds others there). Output of the runs behind the
docs: ``benchmarks/results/calibration.log``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier

from skslice import (
    DepthNoise,
    ObjectUnityLibrary,
    SensorModel,
    calibration_summary,
    expected_calibration_error,
    render_view,
    slicing_pipeline,
    viewpoint_grid,
)
from skslice.datasets import (
    BENCHMARK_OBJECTS,
    load_meshes,
    make_cluttered_scenes,
    occlude_views,
    read_ocid,
)
from skslice.scene import extract_objects
from skslice.training import TrainingConfig, training_groups, training_set, training_view_kinds

UNKNOWN = ["007_tuna_fish_can", "021_bleach_cleanser", "055_baseball", "061_foam_brick"]
METHODS = [None, "model-temperature", "temperature"]
THRESHOLDS = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
SIZE_TOLERANCES = [0.1, 0.2, 0.3]
SIZE_LEVELS = [0.001, 0.01, 0.05]
#: Inputs of the learned known-object score (``known_score_inputs``), by the name a method
#: gives after its second colon ("temperature:learned:no-size"); none: the library's default.
ANSWER = ["log_probability", "margin", "entropy", "log_agreement", "occluded", "observed_share"]
SIZE = ["log_size_answer", "log_size_best"]
UPPER = ["log_size_upper_answer", "log_size_upper_best"]
DISTANCE = ["log_distance_answer", "log_distance_any"]
VOTE = ["log_vote_mean", "log_vote_min", "vote_share"]
JOINT = ["log_size_joint_answer", "log_size_joint_best"]
INPUTS = {
    "vote": ANSWER + SIZE + VOTE,
    "joint": ANSWER + SIZE + JOINT,
    "vote+joint": ANSWER + SIZE + VOTE + JOINT,
    "joint+upper": ANSWER + SIZE + JOINT + UPPER,
    "no-size+vote": ANSWER + VOTE,
    "no-size": ANSWER,
    "distance": ANSWER + DISTANCE,
    "all": ANSWER + SIZE + DISTANCE,
    "upper": ANSWER + UPPER,
    "upper+distance": ANSWER + UPPER + DISTANCE,
}
#: ``--trees``: the libraries' classifier (None: ``default_estimator()``).
TREES = {
    "default": None,
    "100-255": HistGradientBoostingClassifier(max_iter=100, max_bins=255, random_state=0),
}
ROOT = Path(__file__).resolve().parents[1]
DATA = Path(
    os.environ.get("SKSLICE_SHARED_DATA")
    or next(
        (
            p
            for p in (ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data")
            if p.is_dir()
        ),
        ROOT.parent / "shared" / "data",
    )
)


def training_config(views: str, step: float) -> TrainingConfig:
    """Return the training configuration of ``--views``: the grid alone or with table views."""
    if views == "grid":
        return TrainingConfig(views="grid", noise=None, azimuth_step=step, elevation_step=step)
    # 108 table views per mesh through the sensor model, the grid's exact
    return TrainingConfig(
        views=views,
        noise=SensorModel(),
        noise_fraction=0.0,
        n_views=108,
        azimuth_step=step,
        elevation_step=step,
    )


def view_kinds(rule: str, X, cfg) -> np.ndarray | None:
    """Return the ``view_kinds`` of ``--threshold-kinds`` ``rule`` for the training views."""
    return None if rule == "none" else training_view_kinds(len(X), cfg)


def refit_params(value: str) -> dict:
    """Return the library parameters of a ``--refit`` value.

    "default": none; "on" / "off": ``refit``; "cvK": ``calibration_folds=K`` (the
    temperature and thresholds cross-fitted over K folds, the models fitted on every view).
    """
    if value == "default":
        return {}
    if value.startswith("cv"):
        return {"refit": True, "calibration_folds": int(value[2:])}
    return {"refit": value == "on"}


def _refit_value(value: str) -> str:
    if value in ("default", "on", "off") or (value.startswith("cv") and value[2:].isdigit()):
        return value
    raise argparse.ArgumentTypeError(f"--refit takes default, on, off or cvK, got {value!r}")


def fit_libraries(
    meshes,
    step,
    n_jobs,
    methods=METHODS,
    views="grid",
    rules=("parts",),
    estimator=None,
    refits=("default",),
    extent_quantile=None,
    size_tolerance=0.2,
):
    """Return the feature steps (fitted) and one library per calibration method.

    One library per method and rule of ``--threshold-kinds`` (``rules``), keyed by the
    method, followed by the rule when it is not the first. ``estimator``: the
    libraries' (None: ``default_estimator()``). ``refits``: the values of ``--refit``
    (each calibrated method once per value, keyed with ``refit=VALUE`` after the first).
    ``extent_quantile``: the ``ViewNormalizer``'s (None: its default); ``size_tolerance``
    the libraries'.
    """
    cfg = training_config(views, step)
    X, y = training_set(meshes, cfg, n_jobs=n_jobs)
    groups = training_groups(len(X), cfg)
    kinds = {rule: view_kinds(rule, X, cfg) for rule in rules}
    params = {} if extent_quantile is None else {"normalize__extent_quantile": extent_quantile}
    features = slicing_pipeline(n_jobs=n_jobs, **params)[:-1]
    F = features.fit_transform(X)
    libs = {}
    variants = [(m, rules[0], refits[0]) for m in methods]
    variants += [(m, rule, refits[0]) for rule in rules[1:] for m in methods if m is not None]
    variants += [(m, r, f) for f in refits[1:] for m, r, _ in variants if m is not None]
    for m, rule, refit in variants:
        t0 = time.perf_counter()
        calibration, _, score = (m or "").partition(":")
        score, _, inputs = score.partition(":")
        key = m if rule == rules[0] else f"{m} {rule}"
        key = key if refit == refits[0] else f"{key} refit={refit}"
        libs[key] = ObjectUnityLibrary(
            estimator=estimator,
            calibration=calibration or None,
            unknown_score=score or "probability",
            known_score_inputs=INPUTS[inputs] if inputs else None,
            size_tolerance=size_tolerance,
            n_jobs=n_jobs,
            **refit_params(refit),
        ).fit(F, y, groups=groups, view_kinds=kinds[rule])
        lib = libs[key]
        fit_time = time.perf_counter() - t0
        # every analysis but unknown_scores() is of the combined probability
        lib.set_params(unknown_score="probability")
        per_model = [
            round(e.temperature_, 2)
            for _, e in sorted(lib.estimators_.items())
            if hasattr(e, "temperature_")
        ]
        by_kind = {k: round(v, 3) for k, v in lib.auto_thresholds_.items()}
        print(
            f"  fit {key}: {fit_time:.0f} s ({len(X)} views); temperature "
            f"{lib.temperature_:.3f}, per model {per_model}, auto threshold "
            f"{lib.auto_threshold_:.3f} (by kind {by_kind})"
            + (
                f", learned score's auto threshold {lib.auto_known_threshold_:.3f}"
                if lib.known_score_ is not None
                else ""
            ),
            flush=True,
        )
        if lib.novelty_ is not None:
            print(
                f"  training views kept for the distances: {len(lib.novelty_.features_)} of "
                f"{len(X)}, {lib.novelty_.features_.nbytes / 1e6:.1f} MB",
                flush=True,
            )
    return features, libs


def answers(lib, F, size: bool) -> dict:
    lib.set_params(size_check=0.01 if size else None)
    proba = lib.predict_proba(F)
    conf = lib.predict_confidence(F)
    return {"pred": lib.classes_[np.argmax(proba, axis=1)], "conf": conf, "proba": proba}


def held_out_views(meshes):
    X, y = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(30, 30, offset=(10, 10)):
            X.append(render_view(mesh, az, el))
            y.append(name)
    return X + occlude_views(X, random_state=2), np.array(y * 2)


def scene_clouds(meshes, n_scenes, seed, noise=None):
    scenes = make_cluttered_scenes(
        meshes, n_scenes, n_objects=(4, 8), random_state=seed, noise=noise or DepthNoise()
    )
    X, y = [], []
    for sc in scenes:
        names = {o.label_id: o.name for o in sc.objects}
        for c in extract_objects(sc.depth, sc.labels, sc.intrinsics, ignore=sc.ignore):
            X.append(c)
            y.append(names[c.instance_id])
    return X, np.array(y)


def real_sets():
    """Per sequence: (meshed object names, clouds, labels)."""
    from skslice import Intrinsics

    seqs = {}
    for f in read_ocid(DATA / "ocid"):
        seqs.setdefault(f.sequence, []).append(f)
    meshed = set(load_meshes_names())
    out = []
    for seq, frames in seqs.items():
        names = sorted({n for f in frames for n in f.objects.values() if n in meshed})
        X, y = [], []
        for f in frames:
            if not f.objects:
                continue
            for c in extract_objects(f.depth, f.labels, Intrinsics.ocid(), ignore=f.ignore):
                if c.instance_id in f.objects:
                    X.append(c)
                    y.append(f.objects[c.instance_id])
        out.append((seq.name, names, X, np.array(y)))
    return out


def load_meshes_names():
    return [p.stem for p in (DATA / "ycb").glob("*.ply")]


def summarise(name, y, a, known):
    k = np.isin(y, known)
    s = calibration_summary(y[k], a["pred"][k], a["conf"][k], a["proba"][k], known)
    row = {
        "set": name,
        **{key: s[key] for key in ("n", "accuracy", "ece", "brier", "wrong_confident")},
    }
    # the same with the renormalised probability (predict_proba) as the answer's
    row["ece_renormalised"] = expected_calibration_error(
        a["pred"][k] == y[k], a["proba"][k].max(axis=1)
    )
    row["acc@90"] = s["accuracy_at"][0.9]
    row["acc@80"] = s["accuracy_at"][0.8]
    unk = ~k
    for t in THRESHOLDS:
        row[f"cov@{t}"] = float(np.mean(a["conf"][k] >= t))
        row[f"acc@{t}"] = (
            float(np.mean((a["pred"][k] == y[k])[a["conf"][k] >= t]))
            if np.any(a["conf"][k] >= t)
            else None
        )
        row[f"unk_rej@{t}"] = float(np.mean(a["conf"][unk] < t)) if unk.any() else None
    row["n_unknown"] = int(unk.sum())
    return row


def size_sweep(lib, F, y, label):
    """Size-check settings at prediction time (no refit): accuracy, unknowns rejected."""
    out = []
    k = np.isin(y, lib.classes_)
    fitted = lib.size_tolerance
    for tol in SIZE_TOLERANCES:
        for alpha in SIZE_LEVELS:
            lib.set_params(size_check=alpha, size_tolerance=tol)
            pred = lib.predict(F)
            conf = lib.predict_confidence(F)
            row = {
                "set": label,
                "tolerance": tol,
                "level": alpha,
                "accuracy": float(np.mean(pred[k] == y[k])),
                "size_rejects_known": float(np.mean(conf[k] == 0)),
                "size_rejects_unknown": float(np.mean(conf[~k] == 0)) if (~k).any() else None,
            }
            for t in THRESHOLDS:
                row[f"false_rejects@{t}"] = float(np.mean(conf[k] < t))
                row[f"unknown_rejected@{t}"] = float(np.mean(conf[~k] < t)) if (~k).any() else None
            out.append(row)
    lib.set_params(size_check=0.01, size_tolerance=fitted)
    return out


def auto_unknowns(lib, F, y, label, calibration):
    """Unknown objects at ``unknown_threshold="auto"``: rejected, false rejects, wrong answers."""
    k = np.isin(y, lib.classes_)
    lib.set_params(unknown_threshold="auto")
    pred = lib.predict(F)
    lib.set_params(unknown_threshold=None)
    unknown = pred == lib.unknown_label_
    return {
        "set": label,
        "calibration": str(calibration),
        "threshold": lib.auto_threshold_,
        "n_known": int(k.sum()),
        "false_rejects": int(np.sum(unknown[k])),
        "wrong": int(np.sum(~unknown[k] & (pred[k] != y[k]))),
        "n_unknown": int((~k).sum()),
        "rejected": int(np.sum(unknown[~k])),
    }


def unknown_scores(lib, F, y, label):
    """Known-object scores against unknown objects: AUROC, ``"auto"``, the best possible."""
    from sklearn.metrics import roc_auc_score

    k = np.isin(y, lib.classes_)
    out = []
    thresholds = {
        "probability": "auto_threshold_",
        "learned": "auto_known_threshold_",
        "distance": "auto_distance_threshold_",
        "sized": "auto_sized_threshold_",
    }
    for score, attribute in thresholds.items():
        if (score == "learned" and lib.known_score_ is None) or (
            score == "distance" and lib.novelty_ is None
        ):
            continue
        lib.set_params(unknown_score=score, unknown_threshold="auto")
        t0 = time.perf_counter()
        s = lib.known_score(F)
        seconds = time.perf_counter() - t0
        unknown = lib.predict(F) == lib.unknown_label_
        row = {
            "set": label,
            "score": score,
            "seconds": seconds,
            "threshold": getattr(lib, attribute),
            "n_known": int(k.sum()),
            "n_unknown": int((~k).sum()),
            "false_rejects": int(np.sum(unknown[k])),
            "rejected": int(np.sum(unknown[~k])),
            "wrong": int(np.sum(~unknown[k] & (lib.predict(F)[k] != y[k]))),
            "auroc": float(roc_auc_score(k, s)) if 0 < k.sum() < k.size else None,
        }
        if 0 < k.sum() < k.size:
            # an upper bound, not a method: the threshold chosen on these known clouds
            for q in (2, 5, 10):
                row[f"best_rejected@{q}"] = float(np.mean(s[~k] < np.quantile(s[k], q / 100)))
        out.append(row)
    lib.set_params(unknown_score="probability", unknown_threshold=None)
    return out


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--step", type=float, default=20.0)
    ap.add_argument("--scenes", type=int, default=60)
    ap.add_argument("--objects", type=int, default=len(BENCHMARK_OBJECTS))
    ap.add_argument(
        "--sensor-scenes",
        type=int,
        default=0,
        help="also this many scenes through SensorModel() (the fit to the real frames)",
    )
    ap.add_argument(
        "--views",
        default="grid+table",
        choices=["grid", "grid+table"],
        help="training views: the 20 deg grid alone, or with 108 table views per mesh "
        "through SensorModel() (view kinds: the automatic thresholds on each kind)",
    )
    ap.add_argument(
        "--threshold-kinds",
        nargs="+",
        default=["parts"],
        choices=["parts", "none"],
        help="the view kinds the libraries are fitted with (the automatic thresholds: each "
        "kind's 5 %% quantile, whole and occluded views apart, the lowest wins): the parts "
        "of the training set (training_view_kinds, as train_library) or none (whole and "
        "occluded views only); one library per rule",
    )
    ap.add_argument(
        "--refit",
        nargs="+",
        default=["default"],
        type=_refit_value,
        help="ObjectUnityLibrary(refit=...) of the libraries: the models refitted on every "
        "view after calibration, or not (default: the library's default); cvK: the "
        "temperature and thresholds cross-fitted over K folds (calibration_folds=K), the "
        "models fitted on every view; several: one library of each calibrated method per "
        "value",
    )
    ap.add_argument(
        "--extent-quantile",
        type=float,
        default=None,
        help="ViewNormalizer(extent_quantile=...): the box the size check measures spans "
        "the points between this quantile and its complement (0: the extreme points; "
        "default: the normalizer's)",
    )
    ap.add_argument(
        "--size-tolerance",
        type=float,
        default=0.2,
        help="the libraries' size_tolerance (the size sweep varies it at prediction only)",
    )
    ap.add_argument("--no-size-sweep", action="store_true")
    ap.add_argument(
        "--trees",
        default="default",
        choices=list(TREES),
        help="the libraries' classifier: default_estimator() (60 iterations, 63 bins) or "
        "scikit-learn's HistGradientBoostingClassifier defaults (100 iterations, 255 bins)",
    )
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--no-real", action="store_true")
    ap.add_argument("--no-synthetic", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument(
        "--real-methods",
        nargs="+",
        default=["temperature"],
        help="calibrations compared on the real frames",
    )
    ap.add_argument(
        "--methods",
        nargs="+",
        default=[str(m) for m in METHODS],
        help="calibrations to compare (None: uncalibrated)",
    )
    args = ap.parse_args()
    methods = [None if m == "None" else m for m in args.methods]
    real_methods = [None if m == "None" else m for m in args.real_methods]
    warnings.filterwarnings("ignore")
    t_start = time.perf_counter()
    names = BENCHMARK_OBJECTS[: args.objects]
    meshes = load_meshes(names)
    print(f"library of {len(names)} objects, {args.step:g} deg grid", flush=True)
    rows = []
    libs, tests = {}, {}
    if not args.no_synthetic:
        features, libs = fit_libraries(
            meshes,
            args.step,
            args.n_jobs,
            methods,
            args.views,
            args.threshold_kinds,
            TREES[args.trees],
            args.refit,
            args.extent_quantile,
            args.size_tolerance,
        )
        Xv, yv = held_out_views(meshes)
        every = {**meshes, **load_meshes(UNKNOWN)}
        Xs, ys = scene_clouds(every, args.scenes, seed=5)
        tests = {
            "held-out views": (features.transform(Xv), yv),
            "scenes": (features.transform(Xs), ys),
        }
        if args.sensor_scenes:
            Xs, ys = scene_clouds(every, args.sensor_scenes, seed=6, noise=SensorModel())
            tests["sensor scenes"] = (features.transform(Xs), ys)
    sweeps, autos, scores = [], [], []
    for m, lib in libs.items():
        for size in (False, True):
            for tname, (F, y) in tests.items():
                row = summarise(tname, y, answers(lib, F, size), lib.classes_)
                rows.append({"calibration": str(m), "size_check": size, **row})
        if m is not None:
            autos += [auto_unknowns(lib, F, y, tname, m) for tname, (F, y) in tests.items()]
            scores += [
                {"calibration": m, **r}
                for tname, (F, y) in tests.items()
                for r in unknown_scores(lib, F, y, tname)
            ]
    if "temperature" in libs and not args.no_size_sweep:
        for tname, (F, y) in tests.items():
            sweeps += size_sweep(libs["temperature"], F, y, tname)
    if not args.no_real and (DATA / "ocid").is_dir():
        for seq, seq_names, X, y in real_sets():
            smeshes = load_meshes(seq_names, path=DATA / "ycb")
            print(f"real {seq}: library of {len(seq_names)}, {len(X)} instances", flush=True)
            f_seq, l_seq = fit_libraries(
                smeshes,
                args.step,
                args.n_jobs,
                real_methods,
                args.views,
                args.threshold_kinds,
                TREES[args.trees],
                args.refit,
                args.extent_quantile,
                args.size_tolerance,
            )
            F = f_seq.transform(X)
            if "temperature" in l_seq and not args.no_size_sweep:
                sweeps += size_sweep(l_seq["temperature"], F, y, f"real {seq}")
            for m, lib in l_seq.items():
                for size in (False, True):
                    a = answers(lib, F, size)
                    row = summarise(f"real {seq}", y, a, lib.classes_)
                    row["instances"] = [
                        [str(t), str(p), round(float(c), 3)]
                        for t, p, c in zip(y, a["pred"], a["conf"])
                    ]
                    rows.append({"calibration": str(m), "size_check": size, **row})
                if m is not None:
                    autos.append(auto_unknowns(lib, F, y, f"real {seq}", m))
                    scores += [
                        {"calibration": m, **r} for r in unknown_scores(lib, F, y, f"real {seq}")
                    ]
    cols = [
        "calibration",
        "size_check",
        "set",
        "n",
        "accuracy",
        "ece",
        "ece_renormalised",
        "brier",
        "acc@80",
        "acc@90",
        "wrong_confident",
        "n_unknown",
    ]
    print("| " + " | ".join(cols) + " |")
    print("|" + " --- |" * len(cols))
    for r in rows:
        print("| " + " | ".join(fmt(r.get(c)) for c in cols) + " |")
    print("\nthreshold sweep (coverage of known objects, their accuracy, unknowns rejected):")
    for r in rows:
        print(
            f"{r['calibration']:>11s} size={r['size_check']!s:5s} {r['set']:<15s} "
            + "  ".join(
                f"{t}: {fmt(r[f'cov@{t}'])}/{fmt(r[f'acc@{t}'])}/{fmt(r[f'unk_rej@{t}'])}"
                for t in THRESHOLDS
            )
        )
    print(
        "\nsize check settings (temperature scaling): accuracy, share rejected by size "
        "(known / unknown), false rejects / unknowns rejected at thresholds 0.5 and 0.7:"
    )
    for r in sweeps:
        print(
            f"{r['set']:<15s} tol {r['tolerance']:<5} level {r['level']:<6} "
            f"acc {fmt(r['accuracy'])} size-rejected {fmt(r['size_rejects_known'])}/"
            f"{fmt(r['size_rejects_unknown'])}  @0.5 {fmt(r['false_rejects@0.5'])}/"
            f"{fmt(r['unknown_rejected@0.5'])}  @0.7 {fmt(r['false_rejects@0.7'])}/"
            f"{fmt(r['unknown_rejected@0.7'])}"
        )
    print(
        '\nunknown_threshold="auto" (default size check): threshold, known answered unknown '
        "(false rejects), known answered wrong, unknown answered unknown:"
    )
    for r in autos:
        print(
            f"{r['calibration']:>17s} {r['set']:<15s} threshold {r['threshold']:.3f}  "
            f"false rejects {r['false_rejects']}/{r['n_known']}  wrong {r['wrong']}/{r['n_known']}"
            f"  rejected {r['rejected']}/{r['n_unknown']}"
        )
    print(
        "\nknown-object scores (unknown_score) on the same library: AUROC (known against "
        'unknown), at "auto" false rejects / wrong / unknowns rejected, and the best possible '
        "(unknowns rejected at 2, 5 and 10 % false rejects, the threshold chosen on the set "
        "itself: an upper bound):"
    )
    for r in scores:
        print(
            f"{r['calibration']:>20s} {r['set']:<15s} {r['score']:<11s} AUROC {fmt(r['auroc'])}"
            f"  auto {r['threshold']:.3f}: false rejects {r['false_rejects']}/{r['n_known']}"
            f"  wrong {r['wrong']}/{r['n_known']}  rejected {r['rejected']}/{r['n_unknown']}"
            f"  best possible at 2/5/10 % {fmt(r.get('best_rejected@2'))}/"
            f"{fmt(r.get('best_rejected@5'))}/{fmt(r.get('best_rejected@10'))}"
            f"  ({r['seconds']:.2f} s)"
        )
    print(f"total {time.perf_counter() - t_start:.0f} s")
    if args.out:
        Path(args.out).write_text(
            json.dumps({"rows": rows, "size": sweeps, "auto": autos, "scores": scores}, indent=1)
            + "\n"
        )


if __name__ == "__main__":
    main()
