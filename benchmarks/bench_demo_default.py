"""The demo's library on more demo scenes: the grid against the default (grid and table views).

``skslice demo`` trains the default :class:`~skslice.training.TrainingConfig` at a 30 degree
grid on six bundled objects and scores 12 scenes (57 objects): too few to tell two training
configurations apart. This trains each configuration once at the demo's step, on the demo's
objects, and scores the objects extracted from ``--scenes`` scenes of the demo's kind (4 to all
of the objects, seed 0), rendered twice: with ``DepthNoise()`` (as the demo renders them) and
through the bundled ``SensorModel()``; the first 12 scenes are the demo's own.

Run: ``python -m benchmarks.bench_demo_default [--scenes 60] [--n-jobs 2] [--out FILE.md]``
(about 2 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import inspect
import time
from pathlib import Path

from skslice import DepthNoise, SensorModel, viewpoint_grid
from skslice.datasets import load_meshes, make_cluttered_scenes
from skslice.evaluation import DEMO_OBJECTS, run_demo, scene_scores, score_scenes
from skslice.training import TrainingConfig, train_library

#: The demo's grid step and scene seed (``run_demo``'s defaults).
DEMO_STEP, DEMO_SEED = (
    inspect.signature(run_demo).parameters[k].default for k in ("step", "seed")
)

#: name -> configuration (at the demo's step).
CONFIGS = {
    "grid (the earlier default)": TrainingConfig(views="grid"),
    "default: grid + 2/3 as many table views": TrainingConfig(),
    "grid + as many table views as the grid": TrainingConfig(
        n_views=len(viewpoint_grid(DEMO_STEP, DEMO_STEP))
    ),
}


def _cell(scores: dict, key: str) -> str:
    s = scores[key]
    return f"{s['correct']}/{s['n']}"


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", type=int, default=60)
    p.add_argument("--n-jobs", type=int, default=2)
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    meshes = load_meshes(list(DEMO_OBJECTS))
    names = list(meshes)
    kw = {"n_objects": (min(4, len(meshes)), len(meshes)), "random_state": DEMO_SEED}
    tests = {
        "DepthNoise scenes": make_cluttered_scenes(meshes, args.scenes, noise=DepthNoise(), **kw),
        "SensorModel scenes": make_cluttered_scenes(
            meshes, args.scenes, noise=SensorModel(), **kw
        ),
    }
    rows = []
    for name, cfg in CONFIGS.items():
        cfg = cfg.replace(azimuth_step=DEMO_STEP, elevation_step=DEMO_STEP)
        t0 = time.perf_counter()
        pipe = train_library(meshes, cfg, n_jobs=args.n_jobs)
        seconds = time.perf_counter() - t0
        cells = [name, str(cfg.table_options()["n_views"]) if cfg.views != "grid" else "0"]
        for scenes in tests.values():
            scored = score_scenes(pipe, scenes)
            every = scene_scores(scored, names)
            demo = scene_scores([r for r in scored if r["scene"] < 12], names)
            cells += [_cell(every, "overall"), _cell(every, "occluded"), _cell(demo, "overall")]
        cells.append(f"{seconds:.1f}")
        rows.append(cells)
        print(" | ".join(cells), flush=True)
    head = ["training views", "table views per object"]
    for label in tests:
        head += [f"{label}, all", f"{label}, occluded", f"{label}, the demo's 12"]
    head.append("train s")
    table = "\n".join(
        ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        + ["| " + " | ".join(r) + " |" for r in rows]
    )
    text = (
        f"# The demo's library: grid against the default\n\n"
        f"`python -m benchmarks.bench_demo_default --scenes {args.scenes} "
        f"--n-jobs {args.n_jobs}`: {len(names)} objects ({', '.join(names)}), grid step "
        f"{DEMO_STEP:g} degrees, {args.scenes} scenes (seed {DEMO_SEED}; the first 12 are the "
        f"demo's). Cells: objects right / objects extracted.\n\n{table}\n"
    )
    print(text)
    if args.out is not None:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
