"""
Object unity: recognising occluded objects
==========================================

An object hidden in part by another shows only some of its slices. A single
classifier trained on whole views compares those few slices, padded, with the
full stack of every training view, and is easily misled. The
:class:`~skslice.ObjectUnityLibrary` holds one classifier per slice count
``k``, each trained on the first ``k`` slices of every training view; an
occluded object, turned so that its occluded end comes last, is matched by the
classifier for the number of slices it shows.

What helps most, though, is to show the classifiers occluded objects while
training: :func:`skslice.datasets.occlude_views` hides part of each training
view behind a straight occluding edge and marks the cut as occlusion boundary,
as :func:`skslice.scene.extract_objects` marks the points next to a closer
object. This example hides a growing fraction of held-out views and compares
recognisers, all with the library's defaults otherwise:

- trained on the views and their occluded copies, consulting for an occluded
  view every model from its observed slice count to ``K``
  (``slice_rule="upward"``, the default);
- the same fitted library with the published rule, the model of the observed
  slice count alone (``slice_rule="occlusion"``), and always its ``K``-slice
  model (``slice_rule="full"``): only the choice at prediction time differs;
- trained on the whole views only.
"""

# %%
# Training views and their occluded copies
# ----------------------------------------
# Four bundled objects rendered from a 30° grid of viewpoints, four mirror
# augmentations each. ``occlude_views`` makes one occluded copy of every view,
# with 20–60 % of its points hidden; the labels are doubled to match.
import time

import matplotlib.pyplot as plt
import numpy as np

from skslice import render_view, slicing_pipeline, viewpoint_grid
from skslice.datasets import load_meshes, make_training_views, occlude_views

names = ["003_cracker_box", "006_mustard_bottle", "025_mug", "035_power_drill"]
meshes = load_meshes(names)
X, y = make_training_views(meshes, azimuth_step=30, elevation_step=30, progress=False)
X_aug = X + occlude_views(X, random_state=0)
y_aug = np.concatenate([y, y])

t0 = time.perf_counter()
augmented = slicing_pipeline().fit(X_aug, y_aug)
print(
    f"{len(X_aug)} training views ({len(X)} whole, {len(X)} occluded), "
    f"fitted in {time.perf_counter() - t0:.1f} s; K = {augmented['library'].n_slices_}"
)
t0 = time.perf_counter()
whole_only = slicing_pipeline().fit(X, y)
print(f"{len(X)} whole training views, fitted in {time.perf_counter() - t0:.1f} s")

# %%
# Held-out views, hidden in part
# ------------------------------
# The test views lie halfway between the training viewpoints. For each hidden
# fraction, ``occlude_views`` cuts every view with a fresh random edge (a seed
# other than the training one).
held_out = viewpoint_grid(30, 30, offset=(15, 15))[::2]
views = [render_view(meshes[n], az, el, name=n) for n in names for az, el in held_out]
labels = np.repeat(names, len(held_out))

fractions = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
curves = {
    'occluded copies, slice_rule="upward"': (augmented, "upward"),
    'occluded copies, slice_rule="occlusion"': (augmented, "occlusion"),
    'occluded copies, slice_rule="full"': (augmented, "full"),
    "whole views only": (whole_only, "upward"),
}
accuracy = {label: [] for label in curves}
for i, f in enumerate(fractions):
    clouds = views if f == 0 else occlude_views(views, hidden=(f, f), random_state=1 + i)
    if f == 0.4:
        examples = clouds[:: len(held_out)]
    for label, (pipe, rule) in curves.items():
        pipe.set_params(library__slice_rule=rule)
        accuracy[label].append(pipe.score(clouds, labels))
    print(
        f"hidden {f:.0%}: "
        + ", ".join(f"{label} {acc[-1]:.3f}" for label, acc in accuracy.items())
    )
augmented.set_params(library__slice_rule="upward")

# %%
# What the cut views look like
# ----------------------------
# One view of each object with 40 % hidden, in the image plane; the occlusion
# boundary in red.
fig, axes = plt.subplots(1, len(examples), figsize=(3 * len(examples), 3))
for ax, cloud, name in zip(axes, examples, names):
    p, b = cloud.points, cloud.boundary
    ax.scatter(p[~b, 0], -p[~b, 1], s=0.5, c="tab:blue")
    ax.scatter(p[b, 0], -p[b, 1], s=1.5, c="tab:red")
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(name, fontsize=9)
fig.tight_layout()

# %%
# Accuracy against the hidden fraction
# ------------------------------------
fig, ax = plt.subplots(figsize=(6, 4))
for (label, acc), style in zip(accuracy.items(), ["o-", "d-.", "s--", "^:"]):
    ax.plot(np.multiply(fractions, 100), acc, style, label=label)
ax.axhline(1 / len(names), c="gray", lw=0.8, ls=":", label="chance")
ax.set_xlabel("hidden fraction of the view (%)")
ax.set_ylabel("accuracy")
ax.set_ylim(0, 1.02)
ax.legend(fontsize=8, loc="lower left")
ax.set_title(f"{len(views)} held-out views of {len(names)} objects")
fig.tight_layout()
plt.show()

# %%
# Reading the curves
# ------------------
# On whole views the recognisers score about the same (0.983 and 0.967
# on these held-out viewpoints). Trained on whole views only, the library loses
# accuracy fast as more of each view is hidden: about half the views are named
# right with 40 % hidden. Trained with an occluded copy of every view, the same defaults keep
# above 0.9 up to 40 % hidden. Cutting a view changes its bounding box, and
# with it the principal axes and the direction of slicing, so a cut view's
# first slices need not line up with the first slices of a whole view; the
# occluded copies show the classifiers what cut views look like.
#
# The choice of slice count adds little on this small run (120 views per
# fraction): the three rules stay within a few views of each other, and the
# ``K``-slice model, trained on occluded copies too, does about as well as
# the others. On a larger measurement (six objects, a 15° training grid) the
# observed-slice models helped a little (0.921 against 0.912 with 30–50 %
# hidden), and on the objects of cluttered scenes, hidden by other objects
# rather than a straight edge, consulting every model from the observed count
# up was better, by 5-10 points (see the Notes of :class:`~skslice.ObjectUnityLibrary`
# and :doc:`/method`): the default does that.
