"""A figure of a recognised synthetic scene."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["scene_figure"]


def scene_figure(scene, rows: list[dict], path: str | os.PathLike, title: str = "") -> Path:
    """Draw a scene's depth with each object's predicted and true name, and save it.

    Parameters
    ----------
    scene : Scene
        A synthetic scene (:func:`skslice.datasets.make_cluttered_scenes`).
    rows : list of dict
        Its rows of :func:`score_scenes` (keys ``label_id``, ``object``,
        ``predicted``).
    path : str or path-like
        The image file to write (PNG).
    title : str, default=""
        Shown in the figure's title.

    Returns
    -------
    path : pathlib.Path
        ``path`` as a path, once the figure is written.

    Examples
    --------
    >>> import os, tempfile
    >>> import open3d as o3d
    >>> from skslice.datasets import make_cluttered_scenes
    >>> from skslice.evaluation import scene_figure
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> scene, = make_cluttered_scenes(meshes, 1, n_objects=2, random_state=1)
    >>> rows = [{"label_id": o.label_id, "object": o.name, "predicted": "box"}
    ...         for o in scene.objects]
    >>> path = scene_figure(scene, rows, os.path.join(tempfile.mkdtemp(), "scene.png"))
    >>> path.suffix, path.stat().st_size > 0
    ('.png', True)

    The rows of :func:`score_scenes` have these keys.
    """
    import matplotlib
    from matplotlib.figure import Figure  # no pyplot: no GUI backend, nothing global

    depth = scene.depth.astype(float)
    depth[depth == 0] = np.nan
    fig = Figure(figsize=(11, 6))
    ax = fig.subplots()
    ax.imshow(depth, cmap="gray_r")
    labels = scene.labels
    cmap = matplotlib.colormaps["tab10"]
    overlay = np.zeros(labels.shape + (4,))
    for j, r in enumerate(rows):
        mask = labels == r["label_id"]
        overlay[mask] = (*cmap(j % 10)[:3], 0.35)
    ax.imshow(overlay)
    # labels in two columns beside the objects, each with an arrow to its object
    anchors = []
    for r in rows:
        ys, xs = np.nonzero(labels == r["label_id"])
        if xs.size:
            j = int(np.argmin((xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2))
            anchors.append((r, float(xs[j]), float(ys[j])))
    mid = np.median([a[1] for a in anchors]) if anchors else 0.0
    for side, x_text, ha in (("left", -0.02, "right"), ("right", 1.02, "left")):
        group = [a for a in anchors if (a[1] <= mid) == (side == "left")]
        group.sort(key=lambda a: a[2])
        for k, (r, x, y) in enumerate(group):
            ok = r["predicted"] == r["object"]
            text = f"{r['predicted'] or '(not extracted)'}\ntrue: {r['object']}"
            ax.annotate(
                text,
                xy=(x, y),
                xycoords="data",
                xytext=(x_text, 1 - (k + 0.5) / max(len(group), 1)),
                textcoords="axes fraction",
                ha=ha,
                va="center",
                fontsize=8,
                color="white",
                bbox={"facecolor": "green" if ok else "red", "alpha": 0.85, "pad": 2},
                arrowprops={"arrowstyle": "->", "color": "black", "lw": 0.8},
            )
    ys, xs = np.nonzero(np.isin(labels, [r["label_id"] for r in rows]))
    if xs.size:
        m = 60
        ax.set_xlim(max(xs.min() - m, 0), min(xs.max() + m, labels.shape[1] - 1))
        ax.set_ylim(min(ys.max() + m, labels.shape[0] - 1), max(ys.min() - m, 0))
    ax.set_title(f"skslice demo, {title}: predicted (box) and true name; green = correct")
    ax.set_axis_off()
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return Path(path)
