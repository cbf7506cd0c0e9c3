"""Scoring synthetic cluttered scenes, whose ground truth is known."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

from ._recognise import frame_clouds, recognise_clouds
from ._report import accuracy, percent

__all__ = [
    "SceneInstance",
    "extraction_scores",
    "format_scene_scores",
    "scene_instances",
    "scene_scores",
    "score_scenes",
]


@dataclass(frozen=True, eq=False)
class SceneInstance:
    """One visible object of a synthetic scene and its extracted cloud.

    Parameters
    ----------
    scene : int
        The scene's position in the list.
    label_id : int
        Its instance id.
    object : str
        Its true name.
    hidden_fraction : float
        The share of it hidden (:class:`skslice.datasets.SceneObject`).
    cloud : ObjectCloud or None
        Its cloud from :func:`skslice.scene.extract_objects`; None when
        extraction did not return it (too few pixels).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice import ObjectCloud
    >>> from skslice.evaluation import SceneInstance
    >>> inst = SceneInstance(scene=0, label_id=3, object="box", hidden_fraction=0.25,
    ...                      cloud=ObjectCloud(np.zeros((5, 3)), instance_id=3))
    >>> inst.object, inst.cloud.n_points
    ('box', 5)

    :func:`scene_instances` makes them from synthetic scenes.
    """

    scene: int
    label_id: int
    object: str
    hidden_fraction: float
    cloud: Any


def scene_instances(scenes: list, scene_offset: int = 0) -> list[SceneInstance]:
    """Return the objects of synthetic scenes with at least one visible pixel, and their clouds.

    Parameters
    ----------
    scenes : list of Scene
        From :func:`skslice.datasets.make_cluttered_scenes`.
    scene_offset : int, default=0
        Added to the scene indices.

    Returns
    -------
    instances : list of SceneInstance
        Scene by scene, in the order of each scene's objects.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import scene_instances
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> found = scene_instances(make_cluttered_scenes(meshes, 2, n_objects=2, random_state=1))
    >>> [(i.scene, i.object, i.cloud is not None) for i in found]
    [(0, 'box', True), (0, 'can', True), (1, 'can', True), (1, 'box', True)]
    """
    out = []
    for s, scene in enumerate(scenes):
        clouds, _ = frame_clouds(scene.depth, scene.labels, scene.intrinsics, scene.ignore)
        for obj in scene.objects:
            if obj.visible_pixels == 0:
                continue
            out.append(
                SceneInstance(
                    s + scene_offset,
                    obj.label_id,
                    obj.name,
                    obj.hidden_fraction,
                    clouds.get(obj.label_id),
                )
            )
    return out


def score_scenes(
    pipeline, scenes: list, *, occluded_above: float = 0.1, verbose: bool = False
) -> list[dict]:
    """Recognise the objects of synthetic scenes: one row per visible object.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted :func:`~skslice.slicing_pipeline`.
    scenes : list of Scene
        From :func:`skslice.datasets.make_cluttered_scenes`.
    occluded_above : float, default=0.1
        An object counts as occluded when more than this share of it is hidden.
    verbose : bool, default=False
        A progress bar on stderr.

    Returns
    -------
    rows : list of dict
        Keys ``scene``, ``label_id``, ``object``, ``predicted`` (None when not
        extracted), ``hidden_fraction``, ``occluded``, ``extracted``.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import scene_scores, score_scenes
    >>> from skslice.training import TrainingConfig, train_library
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> pipe = train_library(meshes, TrainingConfig(azimuth_step=60, elevation_step=40))
    >>> rows = score_scenes(pipe, make_cluttered_scenes(meshes, 2, n_objects=2, random_state=1))
    >>> [(r["scene"], r["object"], r["predicted"]) for r in rows]
    [(0, 'box', 'box'), (0, 'can', 'can'), (1, 'can', 'can'), (1, 'box', 'box')]
    >>> scene_scores(rows)["overall"]
    {'correct': 4, 'n': 4, 'accuracy': 1.0}
    """
    from tqdm.auto import tqdm

    rows = []
    for s, scene in enumerate(
        tqdm(scenes, disable=not verbose, file=sys.stderr, desc="recognising", unit="scene")
    ):
        found = scene_instances([scene], scene_offset=s)
        extracted = [i for i in found if i.cloud is not None]
        records = recognise_clouds(pipeline, [i.cloud for i in extracted])
        by_id = {r["id"]: r for r in records}
        for inst in found:
            r = by_id.get(inst.label_id) if inst.cloud is not None else None
            rows.append(
                {
                    "scene": s,
                    "label_id": inst.label_id,
                    "object": inst.object,
                    "predicted": None if r is None else r["object"],
                    "hidden_fraction": inst.hidden_fraction,
                    "occluded": inst.hidden_fraction > occluded_above,
                    "extracted": r is not None,
                }
            )
    return rows


def scene_scores(rows: list[dict], objects: list | None = None) -> dict:
    """Return the accuracy of :func:`score_scenes` rows: per object, overall, by occlusion.

    Only extracted objects count. Each entry is ``{"correct", "n", "accuracy"}``;
    ``not_extracted`` counts the visible objects extraction missed.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`score_scenes` (keys ``object``, ``predicted``, ``occluded``,
        ``extracted``).
    objects : list of str, default=None
        The objects to list in ``per_object``, in that order (an object without rows gets
        ``n`` 0 and accuracy None); None means the objects of ``rows``, sorted.

    Returns
    -------
    scores : dict
        ``per_object`` (dict of object name to entry), ``overall``, ``occluded`` and
        ``not_occluded`` (the rows' ``occluded`` flag: more than ``occluded_above`` of
        the object hidden), each an entry ``{"correct", "n", "accuracy"}`` (accuracy in
        [0, 1], None for no rows), and ``not_extracted`` (int).

    Examples
    --------
    >>> from skslice.evaluation import scene_scores
    >>> rows = [{"object": "a", "predicted": "a", "occluded": True, "extracted": True},
    ...         {"object": "b", "predicted": "a", "occluded": False, "extracted": True}]
    >>> s = scene_scores(rows)
    >>> s["overall"], s["per_object"]["b"]["accuracy"]
    ({'correct': 1, 'n': 2, 'accuracy': 0.5}, 0.0)
    """
    rec = [r for r in rows if r["extracted"]]

    def score(sel):
        k = sum(r["predicted"] == r["object"] for r in sel)
        return {"correct": k, "n": len(sel), "accuracy": accuracy(k, len(sel))}

    names = list(objects) if objects is not None else sorted({r["object"] for r in rows})
    return {
        "per_object": {n: score([r for r in rec if r["object"] == n]) for n in names},
        "overall": score(rec),
        "occluded": score([r for r in rec if r["occluded"] is True]),
        "not_occluded": score([r for r in rec if r["occluded"] is False]),
        "not_extracted": len(rows) - len(rec),
    }


def format_scene_scores(scores: dict, occluded_above: float = 0.1) -> str:
    """Return :func:`scene_scores` as the table ``skslice demo`` prints.

    Parameters
    ----------
    scores : dict
        What :func:`scene_scores` returns.
    occluded_above : float, default=0.1
        The hidden share above which :func:`score_scenes` counted an object occluded;
        only the label of the occluded row shows it.

    Returns
    -------
    table : str
        One line per object, then overall, occluded and not occluded (correct/n and
        accuracy), and a line counting the objects not extracted when there are any; lines
        separated by newlines, no trailing newline.

    Examples
    --------
    >>> from skslice.evaluation import format_scene_scores, scene_scores
    >>> rows = [{"object": "a", "predicted": "a", "occluded": True, "extracted": True}]
    >>> print(format_scene_scores(scene_scores(rows)))  # doctest: +NORMALIZE_WHITESPACE
    object                   correct  accuracy
    a                          1/1   100.0%
    overall                    1/1   100.0%
    occluded (>10% hidden)     1/1   100.0%
    not occluded               0/0      -
    """
    table = [
        *scores["per_object"].items(),
        ("overall", scores["overall"]),
        (f"occluded (>{100 * occluded_above:.0f}% hidden)", scores["occluded"]),
        ("not occluded", scores["not_occluded"]),
    ]
    lines = [f"{'object':<24} correct  accuracy"]
    for label, c in table:
        lines.append(f"{label:<24} {c['correct']:3d}/{c['n']:<3d} {percent(c['accuracy'])}")
    if scores["not_extracted"]:
        lines.append(
            f"{scores['not_extracted']} visible object(s) too small to extract (not counted)"
        )
    return "\n".join(lines)


def extraction_scores(
    scenes: list, min_visible: float = 0.3, occluded_above: float = 0.1, **extract_params: Any
) -> dict:
    """Measure how well :func:`~skslice.scene.extract_objects` recovers synthetic ground truth.

    Parameters
    ----------
    scenes : list of Scene
        From :func:`skslice.datasets.make_cluttered_scenes`.
    min_visible : float, default=0.3
        Objects at least this share visible should be found.
    occluded_above : float, default=0.1
        The ``occluded`` flag should be set when more than this share is hidden.
    **extract_params
        Passed to :func:`~skslice.scene.extract_objects`.

    Returns
    -------
    scores : dict
        ``found``: share of objects at least ``min_visible`` visible that
        extraction returns (of ``n_visible``); ``flag_agreement``: share of the
        ``n_extracted`` returned objects whose ``occluded`` flag equals
        ``hidden_fraction > occluded_above``; ``flag_agreement_visible``: the
        same among the objects at least ``min_visible`` visible.

    Examples
    --------
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import extraction_scores
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> scores = extraction_scores(make_cluttered_scenes(meshes, 2, n_objects=2, random_state=1))
    >>> scores["found"], scores["n_visible"], scores["flag_agreement"]
    (1.0, 4, 1.0)
    """
    from ..scene import extract_objects

    n_visible = n_found = n_flag = n_agree = n_agree_vis = n_flag_vis = 0
    for scene in scenes:
        clouds = {
            c.instance_id: c
            for c in extract_objects(scene.depth, scene.labels, scene.intrinsics, **extract_params)
        }
        for obj in scene.objects:
            cloud = clouds.get(obj.label_id)
            visible = 1.0 - obj.hidden_fraction >= min_visible
            if visible:
                n_visible += 1
                n_found += cloud is not None
            if cloud is not None:
                ok = cloud.occluded == (obj.hidden_fraction > occluded_above)
                n_flag += 1
                n_agree += ok
                if visible:
                    n_flag_vis += 1
                    n_agree_vis += ok
    return {
        "found": n_found / max(n_visible, 1),
        "n_visible": n_visible,
        "flag_agreement": n_agree / max(n_flag, 1),
        "n_extracted": n_flag,
        "flag_agreement_visible": n_agree_vis / max(n_flag_vis, 1),
    }
