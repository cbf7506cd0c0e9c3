"""The library's ablation on held-out viewpoints, clean and 30-50 % occluded.

Trains on the views of six bundled objects (a 20 degree grid with the four mirrorings, plus one
occluded copy of each view), tests on a held-out grid (40 degree steps offset by 10 degrees) and
on the same views with 30-50 % hidden, and prints the accuracy of the library with its defaults,
with the K-slice model alone, and without the occluded training views. The figures of the Notes
of :class:`skslice.ObjectUnityLibrary` come from this comparison.

    python -m benchmarks.bench_ablation [--step 20] [--test-step 40] [--n-jobs 2]
"""

from __future__ import annotations

import argparse

import numpy as np

from skslice import ObjectUnityLibrary, render_view, slicing_pipeline, viewpoint_grid
from skslice.datasets import load_meshes, make_training_views, occlude_views

SIX = [
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "025_mug",
    "061_foam_brick",
]

#: The configurations compared: library parameters, and which training views.
CONFIGS = {
    "library (defaults)": ({}, "augmented"),
    "K-slice model alone": ({"slice_rule": "full"}, "augmented"),
    "no occluded training views": ({}, "clean"),
}


def held_out(meshes, step: float, offset: float):
    """Return views of every mesh from ``viewpoint_grid(step, step, offset=(offset, offset))``."""
    X, y = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(step, step, offset=(offset, offset)):
            X.append(render_view(mesh, az, el))
            y.append(name)
    return X, np.asarray(y)


def ablation(
    objects=SIX, step: float = 20.0, test_step: float = 40.0, offset: float = 10.0, n_jobs: int = 2
) -> dict:
    """Return ``{configuration: (accuracy on clean held-out views, on occluded ones, n)}``."""
    meshes = load_meshes(list(objects))
    X, y = make_training_views(
        meshes, azimuth_step=step, elevation_step=step, mirror=True, random_state=0, progress=False
    )
    y = np.asarray(y)
    Xa, ya = X + occlude_views(X, random_state=1), np.concatenate([y, y])
    Xt, yt = held_out(meshes, test_step, offset)
    Xo = occlude_views(Xt, hidden=(0.3, 0.5), random_state=2)
    features = slicing_pipeline(n_jobs=n_jobs)[:-1].fit(Xa)
    F, Ft, Fo = features.transform(Xa), features.transform(Xt), features.transform(Xo)
    results = {}
    for name, (params, train) in CONFIGS.items():
        lib = ObjectUnityLibrary(n_jobs=n_jobs, **params)
        lib.fit(*((F[: len(X)], y) if train == "clean" else (F, ya)))
        results[name] = (float(lib.score(Ft, yt)), float(lib.score(Fo, yt)), len(yt))
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--step", type=float, default=20.0, help="training grid step, degrees")
    ap.add_argument("--test-step", type=float, default=40.0, help="held-out grid step, degrees")
    ap.add_argument("--n-jobs", type=int, default=2)
    args = ap.parse_args(argv)
    results = ablation(step=args.step, test_step=args.test_step, n_jobs=args.n_jobs)
    n = next(iter(results.values()))[2]
    print(
        f"held-out viewpoints, {len(SIX)} objects, {n} views (accuracy clean / 30-50 % occluded):"
    )
    for name, (clean, occ, _) in results.items():
        print(f"  {name:32s} {clean:.3f} / {occ:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
