"""The demo: a library of a few bundled meshes recognising the objects of cluttered scenes."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["DEMO_OBJECTS", "DemoResult", "run_demo"]

#: The demo's scenes, their seed and its viewpoint grid step (degrees): coarse, so it stays short.
DEMO_SCENES, DEMO_SEED, DEMO_STEP = 12, 0, 30.0

#: The demo's objects: six bundled meshes of distinct shapes.
DEMO_OBJECTS = (
    "003_cracker_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "025_mug",
    "035_power_drill",
    "077_rubiks_cube",
)


@dataclass(frozen=True)
class DemoResult:
    """What :func:`run_demo` measured and wrote.

    Parameters
    ----------
    objects : list of str
        The library's objects.
    n_scenes : int
        The number of scenes.
    rows : list of dict
        One row per object in view (see :func:`skslice.evaluation.score_scenes`).
    scores : dict
        :func:`skslice.evaluation.scene_scores` of ``rows``.
    figure : Path
        The figure of the scene with the most objects extracted.
    table : Path
        The tab-separated file of ``rows``.
    seconds : float
        Wall time of the whole demo.
    train_seconds : float
        Wall time of the training.

    Examples
    --------
    >>> from pathlib import Path
    >>> from skslice.evaluation import DemoResult, scene_scores
    >>> rows = [{"object": "mug", "predicted": "mug", "occluded": True, "extracted": True},
    ...         {"object": "box", "predicted": "mug", "occluded": False, "extracted": True}]
    >>> result = DemoResult(["box", "mug"], 1, rows, scene_scores(rows), Path("demo.png"),
    ...                     Path("demo.tsv"), seconds=42.0, train_seconds=30.0)
    >>> print(result.format())  # doctest: +NORMALIZE_WHITESPACE
    demo: 2 objects, 1 scenes, 2 objects recognised
    object                   correct  accuracy
    box                        0/1     0.0%
    mug                        1/1   100.0%
    overall                    1/2    50.0%
    occluded (>10% hidden)     1/1   100.0%
    not occluded               0/1     0.0%
    figure: demo.png
    time: 42 s (training 30 s)
    """

    objects: list
    n_scenes: int
    rows: list = field(repr=False)
    scores: dict = field(repr=False)
    figure: Path
    table: Path
    seconds: float
    train_seconds: float

    def format(self) -> str:
        """Return the demo's report as ``skslice demo`` prints it.

        Returns
        -------
        text : str
            A headline, the accuracy per object and by occlusion, the files and the times.
        """
        from ._scenes import format_scene_scores

        return (
            f"demo: {len(self.objects)} objects, {self.n_scenes} scenes, "
            f"{self.scores['overall']['n']} objects recognised\n"
            f"{format_scene_scores(self.scores)}\n"
            f"figure: {self.figure}\n"
            f"time: {self.seconds:.0f} s (training {self.train_seconds:.0f} s)"
        )


def run_demo(
    objects: Sequence[str] = DEMO_OBJECTS,
    *,
    n_scenes: int = DEMO_SCENES,
    seed: int = DEMO_SEED,
    step: float = DEMO_STEP,
    out: str | os.PathLike = ".",
    n_jobs: int | None = -1,
    verbose: bool = False,
    progress: Callable[[str], None] | None = None,
) -> DemoResult:
    """Train a library of bundled meshes and recognise the objects of cluttered scenes.

    The library is trained with the default :class:`~skslice.training.TrainingConfig` at a
    viewpoint grid step of ``step`` degrees; ``n_scenes`` seeded scenes of 4 to all of the
    objects are rendered with :class:`~skslice.DepthNoise`, every object in view is extracted
    and recognised, and a figure of one scene (``skslice_demo.png``) and a table of every
    object (``skslice_demo.tsv``) are written to ``out``.

    Parameters
    ----------
    objects : sequence of str, default=DEMO_OBJECTS
        Bundled mesh names (at least two).
    n_scenes : int, default=12
        Number of scenes.
    seed : int, default=0
        Seed of the scenes.
    step : float, default=30.0
        Viewpoint grid step of the training views, in degrees; the default configuration
        adds two thirds as many table views per object as that grid has viewpoints (48 at
        30 degrees).
    out : path, default="."
        Output folder.
    n_jobs : int, default=-1
        Processes for rendering and fitting.
    verbose : bool, default=False
        Progress bars.
    progress : callable, default=None
        Called with a one-line note at each of the three stages.

    Returns
    -------
    result : DemoResult
        The scores, the rows, the files written and the times.

    Examples
    --------
    >>> from skslice.evaluation import run_demo
    >>> result = run_demo(["003_cracker_box", "025_mug"], n_scenes=1, step=90,
    ...                   out=__import__("tempfile").mkdtemp())  # doctest: +SKIP
    >>> print(result.format())  # doctest: +SKIP
    """
    from .. import DepthNoise
    from ..datasets import load_meshes, make_cluttered_scenes
    from ..training import TrainingConfig, train_library
    from ._figures import scene_figure
    from ._report import write_tsv
    from ._scenes import scene_scores, score_scenes

    say = progress or (lambda text: None)
    t0 = time.perf_counter()
    meshes = load_meshes(list(objects))
    if len(meshes) < 2:
        raise ValueError(f"the demo needs at least two objects, got {list(objects)}")
    config = TrainingConfig().replace(azimuth_step=step, elevation_step=step)
    views = f"{step:g} degree viewpoint grid"
    if config.views != "grid":
        n_table = config.table_options()["n_views"]
        views = (
            f"the {views} and {n_table} table views per object"
            if config.views.startswith("grid+")
            else f"{n_table} table views per object"
        )
    say(f"1/3 training a library of {len(meshes)} objects ({views})")
    pipe = train_library(meshes, config, n_jobs=n_jobs, verbose=verbose)
    t_train = time.perf_counter() - t0
    say(f"2/3 generating {n_scenes} cluttered scenes (seed {seed})")
    n_objects = (min(4, len(meshes)), len(meshes))
    scenes = make_cluttered_scenes(
        meshes, n_scenes, n_objects=n_objects, random_state=seed, noise=DepthNoise()
    )
    say("3/3 extracting and recognising the objects")
    rows = score_scenes(pipe, scenes, verbose=verbose)
    elapsed = time.perf_counter() - t0
    out = Path(out)
    count = [sum(r["extracted"] for r in rows if r["scene"] == i) for i in range(len(scenes))]
    best = max(range(len(scenes)), key=lambda i: (count[i], -i))
    best_rows = [r for r in rows if r["scene"] == best]
    figure = scene_figure(scenes[best], best_rows, out / "skslice_demo.png", f"scene {best}")
    table = write_tsv(rows, out / "skslice_demo.tsv", "scene")
    scores = scene_scores(rows, list(meshes))
    return DemoResult(list(meshes), len(scenes), rows, scores, figure, table, elapsed, t_train)
