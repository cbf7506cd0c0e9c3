r"""
The whole method as a Pipeline, tuned by GridSearchCV
=====================================================

:func:`skslice.slicing_pipeline` returns the method as one scikit-learn
:class:`~sklearn.pipeline.Pipeline`, from object clouds to labels:
``normalize → slice → persistence → image → library``. Every parameter of every
step is reachable in the usual ``step__parameter`` syntax, so scikit-learn's
model selection tools work on it unchanged. Here
:class:`~sklearn.model_selection.GridSearchCV` chooses the slice thickness
:math:`\sigma_1` and the column width :math:`\sigma_2` for a few bundled YCB
objects, on rendered training views.

The grid is kept small (coarse viewpoints, three objects, a 2 × 2 grid) so that
the example runs in well under a minute; the pattern is the same at full size.
"""

# %%
# Training views
# --------------
# Each mesh is rendered from a 30° grid of viewpoints (the authors use 5° and
# four mirror augmentations; here one). ``y`` holds the mesh names.
import time

import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import GridSearchCV, StratifiedKFold

from skslice import render_view, slicing_pipeline, viewpoint_grid
from skslice.datasets import load_meshes, make_training_views

names = ["003_cracker_box", "005_tomato_soup_can", "025_mug"]
meshes = load_meshes(names)
X, y = make_training_views(
    meshes, azimuth_step=30, elevation_step=30, mirror=False, progress=False
)
print(len(X), "training views of", len(meshes), "objects")

# %%
# The grid search
# ---------------
# The views come mesh by mesh and, within a mesh, azimuth by azimuth; an
# unshuffled stratified 3-fold split therefore holds out a third of the
# azimuths of every object in each fold: the score is that of unseen
# viewpoints.
#
# The library, with its defaults (gradient-boosted trees,
# :func:`skslice.default_estimator`, on 16 principal components of every
# slice image), fits one classifier per slice count in every fold.
pipe = slicing_pipeline()
grid = {
    "slice__thickness": [0.03, 0.05],
    "persistence__column_width": [0.01, 0.02],
}
search = GridSearchCV(pipe, grid, cv=StratifiedKFold(3), n_jobs=1)
t0 = time.perf_counter()
search.fit(X, y)
print(f"grid search: {time.perf_counter() - t0:.1f} s")
print("best parameters:", search.best_params_, f"accuracy {search.best_score_:.3f}")

# %%
# Cross-validated accuracy
# ------------------------
thick = grid["slice__thickness"]
width = grid["persistence__column_width"]
scores = np.zeros((len(thick), len(width)))
for params, score in zip(search.cv_results_["params"], search.cv_results_["mean_test_score"]):
    scores[
        thick.index(params["slice__thickness"]), width.index(params["persistence__column_width"])
    ] = score

fig, ax = plt.subplots(figsize=(5, 4))
im = ax.imshow(scores, cmap="viridis", vmin=max(0.0, scores.min() - 0.1), vmax=1.0)
for i in range(len(thick)):
    for j in range(len(width)):
        ax.text(j, i, f"{scores[i, j]:.2f}", ha="center", va="center", color="w")
ax.set_xticks(range(len(width)), [f"{w * 100:g} cm" for w in width])
ax.set_yticks(range(len(thick)), [f"{t * 100:g} cm" for t in thick])
ax.set_xlabel(r"column width $\sigma_2$")
ax.set_ylabel(r"slice thickness $\sigma_1$")
ax.set_title("Cross-validated accuracy")
fig.colorbar(im, ax=ax)
fig.tight_layout()

# %%
# The best pipeline on new viewpoints
# -----------------------------------
# ``search`` was refitted on all training views with the best parameters. The
# held-out views lie halfway between the training viewpoints.
held_out = viewpoint_grid(30, 30, offset=(15, 15))
X_test = [render_view(meshes[n], az, el, name=n) for n in names for az, el in held_out]
y_test = np.repeat(names, len(held_out))
print(f"accuracy on {len(X_test)} held-out views: {search.score(X_test, y_test):.3f}")
plt.show()
