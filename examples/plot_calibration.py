"""
Knowing when it does not know: calibration, the size check, unknown objects
===========================================================================

A probability is useful only if it means what it says: of the answers given
with probability 0.9, about nine in ten should be right. This example trains
two libraries on the same views — one without calibration, one with the
default temperature scaling of its answers on held-out viewpoints — and
compares them on
held-out views, whole and with part hidden, with a *reliability diagram*
(accuracy per confidence bin against the diagonal) and the accuracy of the
most confident answers against the share of answers kept (*coverage*).

Then an object the library has never seen is shown to it: with
``unknown_threshold`` set, the library answers ``"unknown"`` when its best
candidate is not probable enough or when the object's size fits none of its
classes, and :meth:`~skslice.ObjectUnityLibrary.explain` says which.
"""

# %%
# Two libraries on the same training views
# ----------------------------------------
# Four bundled objects, a 40° grid of viewpoints, four mirrorings of each view
# and one occluded copy. The calibration split holds out whole viewpoints:
# ``training_groups`` gives each viewpoint, its mirrorings and its occluded
# copy one group id, passed to the library's ``fit``.
import matplotlib.pyplot as plt
import numpy as np

from skslice import (
    accuracy_at_coverage,
    expected_calibration_error,
    reliability_bins,
    render_view,
    slicing_pipeline,
    viewpoint_grid,
)
from skslice.datasets import load_meshes, occlude_views
from skslice.training import TrainingConfig, training_groups, training_set

names = ["003_cracker_box", "006_mustard_bottle", "025_mug", "077_rubiks_cube"]
meshes = load_meshes(names)
cfg = TrainingConfig(azimuth_step=40, elevation_step=40)
X, y = training_set(meshes, cfg)
groups = training_groups(len(X), cfg)

libraries = {}
for label, method in (("uncalibrated", None), ("temperature scaling", "temperature")):
    pipe = slicing_pipeline(library__calibration=method)
    libraries[label] = pipe.fit(X, y, library__groups=groups)
calibrated = libraries["temperature scaling"]["library"]
print(
    f"{len(X)} training views; temperature of the answers {calibrated.temperature_:.2f}; "
    f'threshold of unknown_threshold="auto" {calibrated.auto_threshold_:.2f}'
)

# %%
# Held-out views, whole and hidden in part
# ----------------------------------------
# Viewpoints between the training ones, each view also with 20–60 % hidden.
views = [
    render_view(meshes[n], az, el, name=n)
    for n in names
    for az, el in viewpoint_grid(40, 40, offset=(20, 20))
]
views = views + occlude_views(views, random_state=3)
truth = np.tile(np.repeat(names, len(views) // (2 * len(names))), 2)

fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
for label, pipe in libraries.items():
    lib = pipe["library"]
    F = pipe[:-1].transform(views)
    pred = lib.predict(F)
    conf = lib.predict_confidence(F)
    correct = pred == truth
    ece = expected_calibration_error(correct, conf)
    b = reliability_bins(correct, conf)
    centres = (b["edges"][:-1] + b["edges"][1:]) / 2
    keep = b["count"] > 0
    axes[0].plot(centres[keep], b["accuracy"][keep], "o-", label=f"{label} (ECE {ece:.3f})")
    cov = np.linspace(0.05, 1.0, 40)
    axes[1].plot(cov, [accuracy_at_coverage(correct, conf, c) for c in cov], label=label)
    at90 = accuracy_at_coverage(correct, conf, 0.9)
    print(
        f"{label}: accuracy {correct.mean():.3f}, mean probability {conf.mean():.3f}, "
        f"ECE {ece:.3f}, accuracy at 90 % coverage {at90:.3f}"
    )
axes[0].plot([0, 1], [0, 1], "k:", lw=1)
axes[0].set(
    xlabel="probability of the answer (bin centre)",
    ylabel="accuracy in the bin",
    title="reliability diagram",
    xlim=(0, 1),
    ylim=(0, 1.02),
)
axes[1].set(
    xlabel="coverage (most confident answers kept)",
    ylabel="accuracy",
    title="accuracy against coverage",
)
for ax in axes:
    ax.legend(loc="lower right", fontsize=8)
fig.tight_layout()

# %%
# An object the library does not know
# -----------------------------------
# A soup can is neither of the four objects. With ``unknown_threshold`` the
# library abstains where it is unsure or where the size check rejects every
# class; ``explain`` gives the reason. ``"auto"`` takes the threshold that
# rejects at most 5 % of every kind of the library's own held-out views (whole
# views and occluded copies apart).
pipe = libraries["temperature scaling"]
pipe.set_params(library__unknown_threshold="auto")
can = load_meshes(["005_tomato_soup_can"])["005_tomato_soup_can"]
strangers = [render_view(can, az, el) for az, el in viewpoint_grid(60, 60, offset=(30, 30))]
answers = pipe.predict(strangers)
print(f"soup can, {len(strangers)} views: {np.mean(answers == 'unknown'):.0%} answered unknown")
reasons = [e[0]["reason"] for e in pipe["library"].explain(pipe[:-1].transform(strangers))]
for r in sorted(set(reasons))[:3]:
    print(f"  {reasons.count(r):2d} x {r or '(answered ' + str(answers[reasons.index(r)]) + ')'}")
plt.show()
