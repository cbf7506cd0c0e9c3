"""
Recognising the objects of a cluttered scene
============================================

From a depth frame and its instance segmentation to a name for every object:
:func:`skslice.scene.extract_objects` turns each instance into an
:class:`~skslice.ObjectCloud` (flying pixels removed, occlusion boundary
marked), and a pipeline trained on rendered views of the meshes names each
cloud, with the calibrated probability of its answer.

The scene is first a synthetic one (:func:`skslice.datasets.make_cluttered_scenes`,
OCID's conventions), then — when the OCID frames are present beside the
repository, in ``../shared/data/ocid`` — a real OCID frame.
"""

# %%
# Train on rendered views
# -----------------------
# The objects of OCID's ``YCB10/table/top/cuboid`` sequence that have a mesh,
# rendered from a 30° grid of viewpoints, four mirror augmentations each. In a
# cluttered scene most objects are hidden in part, so every training view also
# gets an occluded copy (:func:`skslice.datasets.occlude_views`: part of the
# view cut off behind a straight edge, the cut marked as occlusion boundary);
# of everything tried, this lifts the accuracy on occluded objects most. The
# pipeline keeps the library's defaults.
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from skslice import slicing_pipeline
from skslice.datasets import (
    TABLE_IGNORE,
    load_meshes,
    make_cluttered_scenes,
    make_training_views,
    occlude_views,
    read_ocid,
)
from skslice.scene import extract_objects

names = [
    "004_sugar_box",
    "008_pudding_box",
    "009_gelatin_box",
    "036_wood_block",
    "071_nine_hole_peg_test",
    "077_rubiks_cube",
]
meshes = load_meshes(names)
X, y = make_training_views(meshes, azimuth_step=30, elevation_step=30, progress=False)
X = X + occlude_views(X, random_state=0)
y = np.concatenate([y, y])
t0 = time.perf_counter()
pipe = slicing_pipeline().fit(X, y)
print(
    f"{len(X)} training views (half of them occluded copies), "
    f"fitted in {time.perf_counter() - t0:.1f} s"
)


def recognise(depth, labels, intrinsics=None, ignore=TABLE_IGNORE):
    """Object clouds of a frame, with the predicted name and its probability."""
    clouds = extract_objects(depth, labels, intrinsics, ignore=ignore)
    proba = pipe.predict_proba(clouds)
    classes = pipe.classes_
    return [(c, classes[np.argmax(p)], float(p.max())) for c, p in zip(clouds, proba)]


def show(image, labels, results, truth, title, ignore=TABLE_IGNORE):
    """Return the image around the objects, each with its predicted name and probability.

    Green: right; red: wrong, with the true name below.
    """
    objects = ~np.isin(labels, ignore)
    rows, cols = np.nonzero(objects)
    r0, r1 = max(rows.min() - 30, 0), min(rows.max() + 30, labels.shape[0])
    c0, c1 = max(cols.min() - 30, 0), min(cols.max() + 30, labels.shape[1])
    fig, ax = plt.subplots(figsize=(8, 8 * (r1 - r0) / (c1 - c0)))
    ax.imshow(image[r0:r1, c0:c1], cmap="gray" if image.ndim == 2 else None)
    ax.contour(objects[r0:r1, c0:c1], levels=[0.5], colors="w", linewidths=0.5)
    for cloud, name, p in results:
        rows, cols = np.nonzero(labels == cloud.instance_id)
        true = truth.get(cloud.instance_id, "?")
        text = f"{name[4:]} {p:.2f}" + (" (occluded)" if cloud.occluded else "")
        if true != name:
            text += f"\ntrue: {true[4:]}"
        ax.text(
            cols.mean() - c0,
            rows.mean() - r0,
            text,
            ha="center",
            va="center",
            fontsize=8,
            bbox={
                "facecolor": "palegreen" if true == name else "salmon",
                "alpha": 0.85,
                "boxstyle": "round,pad=0.2",
            },
        )
    ax.set_axis_off()
    n_right = sum(truth.get(c.instance_id) == name for c, name, _ in results)
    ax.set_title(f"{title}: {n_right} of {len(results)} named right")
    fig.tight_layout()


# %%
# A synthetic scene
# -----------------
# Five of the objects packed on a table, seen from about a metre. The ground
# truth tells how much of each object is hidden.
(scene,) = make_cluttered_scenes(meshes, 1, n_objects=5, random_state=3, rgb=True)
results = recognise(scene.depth, scene.labels, scene.intrinsics)
truth = {o.label_id: o.name for o in scene.objects}
for cloud, name, p in results:
    o = next(o for o in scene.objects if o.label_id == cloud.instance_id)
    print(f"{o.name:24s} hidden {o.hidden_fraction:4.0%}  ->  {name} ({p:.2f})")
show(scene.rgb, scene.labels, results, truth, "synthetic scene")

# %%
# A real OCID frame
# -----------------
# OCID (Suchi et al., ICRA 2019) is not redistributed with skslice. When its
# frames are present in ``../shared/data/ocid`` beside the repository, the last
# frame of the sequence — the most cluttered — is recognised with the same
# pipeline. OCID gives no class per instance; ``annotations.tsv`` names the
# YCB object behind each instance id (``076_timer`` has no mesh, so it cannot
# be named right).
try:
    repository = Path(__file__).resolve().parent.parent
except NameError:  # run interactively from examples/
    repository = Path.cwd().resolve().parent
ocid = repository.parent / "shared" / "data" / "ocid"
if ocid.is_dir():
    frames = [f for f in read_ocid(ocid) if "cuboid" in str(f.sequence)]
    frame = max(frames, key=lambda f: len(f.objects))
    results = recognise(frame.depth, frame.labels, ignore=frame.ignore)
    for cloud, name, p in results:
        print(f"{frame.objects.get(cloud.instance_id, '?'):24s} ->  {name} ({p:.2f})")
    image = frame.rgb if frame.rgb is not None else frame.depth
    show(
        image,
        frame.labels,
        results,
        dict(frame.objects),
        f"OCID {frame.stem}",
        ignore=frame.ignore,
    )
else:
    print(f"no OCID frames in {ocid}: skipping the real scene")
plt.show()
