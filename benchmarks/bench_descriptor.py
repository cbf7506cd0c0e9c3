"""Benchmark of the descriptor core on 100 partial views of YCB meshes.

Run: ``PYTHONPATH=$PWD python benchmarks/bench_descriptor.py [--clouds 100]``

Times, on one core and in one run:
* the exact closed-form diagrams against the gudhi reference (chain construction);
* our persistence images against persim's ``PersistenceImager`` on the same grid
  (pixel 1/64 m, ranges of whole pixels; the diagrams of the clouds);
* the whole descriptor, ViewNormalizer -> PersistenceImager, per cloud.

Targets: exact >= 100x gudhi; images >= 10x persim; whole descriptor <= 2 ms per cloud.
The YCB meshes are read from ``../shared/data/ycb`` (or ``$SKSLICE_SHARED_DATA/ycb``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from _ycb import partial_view, plane_cut, sample_mesh, ycb_meshes  # noqa: E402

from skslice import (  # noqa: E402
    ObjectCloud,
    PersistenceImager,
    SlicePersistence,
    Slicer,
    ViewNormalizer,
)
from skslice._persistence import exact_diagrams, gudhi_diagram  # noqa: E402


def make_clouds(n_clouds: int, n_points: int, seed: int) -> list[ObjectCloud]:
    meshes = ycb_meshes()
    if not meshes:
        sys.exit("YCB meshes not found (../shared/data/ycb); set SKSLICE_SHARED_DATA")
    rng = np.random.default_rng(seed)
    cache: dict = {}
    clouds = []
    for i in range(n_clouds):
        path = meshes[i % len(meshes)]
        if path not in cache:
            cache[path] = sample_mesh(path, 3 * n_points, seed + i)
        pts, nrm = cache[path]
        if i % 2:
            view, cam = partial_view(pts, nrm, rng)
        else:
            view = plane_cut(pts, rng, keep=float(rng.uniform(0.5, 0.8)))
            cam = view.mean(axis=0) + [0.0, 0.0, -0.8]
        if view.shape[0] > n_points:
            view = view[rng.choice(view.shape[0], n_points, replace=False)]
        clouds.append(ObjectCloud(view, camera=cam))
    return clouds


def best_of(func, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clouds", type=int, default=100)
    ap.add_argument("--points", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    clouds = make_clouds(args.clouds, args.points, args.seed)
    n = len(clouds)
    sizes = [c.n_points for c in clouds]
    print(f"{n} partial clouds, {np.mean(sizes):.0f} points on average (min {min(sizes)})")

    normalizer, slicer = ViewNormalizer(), Slicer()
    persistence, imager = SlicePersistence(), PersistenceImager()
    sliced = slicer.transform(normalizer.transform(clouds))
    per_cloud_slices = [c.slices for c in sliced]
    n_slices = sum(len(s) for s in per_cloud_slices)
    print(f"{n_slices} slices, {n_slices / n:.1f} per cloud")

    # -- diagrams: exact against gudhi ------------------------------------------------
    w = float(persistence.column_width)
    t_exact = best_of(lambda: exact_diagrams(per_cloud_slices, w), args.repeat)
    t0 = time.perf_counter()
    ref = [tuple(gudhi_diagram(s, w) for s in slices) for slices in per_cloud_slices]
    t_gudhi = time.perf_counter() - t0
    ex = exact_diagrams(per_cloud_slices, w)
    same = all(np.array_equal(a, b) for da, db in zip(ex, ref) for a, b in zip(da, db))
    print(
        f"diagrams: exact {1e3 * t_exact / n:.4f} ms/cloud, gudhi {1e3 * t_gudhi / n:.2f} "
        f"ms/cloud, ratio {t_gudhi / t_exact:.0f}x (target >= 100x); bit-equal: {same}"
    )

    # -- images: ours against persim on the same grid ---------------------------------
    import persim

    pix = 1 / 64
    br, pr = (0.0, 20 * pix), (0.0, 20 * pix)  # 0.3125 m, whole pixels
    bw = float(imager.bandwidth)
    flat = [d for dgms in ex for d in dgms]
    ours = PersistenceImager(pixel_size=pix, birth_range=br, persistence_range=pr, bandwidth=bw)
    ours.fit(ex)
    t_ours = best_of(lambda: ours.transform(ex), args.repeat)
    pim = persim.PersistenceImager(
        birth_range=br,
        pers_range=pr,
        pixel_size=pix,
        kernel_params={"sigma": [[bw**2, 0.0], [0.0, bw**2]]},
    )
    t0 = time.perf_counter()
    ref_img = [pim.transform([d])[0] if d.shape[0] else np.zeros(pim.resolution) for d in flat]
    t_persim = time.perf_counter() - t0
    X = np.asarray(ours.transform(ex))
    npix = int(np.prod(ours.image_shape_))
    k = ours.n_slices_
    err, at = 0.0, 0
    for i, dgms in enumerate(ex):
        for j in range(len(dgms)):
            got = X[i, j * npix : (j + 1) * npix]
            want = ref_img[at].ravel()
            at += 1
            err = max(err, np.abs(got - want).max() / max(np.abs(want).max(), 1e-300))
    assert k >= max(len(d) for d in ex)
    print(
        f"images: ours {1e3 * t_ours / n:.3f} ms/cloud, persim {1e3 * t_persim / n:.2f} "
        f"ms/cloud, ratio {t_persim / t_ours:.0f}x (target >= 10x); "
        f"max error relative to image max {err:.1e}"
    )

    # -- the whole descriptor, one core -----------------------------------------------
    imager.fit(persistence.transform(sliced))

    def whole():
        return imager.transform(
            persistence.transform(slicer.transform(normalizer.transform(clouds)))
        )

    stages = {}

    def staged():
        t = time.perf_counter()
        a = normalizer.transform(clouds)
        stages["normalise"] = min(stages.get("normalise", np.inf), time.perf_counter() - t)
        t = time.perf_counter()
        b = slicer.transform(a)
        stages["slice"] = min(stages.get("slice", np.inf), time.perf_counter() - t)
        t = time.perf_counter()
        c = persistence.transform(b)
        stages["diagrams"] = min(stages.get("diagrams", np.inf), time.perf_counter() - t)
        t = time.perf_counter()
        imager.transform(c)
        stages["images"] = min(stages.get("images", np.inf), time.perf_counter() - t)

    t_whole = best_of(whole, args.repeat)
    best_of(staged, args.repeat)
    parts = ", ".join(f"{k} {1e3 * v / n:.3f}" for k, v in stages.items())
    print(
        f"whole descriptor: {1e3 * t_whole / n:.3f} ms/cloud (target <= 2 ms); "
        f"per stage ms/cloud: {parts}"
    )


if __name__ == "__main__":
    main()
