"""Training and prediction time of the library, against accuracy, for two classifiers.

A library of the 10 bundled objects of ``skslice.datasets.BENCHMARK_OBJECTS``
trained on the default training views of ``skslice train`` (20° grid, ×4
mirrors, one occluded copy of each view), with skslice's default classifier
and with the authors' calibrated SVM; accuracy on held-out viewpoints (30°
grid offset by 10°), clean and with 30-50 % hidden; and the time to recognise
a batch of 10 objects from their clouds.

Run: ``python benchmarks/bench_library.py [--step 20] [--skip-published]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from skslice import (
    ObjectUnityLibrary,
    published_estimator,
    render_view,
    slicing_pipeline,
    viewpoint_grid,
)
from skslice.datasets import BENCHMARK_OBJECTS, load_meshes, occlude_views
from skslice.training import TrainingConfig, training_set


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--step", type=float, default=20.0)
    ap.add_argument("--skip-published", action="store_true")
    ap.add_argument("--n-jobs", type=int, default=2)
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    meshes = load_meshes(BENCHMARK_OBJECTS)
    t0 = time.perf_counter()
    # skslice train's views: the grid x 4 mirrors, plus one occluded copy of each
    cfg = TrainingConfig(azimuth_step=args.step, elevation_step=args.step)
    Xa, ya = training_set(meshes, cfg, n_jobs=args.n_jobs)
    t_render = time.perf_counter() - t0
    Xt, yt = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(30, 30, offset=(10, 10)):
            Xt.append(render_view(mesh, az, el))
            yt.append(name)
    yt = np.asarray(yt)
    Xo = occlude_views(Xt, hidden=(0.3, 0.5), random_state=2)

    features = slicing_pipeline(n_jobs=args.n_jobs)[:-1]
    t0 = time.perf_counter()
    F = features.fit_transform(Xa)
    t_desc = time.perf_counter() - t0
    Ft, Fo = features.transform(Xt), features.transform(Xo)
    print(
        f"{len(BENCHMARK_OBJECTS)} objects, {args.step:g} deg grid: {len(Xa)} training samples "
        f"({F.shape[1]} features); rendering {t_render:.1f} s, descriptors {t_desc:.1f} s "
        f"({t_desc / len(Xa) * 1e3:.2f} ms/cloud, {args.n_jobs} jobs)"
    )
    configs = {"default (16 slice components + boosted trees)": ObjectUnityLibrary()}
    if not args.skip_published:
        configs["published (calibrated RBF SVM on the images)"] = ObjectUnityLibrary(
            published_estimator(), slice_components=None
        )
    print(f"{'classifier':50s} {'fit s':>8s} {'clean':>6s} {'occl.':>6s} {'pred ms/10':>11s}")
    for name, lib in configs.items():
        lib.set_params(n_jobs=args.n_jobs)
        t0 = time.perf_counter()
        lib.fit(F, ya)
        fit = time.perf_counter() - t0
        clean, occ = lib.score(Ft, yt), lib.score(Fo, yt)
        pipe = slicing_pipeline()
        pipe.steps[:-1] = features.steps
        pipe.steps[-1] = ("library", lib)
        batch = Xt[:: max(1, len(Xt) // 10)][:10]
        lib.set_params(n_jobs=None)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            pipe.predict(batch)
            times.append(time.perf_counter() - t0)
        print(f"{name:50s} {fit:8.1f} {clean:6.3f} {occ:6.3f} {min(times) * 1e3:11.1f}")


if __name__ == "__main__":
    main()
