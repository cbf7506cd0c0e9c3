"""Benchmark of the descriptor core on partial views of YCB meshes, and of library training.

Run: ``PYTHONPATH=$PWD python benchmarks/bench_descriptor.py [--clouds 100]
[--baseline DIR] [--train]`` (under ``flock /tmp/skslice-heavy.lock`` on a shared machine).

On one core (one process, one BLAS/OpenMP thread), in one run, in CPU time of
the process (``time.process_time``: a shared machine's other jobs disturb it far
less than the wall clock; training also reports its wall time):

* per cloud of 5,000 points, batched: the four stages (ViewNormalizer, Slicer,
  SlicePersistence, PersistenceImager) and the whole descriptor (the four back
  to back), best of ``--repeat`` rounds; every round times each stage alone and
  then the whole, so that the stages and the whole see the same machine load,
  and the whole's own stages are reported too;
* the exact closed-form diagrams against the gudhi reference (chain construction),
  and whether they are bit-equal;
* our persistence images against persim's ``PersistenceImager`` on the same grid
  (pixel 1/64 m, ranges of whole pixels), and the largest difference relative to
  the image maximum;
* whether each cloud's features are bit-identical alone, in the batch and in
  chunks of 7;
* with ``--train``: ``skslice train`` of the 25 bundled objects with the default
  training configuration, ``--n-jobs 1``, in a fresh process: wall time, the time
  spent in the four descriptor stages, and the peak resident memory of the process.

``--baseline DIR`` measures the same with the skslice package found in ``DIR``
(e.g. a git worktree of an older commit: ``git worktree add /tmp/base <commit>``),
each in its own process, and prints the ratios. Targets: whole descriptor <= 0.3 ms
and normalisation <= 0.15 ms per cloud; exact >= 150x gudhi; images >= 10x persim,
equal to 1e-10 relative; training >= 1.3x faster than before with a peak resident
memory <= 2 GB. The YCB meshes are read from ``../shared/data/ycb`` (or
``$SKSLICE_SHARED_DATA/ycb``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from _ycb import partial_view, plane_cut, sample_mesh, ycb_meshes  # noqa: E402

STAGES = ("normalise", "slice", "diagrams", "images")


def make_clouds(n_clouds: int, n_points: int, seed: int) -> list[np.ndarray]:
    """Partial views (points, camera) of YCB meshes: half facing a camera, half cut by a plane."""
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
        clouds.append((view, cam))
    return clouds


#: The clock of every timing: CPU time of this (one-thread) process, which a
#: shared machine's other jobs disturb far less than the wall clock.
clock = time.process_time


def best_of(func, repeat: int) -> float:
    """Return the least CPU time of ``repeat`` calls of ``func``."""
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        func()
        best = min(best, clock() - t0)
    return best


def stage_times(n_clouds: int, n_points: int, seed: int, repeat: int) -> dict:
    """Seconds per cloud of each stage and of the whole descriptor (the skslice imported)."""
    from skslice import ObjectCloud, PersistenceImager, SlicePersistence, Slicer, ViewNormalizer

    clouds = [ObjectCloud(p, camera=c) for p, c in make_clouds(n_clouds, n_points, seed)]
    steps = [ViewNormalizer(), Slicer(), SlicePersistence(), PersistenceImager()]
    data = [clouds]
    for step in steps:
        data.append(step.fit(data[-1]).transform(data[-1]))
    out = {
        "points": float(np.mean([c.n_points for c in clouds])),
        "slices": float(np.mean([len(c.diagrams) for c in data[3]])),
    }
    # the stages alone and the whole are timed in turn, round after round, so
    # that both see the same machine (a shared machine's load drifts between
    # separate blocks of repeats); each figure is the best of its rounds
    best = dict.fromkeys((*STAGES, "whole", *(f"in_whole_{n}" for n in STAGES)), np.inf)
    for _ in range(repeat):
        for name, step, x in zip(STAGES, steps, data):
            best[name] = min(best[name], best_of(lambda s=step, x=x: s.transform(x), 1))
        x, start = clouds, clock()
        for name, step in zip(STAGES, steps):
            t0 = clock()
            x = step.transform(x)
            best[f"in_whole_{name}"] = min(best[f"in_whole_{name}"], clock() - t0)
        best["whole"] = min(best["whole"], clock() - start)
        del x
    out.update({k: v / len(clouds) for k, v in best.items()})
    features = np.asarray(data[-1])
    alone = np.vstack([np.asarray(whole_of(steps, [c])) for c in clouds])
    chunks = np.vstack(
        [np.asarray(whole_of(steps, clouds[a : a + 7])) for a in range(0, len(clouds), 7)]
    )
    out["bit_identical"] = bool(
        np.array_equal(alone, features) and np.array_equal(chunks, features)
    )
    return out


def whole_of(steps, clouds):
    for step in steps:
        clouds = step.transform(clouds)
    return clouds


def diagram_and_image_ratios(n_clouds: int, n_points: int, seed: int, repeat: int) -> dict:
    """Exact / gudhi and ours / persim on the clouds' slices and diagrams."""
    import persim

    import skslice
    from skslice import ObjectCloud, PersistenceImager, SlicePersistence, Slicer, ViewNormalizer

    exact_diagrams, gudhi_diagram = skslice.exact_diagrams, skslice.gudhi_diagram

    clouds = [ObjectCloud(p, camera=c) for p, c in make_clouds(n_clouds, n_points, seed)]
    sliced = Slicer().transform(ViewNormalizer().transform(clouds))
    per_cloud_slices = [c.slices for c in sliced]
    w = float(SlicePersistence().column_width)
    t_exact = best_of(lambda: exact_diagrams(per_cloud_slices, w), repeat)
    t0 = clock()
    ref = [tuple(gudhi_diagram(s, w) for s in slices) for slices in per_cloud_slices]
    t_gudhi = clock() - t0
    ex = exact_diagrams(per_cloud_slices, w)
    same = all(np.array_equal(a, b) for da, db in zip(ex, ref) for a, b in zip(da, db))

    pix = 1 / 64
    br, pr = (0.0, 20 * pix), (0.0, 20 * pix)  # 0.3125 m, whole pixels
    bw = float(PersistenceImager().bandwidth)
    ours = PersistenceImager(pixel_size=pix, birth_range=br, persistence_range=pr, bandwidth=bw)
    ours.fit(ex)
    t_ours = best_of(lambda: ours.transform(ex), repeat)
    pim = persim.PersistenceImager(
        birth_range=br,
        pers_range=pr,
        pixel_size=pix,
        kernel_params={"sigma": [[bw**2, 0.0], [0.0, bw**2]]},
    )
    flat = [d for dgms in ex for d in dgms]
    t0 = clock()
    ref_img = [pim.transform([d])[0] if d.shape[0] else np.zeros(pim.resolution) for d in flat]
    t_persim = clock() - t0
    X = np.asarray(ours.transform(ex))
    npix = int(np.prod(ours.image_shape_))
    err, at = 0.0, 0
    for i, dgms in enumerate(ex):
        for j in range(len(dgms)):
            got, want = X[i, j * npix : (j + 1) * npix], ref_img[at].ravel()
            at += 1
            err = max(err, np.abs(got - want).max() / max(np.abs(want).max(), 1e-300))
    n = len(clouds)
    return {
        "exact": t_exact / n,
        "gudhi": t_gudhi / n,
        "bit_equal": bool(same),
        "ours": t_ours / n,
        "persim": t_persim / n,
        "image_error": float(err),
    }


