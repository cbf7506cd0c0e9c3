"""
Segmenting a table top from depth alone
=======================================

Without an instance label image, :func:`skslice.scene.segment_tabletop` finds
the table plane of a depth frame, keeps what stands on it and splits that into
objects, in OCID's label convention (0 no depth, 1 background, 2 table,
objects from 3). :func:`skslice.scene.match_segments` compares the result with
the true instances: each segment is matched to the instance it overlaps most
(intersection over union), and merges (two objects in one segment) and splits
are counted.

A synthetic scene first (its labels are exact), then — when the OCID frames
are present beside the repository, in ``../shared/data/ocid`` — a real frame.
"""

# %%
# A synthetic scene
# -----------------
# Seven bundled YCB objects packed on a table, seen from about a metre, with
# the depth rounded to millimetres as a sensor gives it.
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from skslice.datasets import load_meshes, make_cluttered_scenes, read_ocid
from skslice.scene import match_segments, segment_tabletop

meshes = load_meshes(
    [
        "003_cracker_box",
        "004_sugar_box",
        "005_tomato_soup_can",
        "006_mustard_bottle",
        "009_gelatin_box",
        "025_mug",
        "036_wood_block",
        "077_rubiks_cube",
    ]
)
(scene,) = make_cluttered_scenes(meshes, 1, n_objects=7, random_state=5)
t0 = time.perf_counter()
segments = segment_tabletop(scene.depth, scene.intrinsics)
print(
    f"segmented in {1000 * (time.perf_counter() - t0):.0f} ms: "
    f"{len(np.unique(segments[segments >= 3]))} objects found, {len(scene.objects)} placed"
)
hidden = {o.label_id: o.hidden_fraction for o in scene.objects}
names = {o.label_id: o.name for o in scene.objects}
for m in match_segments(segments, scene.labels.astype(np.int64)):
    print(
        f"{names[m['id']]:24s} hidden {hidden[m['id']]:4.0%}  IoU {m['iou']:.2f}"
        + ("  merged" if m["merged"] else "")
        + ("  split" if m["split"] else "")
    )


def show(depth, truth, segments, title, ignore=(0, 1, 2)):
    """Depth, the true instances and the segmentation, cropped to the objects.

    A segment takes the colour of the instance matched to it; dark grey: a
    segment matched to no instance.
    """
    objects = ~np.isin(truth, ignore) | (segments >= 3)
    rows, cols = np.nonzero(objects)
    r0, r1 = max(rows.min() - 40, 0), min(rows.max() + 40, truth.shape[0])
    c0, c1 = max(cols.min() - 40, 0), min(cols.max() + 40, truth.shape[1])
    crop = (slice(r0, r1), slice(c0, c1))
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.2 * (r1 - r0) / (c1 - c0) + 0.6))
    z = np.where(depth > 0, depth, np.nan)[crop]
    axes[0].imshow(z, cmap="viridis")
    axes[0].set_title("depth")
    # each instance in its colour; each segment in the colour of the instance matched to it
    palette = plt.get_cmap("tab10")
    ids = np.unique(truth[~np.isin(truth, ignore)])
    matched = {m["segment"]: m["id"] for m in match_segments(segments, truth, ignore=ignore)}
    for ax, lab, what, colour_of in (
        (axes[1], truth, "true instances", {i: i for i in ids}),
        (axes[2], segments, "segmented", matched),
    ):
        lab = lab[crop].astype(np.int64)
        colour = np.full(lab.shape + (3,), 0.92)
        colour[lab == 0] = 1.0
        colour[lab == 2] = (0.75, 0.68, 0.55)  # the table
        for i in np.unique(lab[~np.isin(lab, ignore)]):
            k = np.searchsorted(ids, colour_of[i]) if i in colour_of else None
            colour[lab == i] = (0.3, 0.3, 0.3) if k is None else palette(k % 10)[:3]
        ax.imshow(colour, interpolation="nearest")
        ax.set_title(what)
    for ax in axes:
        ax.set_axis_off()
    fig.suptitle(title)
    fig.tight_layout()


show(
    scene.depth,
    scene.labels.astype(np.int64),
    segments,
    "synthetic scene: table in brown, objects in colour",
)

# %%
# A real OCID frame
# -----------------
# OCID (Suchi et al., ICRA 2019) is not redistributed with skslice. Its masks
# stop 8-20 mm above the table, about where ``min_height`` (12 mm) starts the
# objects. Objects that touch one another are where depth alone struggles:
# where two objects meet without a crease or a depth jump, they end up in one
# segment.
try:
    repository = Path(__file__).resolve().parent.parent
except NameError:  # run interactively from examples/
    repository = Path.cwd().resolve().parent
ocid = next(
    (
        p / "shared" / "data" / "ocid"
        for p in (repository.parent, repository.parents[1])
        if (p / "shared" / "data" / "ocid").is_dir()
    ),
    repository.parent / "shared",
)
if ocid.is_dir():
    for frame in [
        max((f for f in read_ocid(ocid) if s in str(f.sequence)), key=lambda f: len(f.objects))
        for s in ("cuboid", "mixed")
    ]:
        segments = segment_tabletop(frame.depth)
        ms = match_segments(segments, frame.labels.astype(np.int64), ignore=frame.ignore)
        found = sum(m["iou"] >= 0.7 for m in ms)
        show(
            frame.depth,
            frame.labels.astype(np.int64),
            segments,
            f"OCID {frame.sequence.name} {frame.stem}: {found} of {len(ms)} found with IoU >= 0.7",
            ignore=frame.ignore,
        )
else:
    print(f"no OCID frames in {ocid}: skipping the real frames")
plt.show()
