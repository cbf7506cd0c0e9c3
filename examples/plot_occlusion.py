"""
Object unity: recognising occluded objects
==========================================

An object hidden in part by another shows only some of its slices. A single
classifier trained on whole views compares those few slices, padded, with the
full stack of every training view, and is easily misled. The
:class:`~skslice.ObjectUnityLibrary` holds one classifier per view set and
slice count ``k``, each trained on the first ``k`` slices of every training
view; an occluded object, turned so that its occluded end comes last, is
matched by the classifier for the number of slices it shows.

This example cuts held-out views by random planes, hides a growing fraction of
each object, marks the points along the cut as occlusion boundary (as
:func:`skslice.scene.extract_objects` marks the points next to a closer object)
and compares the library (``slice_rule="occlusion"``) with a single model per
view set that always uses all ``K`` slices (``slice_rule="full"``). Both rules
share the same fitted classifiers: only the choice of classifier at
prediction time differs.
"""

# %%
# Train on whole views
# --------------------
import matplotlib.pyplot as plt
import numpy as np
from sklearn.calibration import CalibratedClassifierCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from skslice import render_view, slicing_pipeline, viewpoint_grid
from skslice.datasets import load_meshes, make_training_views

names = ["003_cracker_box", "006_mustard_bottle", "025_mug", "035_power_drill"]
meshes = load_meshes(names)
X, y = make_training_views(meshes, azimuth_step=30, elevation_step=30, progress=False)
# Isotonic calibration keeps the example fast; default_estimator() is the authors'.
svm = make_pipeline(StandardScaler(),
                    CalibratedClassifierCV(SVC(gamma="auto"), method="isotonic", cv=3))
pipe = slicing_pipeline(library__estimator=svm).fit(X, y)
print(len(X), "training views; K =", pipe["library"].n_slices_, "slices")

# %%
# Held-out views, cut by planes
# -----------------------------
# The test views lie halfway between the training viewpoints. Each is cut by a
# plane through the view, perpendicular to the image, in a random direction:
# the points beyond it are hidden, the points within 5 mm of it form the
# occlusion boundary.
rng = np.random.default_rng(0)
held_out = viewpoint_grid(30, 30, offset=(15, 15))[::2]
views = [(n, render_view(meshes[n], az, el, name=n)) for n in names for az, el in held_out]


def hide(cloud, fraction, rng):
    """Hide ``fraction`` of the points beyond a random plane; mark the cut edge."""
    if fraction == 0:
        return cloud
    angle = rng.uniform(0, 2 * np.pi)
    s = cloud.points[:, :2] @ [np.cos(angle), np.sin(angle)]
    cut = np.quantile(s, 1 - fraction)
    keep = s <= cut
    boundary = s[keep] > cut - 0.005
    return cloud.replace(points=cloud.points[keep], boundary=boundary, occluded=True)


fractions = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
accuracy = {"occlusion": [], "full": []}
examples = []
for f in fractions:
    clouds = [hide(c, f, rng) for _, c in views]
    labels = np.array([n for n, _ in views])
    for rule in accuracy:
        pipe.set_params(library__slice_rule=rule)
        accuracy[rule].append(pipe.score(clouds, labels))
    if f == 0.4:
        examples = clouds[:: len(held_out)]
    print(f"hidden {f:.0%}: library {accuracy['occlusion'][-1]:.3f}, "
          f"single model {accuracy['full'][-1]:.3f}")
pipe.set_params(library__slice_rule="occlusion")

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
ax.plot(np.multiply(fractions, 100), accuracy["occlusion"], "o-",
        label='library (slice_rule="occlusion")')
ax.plot(np.multiply(fractions, 100), accuracy["full"], "s--",
        label='single K-slice model (slice_rule="full")')
ax.axhline(1 / len(names), c="gray", lw=0.8, ls=":", label="chance")
ax.set_xlabel("hidden fraction of the view (%)")
ax.set_ylabel("accuracy")
ax.set_ylim(0, 1.02)
ax.legend()
ax.set_title(f"{len(views)} held-out views of {len(names)} objects")
fig.tight_layout()
plt.show()

# %%
# Reading the curve
# -----------------
# Both rules answer the same on whole views. Under occlusion the library gains
# little or nothing on this small run: cutting a view changes its bounding box,
# so the principal axes — and with them the direction of slicing — of a cut
# view often differ from those of the whole object, and its first slices no
# longer line up with the first slices of the training views. The slice count
# is only right once the frame is. Recognition under heavy occlusion is where
# the method leaves the most to gain.
