"""Loading a library file: the boosted trees stacked against one array a tree; the type check.

A library file is a skops file, and skops stores and audits every array as a member of its own.
The boosted models of a library hold three small arrays per tree; skslice now stores them as a
few stacked arrays a model and rebuilds the trees, once checked, when the file is read. Given a
file written before (one member per tree: any skslice up to fca14a7), the bench loads it, writes
the same pipeline again with the current :func:`skslice.training.save_library`, and times
:func:`skslice.training.load_library` of both files in one process (best of ``--repeat``).

On the current file it also times skops's two passes (``skops.io.get_untrusted_types`` and then
``skops.io.loads``) against the one pass that ``load_library`` makes (skslice's list of types
handed to ``loads``, which refuses any other type itself), after ``import skops.io``, timed apart.

Run: ``python benchmarks/bench_library_file.py LIBRARY.skops [--repeat 3] [--out FILE.md]``;
without a file, a library of the 25 bundled objects at a 30 degree grid is trained first (a few
minutes), and then both files have the current layout.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import tempfile
import time
import zipfile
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
    pipe = train_library(meshes, config, n_jobs=2)
    out = Path(tempfile.mkdtemp()) / "lib.skops"
    return save_library(pipe, out, objects=list(meshes), config=config)


def _arrays(path: Path) -> int:
    with zipfile.ZipFile(path) as zf:
        return sum(name.endswith(".npy") for name in zf.namelist())


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True)
        return out.stdout.decode().strip() or "unknown"
    except OSError:
        return "unknown"


def _measure(path: Path, repeat: int) -> dict:
    t0 = time.perf_counter()
    import skops.io as sio

    t_import = time.perf_counter() - t0
    from skslice.training import LIBRARY_TYPES, load_library, save_library

    given = load_library(path)
    current = Path(tempfile.mkdtemp()) / "current.skops"
    save_library(given.pipeline, current, objects=given.objects)
    del given
    rows = {}
    for name, file in (("given", path), ("current", current)):
        rows[name] = {
            "file": file,
            "arrays": _arrays(file),
            "mb": file.stat().st_size / 1e6,
            "load": _best(lambda f=file: load_library(f), repeat),
        }
    data = current.read_bytes()
    two = _best(lambda: sio.loads(data, trusted=sio.get_untrusted_types(data=data)), repeat)
    one = _best(lambda: sio.loads(data, trusted=sorted(LIBRARY_TYPES)), repeat)
    return {"rows": rows, "import": t_import, "two": two, "one": one}


def _report(m: dict, args, n_objects: int) -> list:
    given, current = m["rows"]["given"], m["rows"]["current"]
    return [
        "# Loading a library file",
        "",
        f"`python benchmarks/bench_library_file.py {args.library} --repeat {args.repeat}` "
        f"(code {_commit()}, Python {platform.python_version()}, one process, best of "
        f"{args.repeat}; a library of {n_objects} objects).",
        "",
        "| file | arrays (.npy members) | size | load_library |",
        "|---|---|---|---|",
        f"| given ({given['file'].name}) | {given['arrays']} | {given['mb']:.1f} MB "
        f"| {given['load']:.2f} s |",
        f"| written again by the current save_library | {current['arrays']} "
        f"| {current['mb']:.1f} MB | {current['load']:.2f} s |",
        "",
        f"Ratio given / current: **{given['load'] / current['load']:.1f}x**.",
        "",
        f"On the current file: skops's check, then load {m['two']:.3f} s; one pass (skslice's "
        f"list of types) {m['one']:.3f} s, ratio {m['two'] / m['one']:.2f}x; "
        f"`import skops.io` {m['import']:.2f} s.",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("library", nargs="?", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = ap.parse_args()
    path = _library(args.library)
    m = _measure(path, args.repeat)
    with zipfile.ZipFile(path) as zf:
        n_objects = len(json.loads(zf.read("skslice.json"))["objects"])
    lines = _report(m, args, n_objects)
    print("\n".join(lines))
    if args.out is not None:
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