TRAIN_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
import skslice
from skslice import PersistenceImager, SlicePersistence, Slicer, ViewNormalizer
from skslice.cli import main
from skslice import ObjectUnityLibrary
spent, depth = [0.0], [0]
def timed(f):
    # CPU time in the descriptor stages; images made while a library reads them included
    def g(*args, **kwargs):
        depth[0] += 1
        t = time.process_time()
        try:
            return f(*args, **kwargs)
        finally:
            depth[0] -= 1
            if depth[0] == 0:
                spent[0] += time.process_time() - t
    return g
for cls in (ViewNormalizer, Slicer, SlicePersistence, PersistenceImager):
    cls.transform = timed(cls.transform)
deferred = PersistenceImager.transform_deferred
def transform_deferred(self, X):
    batch = deferred(self, X)
    batch.images = timed(batch.images)  # the images a deferred batch makes when read
    return batch
PersistenceImager.transform_deferred = transform_deferred
library = [0.0]
library_fit = ObjectUnityLibrary.fit
def fit(self, *args, **kwargs):
    # CPU time of the library's fit (its models, the slice PCA, the images it reads)
    t = time.process_time()
    try:
        return library_fit(self, *args, **kwargs)
    finally:
        library[0] += time.process_time() - t
ObjectUnityLibrary.fit = fit
t0, c0 = time.perf_counter(), time.process_time()
rc = main(["train", "--n-jobs", "1", "--quiet", "--out", sys.argv[2], *sys.argv[3:]])
print(json.dumps({"rc": rc, "seconds": time.perf_counter() - t0,
                  "cpu_seconds": time.process_time() - c0, "descriptor_seconds": spent[0],
                  "library_seconds": library[0],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "package": skslice.__file__}))
