"""Benchmark: the descriptor of 5,000 clouds on a Dask cluster of 1 and 2 workers.

Run: ``PYTHONPATH=$PWD python benchmarks/bench_dask.py [--clouds 5000] [--repeat 2]``

The clouds are training views of a few bundled meshes, rendered once (15 x 10 degree
viewpoint grid, x4 mirrors, evenly subsampled to ``--clouds``). The descriptor is the four
transformers of :func:`skslice.slicing_pipeline` (ViewNormalizer -> Slicer -> SlicePersistence
-> PersistenceImager) on all clouds, timed:

* in one process (``n_jobs=1``);
* on joblib's loky backend with 2 processes (the local reference);
* under ``joblib.parallel_config(backend="dask")`` on a ``LocalCluster`` of 2 worker processes
  (one thread each), using 1 worker (tasks restricted to it) and both.

Two ways: "per step" is ``fit_transform`` of the pipeline's transformers, each handing its
input to the workers in chunks and taking its output back; "fused" applies the fitted four
transformers with ``transform_in_chunks``: each chunk of clouds goes to a worker once and only
its descriptors come back.

Every result is checked equal (``np.array_equal``) to the one-process descriptor. Reported: the
best of ``--repeat`` runs per setting, the Dask speed-up 1 -> 2 workers (target >= 1.7x on a
2-core machine) and the load average before and after (other work on the machine spoils the
figures: rerun when it is high).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import joblib
import numpy as np

from skslice import slicing_pipeline, transform_in_chunks
from skslice.datasets import make_training_views

N_SLICES = 7  # the authors' K
MESHES = ["003_cracker_box", "005_tomato_soup_can", "006_mustard_bottle", "021_bleach_cleanser"]


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} ({os.cpu_count()} CPUs)"


def make_clouds(n_clouds: int) -> list:
    X, _ = make_training_views(
        MESHES, azimuth_step=15, elevation_step=10, n_jobs=-1, progress=False
    )
    if n_clouds > len(X):
        raise SystemExit(f"--clouds at most {len(X)}")
    idx = np.unique(np.linspace(0, len(X) - 1, n_clouds).round().astype(int))
    return [X[i] for i in idx]


def per_step(clouds, n_jobs):
    """Return the pipeline's transformers, each handing its input to the workers in chunks."""
    return np.asarray(slicing_pipeline(n_jobs=n_jobs)[:-1].fit_transform(clouds))


def fused(clouds, n_jobs):
    """One task per chunk of clouds runs all four transformers; descriptors come back."""
    featurizer = slicing_pipeline(image__n_slices=N_SLICES)[:-1].fit(clouds[:8])
    return np.asarray(transform_in_chunks(featurizer, clouds, n_jobs))


PATHS = {"per step": per_step, "fused": fused}


def best_time(path, clouds, n_jobs, repeat, reference, **config):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        with joblib.parallel_config(**(config or {"backend": "loky"})):
            out = PATHS[path](clouds, n_jobs)
        times.append(time.perf_counter() - t)
        if reference is not None and not np.array_equal(out, reference):
            raise SystemExit(f"{path}: descriptor differs from the one-process run")
    return min(times), out


def on_dask(clouds, repeat, references):
    """Return times on 1 and on 2 workers of one cluster of 2 worker processes.

    A one-worker Dask pool would make joblib run everything in the client (it
    sees one worker); instead both runs cut the same chunks (for two workers)
    and the one-worker run restricts the tasks to the first worker.
    """
    from dask.distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        first = sorted(client.scheduler_info()["workers"])[:1]
        best_time("fused", clouds[:200], None, 1, None, backend="dask")  # warm-up: imports
        times = {}
        for label, config in [
            ("dask, 1 worker", {"backend": "dask", "workers": first}),
            ("dask, 2 workers", {"backend": "dask"}),
        ]:
            times[label] = {
                path: best_time(path, clouds, None, repeat, references[path], **config)[0]
                for path in PATHS
            }
            print(f"load: {load()}")
    return times["dask, 1 worker"], times["dask, 2 workers"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clouds", type=int, default=5000)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message="Sending large graph")

    print(f"before: {load()}")
    t = time.perf_counter()
    clouds = make_clouds(args.clouds)
    n_points = np.array([c.n_points for c in clouds])
    print(
        f"{len(clouds)} clouds of {len(MESHES)} meshes rendered in {time.perf_counter() - t:.1f} s"
        f" ({n_points.mean():.0f} points per cloud on average)"
    )
    one, loky, refs = {}, {}, {}
    for path in PATHS:
        one[path], refs[path] = best_time(path, clouds, 1, args.repeat, None)
        loky[path], _ = best_time(path, clouds, 2, args.repeat, refs[path])
    print(f"load: {load()}")
    dask1, dask2 = on_dask(clouds, args.repeat, refs)
    print(f"\n{'seconds':26s}" + "".join(f"{p:>10s}" for p in PATHS))
    for name, row in [
        ("one process (n_jobs=1)", one),
        ("loky, 2 processes", loky),
        ("dask, 1 worker", dask1),
        ("dask, 2 workers", dask2),
    ]:
        print(f"{name:26s}" + "".join(f"{row[p]:10.2f}" for p in PATHS))
    print(f"{'dask speed-up 1 -> 2':26s}" + "".join(f"{dask1[p] / dask2[p]:9.2f}x" for p in PATHS))
    print(f"{'dask 2 vs one process':26s}" + "".join(f"{one[p] / dask2[p]:9.2f}x" for p in PATHS))
    print(
        f"{'ms per cloud, dask 2':26s}"
        + "".join(f"{1e3 * dask2[p] / len(clouds):10.2f}" for p in PATHS)
    )
    print("target: dask speed-up 1 -> 2 workers >= 1.7x; every descriptor equal to one process")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
