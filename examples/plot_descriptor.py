"""
The descriptor of one object
============================

This example follows one depth view of a YCB object — the mustard bottle, one
of the meshes bundled with skslice — through the four transformers that make
its descriptor:

1. :class:`~skslice.ViewNormalizer` rotates the cloud into the frame of its
   bounding box and turns it by 45° about y;
2. :class:`~skslice.Slicer` cuts it along z into slices 4 cm thick;
3. :class:`~skslice.SlicePersistence` gives each slice a persistence diagram:
   one point per 1 cm column of the slice, born at the column's position, with
   persistence the column's height;
4. :class:`~skslice.PersistenceImager` turns each diagram into a persistence
   image. The images, flattened in slice order, are the descriptor.
"""

# %%
# Render a view
# -------------
# :func:`skslice.render_view` raycasts the mesh with OCID's camera and
# back-projects the depth pixels into a cloud in the camera frame (metres).
import matplotlib.pyplot as plt
import numpy as np

from skslice import PersistenceImager, SlicePersistence, Slicer, ViewNormalizer, render_view
from skslice.datasets import load_meshes

mesh = load_meshes("006_mustard_bottle")["006_mustard_bottle"]
cloud, depth, mask = render_view(mesh, azimuth=30, elevation=70, distance=1.0, return_depth=True)
print(cloud)

fig, ax = plt.subplots(figsize=(5, 4))
rows, cols = np.nonzero(mask)
window = np.s_[rows.min() - 10 : rows.max() + 10, cols.min() - 10 : cols.max() + 10]
shown = np.where(mask, depth, np.nan)[window]
im = ax.imshow(shown, cmap="viridis")
fig.colorbar(im, ax=ax, label="depth (m)")
ax.set_title("The rendered depth view")
ax.set_axis_off()

# %%
# Normalise and slice
# -------------------
normalized = ViewNormalizer().fit_transform([cloud])
sliced = Slicer(thickness=0.04).fit_transform(normalized)
diagrammed = SlicePersistence(column_width=0.01).fit_transform(sliced)
record = diagrammed[0]
print("box extent (m):", np.round(record.box_extent, 3), "viewed face:", record.viewed_face)
print("slices:", record.n_slices, "points per slice:", [len(s) for s in record.slices])

p = normalized[0].points
band = np.floor(p[:, 2] / 0.04).astype(int)
fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=band, cmap="tab10", s=1, vmin=0, vmax=9)
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_zlabel("z (m)")
ax.set_title("The normalised cloud, coloured by slice")

# %%
# The filtration of one slice
# ---------------------------
# Inside a slice, x is binned into columns of width :math:`\sigma_2` = 1 cm.
# Column :math:`j` gets an *origin* point at its lowest y and a *termination*
# point at its highest y, both at :math:`x_j = (j + 1)\sigma_2`. Slice and
# origin points of the column are born at :math:`x_j`; the termination points
# form one component born at 0. The column's component can only reach it by
# the origin–termination edge, at :math:`x_j + h_j`: the column's diagram
# point is :math:`(x_j, x_j + h_j)`, of persistence :math:`h_j`, the
# column's height.
xy = record.slices[1]
col = np.floor(xy[:, 0] / 0.01).astype(int)
heights = {j: np.ptp(xy[col == j, 1]) for j in np.unique(col)}
shown_cols = [j for j, h in heights.items() if h > 0.01][:4]
fig, ax = plt.subplots(figsize=(7.5, 4))
for j in shown_cols:
    pts = xy[col == j]
    xj = (j + 1) * 0.01
    lo, hi = pts[:, 1].min(), pts[:, 1].max()
    first = j == shown_cols[0]
    ax.scatter(pts[:, 0], pts[:, 1], s=3, c="tab:blue", label="slice points" if first else None)
    ax.plot([xj, xj], [lo, hi], c="tab:red", lw=1)
    ax.scatter(
        [xj],
        [lo],
        marker="^",
        s=50,
        c="tab:green",
        zorder=3,
        label="origin point" if first else None,
    )
    ax.scatter(
        [xj],
        [hi],
        marker="s",
        s=40,
        c="tab:purple",
        zorder=3,
        label="termination point" if first else None,
    )
    ax.annotate(
        f"$h_{{{j}}}$ = {100 * (hi - lo):.1f} cm",
        (xj, lo + 0.3 * (hi - lo)),
        xytext=(4, 0),
        textcoords="offset points",
        fontsize=8,
        color="tab:red",
    )
    ax.axvspan(j * 0.01, (j + 1) * 0.01, color="0.93" if j % 2 else "0.97", zorder=0)
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title("Slice 1: the first columns")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
fig.tight_layout()

