r"""Prediction rules for occluded objects: one library, the same objects, many rules.

Fits one library of the bundled objects (``train_library(meshes, TrainingConfig())``, or
reads one written by ``skslice train`` with ``--library``) and describes, once, the objects
of ``bench_training_views``' synthetic cluttered scenes (``DepthNoise()`` and
``SensorModel()``), its held-out views and the real dev frames (one library of all
objects). :func:`skslice.evaluation.consultation_table` answers every cloud with every
slice-count model, as normalised and turned half a turn; each rule of ``RULES`` is then
replayed from the table (:meth:`~skslice.evaluation.ConsultationTable.decide`, which for the
library's own rules gives the library's answers) and tabulated by hidden fraction.
``--table FILE`` writes the per-instance table of the scenes' objects at least 10 % hidden
(hidden fraction, observed slices, the default rule's answer and probability, which slice
counts and orientations would have been right).

Run (heavy: about 4 minutes with the 25 bundled objects on two cores, most of it training;
``--scenes 600 --seed 21`` describes 4,000 more objects per noise model)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_occlusion --n-jobs 2 \
        --table occluded.tsv
"""

from __future__ import annotations

import argparse
import pickle
import warnings
from pathlib import Path

import numpy as np

from benchmarks.bench_training_views import (
    HIDDEN_BINS,
    SCENE_NOISE,
    held_out,
    real_objects,
    scene_objects,
)
from skslice.datasets import BUNDLED_MESHES, load_meshes
from skslice.evaluation import consultation_table, write_tsv
from skslice.training import TrainingConfig, load_library, train_library

#: Row label and the rule (``ConsultationTable.decide`` arguments) of each row. The library's
#: own settings: ``slice_rule``, ``orientations`` as ``ViewNormalizer(occluded_end=...)`` and
#: ``combine`` as ``ObjectUnityLibrary(combine=...)``; the others are replayed from the table.
RULES = {
    "occlusion (published)": {"slice_rule": "occlusion", "orientations": "last", "combine": "max"},
    "full": {"slice_rule": "full", "orientations": "last", "combine": "max"},
    "upward, most confident": {"slice_rule": "upward", "orientations": "last", "combine": "max"},
    "upward, both, most confident": {"orientations": "both", "combine": "max"},
    "upward, mean": {"orientations": "last", "combine": "mean"},
    "upward, both, mean (default)": {"orientations": "both", "combine": "mean"},
    "all counts, both, mean": {"slice_rule": "all", "orientations": "both", "combine": "mean"},
    "upward, both, log-mean": {"orientations": "both", "combine": "log-mean"},
    "upward, most confident kept class": {"orientations": "last", "combine": "max-kept"},
    "upward, both below 0.7, most confident": {"combine": "max", "turn_below": 0.7},
    "upward, both below 0.5, mean": {"combine": "mean", "turn_below": 0.5},
    "upward, both at <= 3 slices, mean": {"combine": "mean", "turn_max_observed": 3},
}


def _cell(ok) -> str:
    return f"{100 * np.mean(ok):.1f} % ({int(np.sum(ok))}/{len(ok)})" if len(ok) else "-"


def _library(args, meshes):
    if args.library:
        lib = load_library(args.library)
        return lib.pipeline, f"{args.library} (training: {lib.training})"
    return train_library(meshes, TrainingConfig(), n_jobs=args.n_jobs), "TrainingConfig()"


def _cached(path: Path | None, make):
    if path is not None and path.is_file():
        return pickle.loads(path.read_bytes())
    value = make()
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps(value))
    return value


def tables(pipe, meshes, args) -> dict:
    """Return the consultation tables of the scenes, the held-out views and the real frames."""
    cache = Path(args.cache) if args.cache else None
    out = {}
    for key, noise in SCENE_NOISE.items():
        name = f"{key}_{len(meshes)}_{args.scenes}_{args.seed}.pkl"
        X, y, hidden = _cached(
            cache and cache / name,
            lambda n=noise: scene_objects(meshes, args.scenes, seed=args.seed, noise=n),
        )
        out[key] = consultation_table(pipe, X, y, hidden)
    out["held-out"] = consultation_table(pipe, *held_out(meshes))
    for seq, (X, y) in real_objects(set(meshes)).items():
        keep = [i for i, c in enumerate(X) if c is not None]
        t = consultation_table(pipe, [X[i] for i in keep], y[keep])
        t.extra["n_total"] = len(X)  # clouds not extracted count wrong
        out[f"real {seq.split('/')[-1]}"] = t
    return out


def _right(t, rule) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return t.decide(**rule)[0] == t.y


def rule_table(tabs: dict, rules: dict) -> str:
    """Return the markdown table: per rule, correct answers by test set and hidden fraction."""
    bins = [f"{int(a * 100)}-{int(b * 100)} %" for a, b in HIDDEN_BINS]
    scenes = [k for k in tabs if k in SCENE_NOISE]
    others = [k for k in tabs if k not in SCENE_NOISE]
    head = ["rule"] + [f"{k} {b}" for k in scenes for b in bins] + others
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, rule in rules.items():
        cells = [label]
        for k in scenes:
            t = tabs[k]
            ok = _right(t, rule)
            b = np.searchsorted([h[1] for h in HIDDEN_BINS[:-1]], t.hidden, side="right")
            cells += [_cell(ok[b == j]) for j in range(len(HIDDEN_BINS))]
        for k in others:
            ok = _right(tabs[k], rule)
            n = tabs[k].extra.get("n_total", len(ok))
            cells.append(_cell(np.concatenate([ok, np.zeros(n - len(ok), dtype=bool)])))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", type=int, default=len(BUNDLED_MESHES))
    ap.add_argument("--scenes", type=int, default=300)
    ap.add_argument("--seed", type=int, default=11, help="scenes' seed (default: 11)")
    ap.add_argument("--library", help="a library file to read instead of training one")
    ap.add_argument("--table", help="write the scenes' per-instance table (TSV) here")
    ap.add_argument("--cache", help="folder keeping the scenes' clouds between runs")
    ap.add_argument("--n-jobs", type=int, default=2)
    args = ap.parse_args(argv)
    meshes = load_meshes(list(BUNDLED_MESHES)[: args.objects])
    pipe, which = _library(args, meshes)
    tabs = tables(pipe, meshes, args)
    print(f"library: {which}; scenes: {args.scenes}, seed {args.seed}\n")
    print(rule_table(tabs, RULES), flush=True)
    if args.table:
        for key in SCENE_NOISE:  # the answers of the default rule (a library file may be older)
            tabs[key].answer, tabs[key].confidence = tabs[key].decide()
        rows = [
            {"set": key, **r}
            for key in SCENE_NOISE
            for r in tabs[key].rows()
            if r["hidden"] >= 0.1
        ]
        print(f"\nper-instance table (objects >= 10 % hidden): {write_tsv(rows, args.table)}")


if __name__ == "__main__":
    main()
