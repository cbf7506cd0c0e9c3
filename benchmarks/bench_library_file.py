"""Loading a library file: skslice's one-pass check against a check then a load.

A library file is a skops file whose types are checked before anything is built. Checking them
with ``skops.io.get_untrusted_types`` and then loading with ``skops.io.loads`` parses the file
twice; :func:`skslice.training.load_library` hands skslice's list of types to ``loads``, which
refuses any other type itself, in one pass. Both are timed in one process on the same bytes
(best of ``--repeat``), after ``import skops.io``, which is timed apart.

Run: ``python benchmarks/bench_library_file.py LIBRARY.skops [--repeat 3]``; without a file, a
library of 25 bundled objects at a 30 degree grid is trained first (a few minutes).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def _best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _library(path: Path | None) -> Path:
    if path is not None:
        return path
    from skslice.datasets import load_meshes
    from skslice.training import TrainingConfig, save_library, train_library

    meshes = load_meshes()
    config = TrainingConfig(azimuth_step=30, elevation_step=30)
    pipe = train_library(meshes, config)
    out = Path(tempfile.mkdtemp()) / "lib.skops"
    return save_library(pipe, out, objects=list(meshes), config=config)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("library", nargs="?", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    t0 = time.perf_counter()
    import skops.io as sio

    t_import = time.perf_counter() - t0
    from skslice.training import LIBRARY_TYPES, load_library

    path = _library(args.library)
    data = path.read_bytes()

    def two_passes():
        sio.loads(data, trusted=sio.get_untrusted_types(data=data))

    two = _best(two_passes, args.repeat)
    one = _best(lambda: sio.loads(data, trusted=sorted(LIBRARY_TYPES)), args.repeat)
    whole = _best(lambda: load_library(path), args.repeat)
    print(f"library {path} ({path.stat().st_size / 1e6:.1f} MB)")
    print(f"import skops.io          {t_import:7.2f} s")
    print(f"check, then load         {two:7.2f} s")
    print(f"one pass (skslice's)     {one:7.2f} s   ratio {two / one:.2f}x")
    print(f"load_library (one pass)  {whole:7.2f} s")


if __name__ == "__main__":
    main()
