"""Speed of make_training_views: views per second per core.

Renders bundled meshes at 640x480 with OCID's intrinsics, 1 m away, on one core
(one process pinned to one CPU, so that Embree runs one thread), and prints
views/s. Target: >= 200 views/s/core.

    python benchmarks/bench_render.py [--step 15] [--meshes 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from skslice import DepthNoise
from skslice.datasets import BUNDLED_MESHES, load_meshes, make_training_views


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--step", type=float, default=15.0, help="grid step in degrees")
    parser.add_argument("--meshes", type=int, default=len(BUNDLED_MESHES))
    parser.add_argument("--distance", type=float, default=1.0)
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    meshes = load_meshes(BUNDLED_MESHES[: args.meshes])
    noisy = DepthNoise(grazing_angle=75, edge_dropout=0.5)
    for label, noise, view_sets in (
        ("clean", None, "viewpoint"),
        ("noise", noisy, "viewpoint"),
        ("clean, geometric view sets", None, "geometric"),
    ):
        t0 = time.perf_counter()
        X, _ = make_training_views(
            meshes,
            azimuth_step=args.step,
            elevation_step=args.step,
            distance=args.distance,
            mirror=False,
            noise=noise,
            view_sets=view_sets,
            random_state=0,
            progress=False,
            n_jobs=1,
        )
        dt = time.perf_counter() - t0
        pts = np.mean([c.n_points for c in X])
        print(
            f"{label}: {len(X)} views of {len(meshes)} meshes in {dt:.2f} s: "
            f"{len(X) / dt:.0f} views/s on one core (mean {pts:.0f} points per view)"
        )


if __name__ == "__main__":
    main()