# %%
# Each slice, its diagram and its image
# -------------------------------------
# Left: the slice's points in the (x, y) plane with the 1 cm columns; the
# vertical bar of each column is its height, the persistence of its diagram
# point. Middle: the diagram in the (birth, persistence) plane. Right: the
# persistence image (Gaussian of standard deviation 6.3 mm, weight linear in
# persistence, integrated over 1 cm pixels).
imager = PersistenceImager().fit(diagrammed)
descriptor = imager.transform(diagrammed)
images = np.asarray(descriptor).reshape(imager.n_slices_, *imager.image_shape_)
print("descriptor:", descriptor.shape, "image per slice:", imager.image_shape_)

b_lo, b_hi = imager.birth_range
p_lo, p_hi = imager.persistence_range
n = record.n_slices
fig, axes = plt.subplots(n, 3, figsize=(9, 2.6 * n), squeeze=False)
for i in range(n):
    xy, dgm = record.slices[i], record.diagrams[i]
    ax = axes[i, 0]
    ax.scatter(xy[:, 0], xy[:, 1], s=1, c="tab:blue")
    if len(xy):
        col = np.floor(xy[:, 0] / 0.01).astype(int)
        for edge in np.arange(col.min(), col.max() + 2) * 0.01:
            ax.axvline(edge, c="0.85", lw=0.5, zorder=0)
        for j in np.unique(col):
            y = xy[col == j, 1]
            ax.plot([(j + 0.5) * 0.01] * 2, [y.min(), y.max()], c="tab:red", lw=0.8)
    ax.set_aspect("equal")
    ax.set_ylabel(f"slice {i}\ny (m)")
    ax = axes[i, 1]
    ax.scatter(dgm[:, 0], dgm[:, 1] - dgm[:, 0], s=8, c="tab:red")
    ax.set_xlim(b_lo, b_hi)
    ax.set_ylim(p_lo, p_hi)
    ax.set_ylabel("persistence")
    ax = axes[i, 2]
    ax.imshow(images[i].T, origin="lower", extent=(b_lo, b_hi, p_lo, p_hi), cmap="magma")
axes[-1, 0].set_xlabel("x (m)")
axes[-1, 1].set_xlabel("birth")
axes[-1, 2].set_xlabel("birth")
axes[0, 0].set_title("slice points and columns")
axes[0, 1].set_title("persistence diagram")
axes[0, 2].set_title("persistence image")
fig.tight_layout()

# %%
# The descriptor
# --------------
# All slices' images, flattened and concatenated: one row of
# ``n_slices × pixels`` numbers per view, which any scikit-learn estimator
# takes (``np.asarray(descriptor)``). A view with fewer slices than the
# descriptor holds is padded with ones.
fig, ax = plt.subplots(figsize=(9, 1.6))
ax.imshow(np.asarray(descriptor), aspect="auto", cmap="magma", interpolation="nearest")
for i in range(1, imager.n_slices_):
    ax.axvline(i * images[0].size - 0.5, c="w", lw=0.5)
ax.set_yticks([])
ax.set_xlabel("feature (slice by slice)")
ax.set_title("The descriptor of the view")
fig.tight_layout()
plt.show()