"""


def train_25(src: Path, objects: list | None = None) -> dict:
    """``skslice train`` of the 25 bundled objects on one core, with the skslice of ``src``."""
    extra = ["--objects", *objects] if objects else []
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run(
            [sys.executable, "-c", TRAIN_CHILD, str(src), str(Path(tmp) / "lib.joblib"), *extra],
            capture_output=True,
            text=True,
            check=False,
        )
    if run.returncode != 0:
        sys.exit(f"training with {src} failed:\n{run.stderr[-3000:]}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def in_process(src: Path, what: str, args) -> dict:
    """Run one measurement in a fresh process importing skslice from ``src``."""
    cmd = [
        sys.executable,
        __file__,
        "--child",
        what,
        "--src",
        str(src),
        "--clouds",
        str(args.clouds),
        "--points",
        str(args.points),
        "--seed",
        str(args.seed),
        "--repeat",
        str(args.repeat),
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        sys.exit(f"{what} with {src} failed:\n{run.stderr[-3000:]}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.3f}"


def report(args) -> None:
    trees = {"now": ROOT}
    if args.baseline:
        trees = {"before": Path(args.baseline).resolve(), "now": ROOT}
    if not args.skip_stages:
        report_stages(trees, args)
    if args.train:
        report_training(trees, args)


def report_stages(trees: dict, args) -> None:
    stages = {k: in_process(src, "stages", args) for k, src in trees.items()}
    now = stages["now"]
    print(
        f"{args.clouds} partial YCB clouds of {now['points']:.0f} points on average, "
        f"{now['slices']:.1f} slices per cloud; one core; CPU ms per cloud "
        f"(best of {args.repeat})"
    )
    print(f"{'':14}" + "".join(f"{k:>12}" for k in (*STAGES, "whole")))
    for k, s in stages.items():
        print(
            f"{k:14}"
            + "".join(f"{_ms(s[n]):>12}" for n in (*STAGES, "whole"))
            + f"   features bit-identical alone/batch/chunks: {s['bit_identical']}"
        )
    for k, s in stages.items():
        print(
            f"{k + ' in whole':14}"
            + "".join(f"{_ms(s['in_whole_' + n]):>12}" for n in STAGES)
            + f"{_ms(sum(s['in_whole_' + n] for n in STAGES)):>12}"
            + "   (each stage's best within the whole; last column their sum)"
        )
    if "before" in stages:
        b = stages["before"]
        print(f"{'ratio':14}" + "".join(f"{b[n] / now[n]:>11.1f}x" for n in (*STAGES, "whole")))
    print("targets: whole <= 0.300, normalise <= 0.150 ms per cloud")

    for k, src in trees.items():
        r = in_process(src, "ratios", args)
        print(
            f"{k}: diagrams exact {_ms(r['exact'])} ms/cloud, gudhi {_ms(r['gudhi'])}: "
            f"{r['gudhi'] / r['exact']:.0f}x (target >= 150x), bit-equal {r['bit_equal']}; "
            f"images ours {_ms(r['ours'])}, persim {_ms(r['persim'])}: "
            f"{r['persim'] / r['ours']:.1f}x (target >= 10x), "
            f"max error relative to image max {r['image_error']:.1e} (target <= 1e-10)"
        )


def report_training(trees: dict, args) -> None:
    runs = {k: train_25(src, args.train_objects) for k, src in trees.items()}
    what = f"{len(args.train_objects)}-object" if args.train_objects else "25-object"
    for k, r in runs.items():
        print(
            f"{k}: training the {what} library (skslice train, --n-jobs 1): "
            f"{r['seconds']:.0f} s wall, {r['cpu_seconds']:.0f} s CPU, of which descriptors "
            f"{r['descriptor_seconds']:.0f} s CPU, library fit {r['library_seconds']:.0f} s CPU "
            "(images it reads included); peak resident memory "
            f"{r['peak_rss_mb']:.0f} MB (target <= 2048 MB)"
        )
    if "before" in runs:
        b, n = runs["before"], runs["now"]
        print(
            f"training {b['cpu_seconds'] / n['cpu_seconds']:.2f}x faster in CPU time "
            f"({b['seconds'] / n['seconds']:.2f}x wall; target 1.3x), "
            f"descriptors {b['descriptor_seconds'] / n['descriptor_seconds']:.1f}x, "
            f"peak memory {b['peak_rss_mb'] / n['peak_rss_mb']:.1f}x smaller"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clouds", type=int, default=100)
    ap.add_argument("--points", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--baseline", metavar="DIR", help="a source tree to compare with")
    ap.add_argument("--train", action="store_true", help="also train the 25-object library")
    ap.add_argument(
        "--train-objects",
        nargs="+",
        metavar="NAME",
        help="train on these bundled objects instead of all 25 (a quick check)",
    )
    ap.add_argument("--skip-stages", action="store_true", help="only the training (--train)")
    ap.add_argument("--child", choices=("stages", "ratios"), help=argparse.SUPPRESS)
    ap.add_argument("--src", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        sys.path.insert(0, args.src)
        func = stage_times if args.child == "stages" else diagram_and_image_ratios
        print(json.dumps(func(args.clouds, args.points, args.seed, args.repeat)))
    else:
        report(args)


if __name__ == "__main__":
    main()
