r"""Slice rules for occluded objects: one library, the same objects, several ``slice_rule``.

Fits one default library of the bundled objects (``train_library(meshes, TrainingConfig())``)
and answers, with each slice rule and with ``slice_rule="upward"`` on both orientations of
occluded clouds (``ViewNormalizer(occluded_end="both")``) (prediction settings: nothing is
refitted), the objects of
``bench_training_views``' synthetic cluttered scenes (``DepthNoise()`` and ``SensorModel()``)
by hidden fraction, its held-out views and the real dev frames (one library of all objects).

Run (heavy: about 4 minutes with the 25 bundled objects on two cores)::

    flock /tmp/skslice-heavy.lock python -m benchmarks.bench_occlusion --n-jobs 2
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from benchmarks.bench_training_views import (
    HIDDEN_BINS,
    SCENE_NOISE,
    held_out,
    real_objects,
    scene_objects,
)
from skslice.datasets import BUNDLED_MESHES, load_meshes
from skslice.training import TrainingConfig, train_library

#: Row label and the prediction settings of each row.
RULES = (
    ("occlusion", {"library__slice_rule": "occlusion", "normalize__occluded_end": "last"}),
    ("upward", {"library__slice_rule": "upward", "normalize__occluded_end": "last"}),
    ("full", {"library__slice_rule": "full", "normalize__occluded_end": "last"}),
    (
        "upward, both orientations",
        {"library__slice_rule": "upward", "normalize__occluded_end": "both"},
    ),
)


def _answers(pipe, X) -> np.ndarray:
    keep = [i for i, c in enumerate(X) if c is not None]
    out = np.full(len(X), None, dtype=object)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out[keep] = pipe.predict([X[i] for i in keep])
    return out


def _cell(ok) -> str:
    return f"{100 * np.mean(ok):.1f} % ({int(np.sum(ok))}/{len(ok)})" if len(ok) else "-"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", type=int, default=len(BUNDLED_MESHES))
    ap.add_argument("--scenes", type=int, default=300)
    ap.add_argument("--n-jobs", type=int, default=2)
    args = ap.parse_args(argv)
    meshes = load_meshes(list(BUNDLED_MESHES)[: args.objects])
    pipe = train_library(meshes, TrainingConfig(), n_jobs=args.n_jobs)
    tests = {key: scene_objects(meshes, args.scenes, noise=n) for key, n in SCENE_NOISE.items()}
    Xh, yh = held_out(meshes)
    real = real_objects(set(meshes))
    bins = [f"{int(a * 100)}-{int(b * 100)} %" for a, b in HIDDEN_BINS]
    head = ["rule"] + [f"{k} {b}" for k in tests for b in bins] + ["held-out"]
    head += [f"real {s.split('/')[-1]}, all objects" for s in real]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for rule, params in RULES:
        pipe.set_params(**params)
        cells = [rule]
        for X, y, hidden in tests.values():
            ok = _answers(pipe, X) == y
            b = np.searchsorted([h[1] for h in HIDDEN_BINS[:-1]], hidden, side="right")
            cells += [_cell(ok[b == j]) for j in range(len(HIDDEN_BINS))]
        cells.append(_cell(_answers(pipe, Xh) == yh))
        cells += [_cell(_answers(pipe, X) == y) for X, y in real.values()]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
