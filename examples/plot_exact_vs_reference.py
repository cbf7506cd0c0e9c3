"""
Exact against the references: gudhi and persim
==============================================

skslice computes two things in closed form, for all slices of all clouds at
once, and checks each against a literal reference:

* the slice persistence diagrams (``SlicePersistence(method="exact")``)
  against the filtration built from its definition with gudhi
  (``method="gudhi"``): one point per non-empty column, born at the column's
  position, with persistence the column's height — see :doc:`/method`;
* the persistence images (:class:`~skslice.PersistenceImager`, exact pixel
  integrals of the Gaussians with error functions) against persim's
  ``PersistenceImager`` on the same pixel grid and kernel.

This example renders views of a few bundled YCB meshes, compares the outputs
and times both sides.
"""

# %%
# Views to compare on
# -------------------
import time

import matplotlib.pyplot as plt
import numpy as np
import persim

from skslice import PersistenceImager, SlicePersistence, Slicer, ViewNormalizer, render_view
from skslice.datasets import load_meshes

meshes = load_meshes(["003_cracker_box", "006_mustard_bottle", "025_mug", "035_power_drill"])
clouds = [
    render_view(m, az, el, name=n)
    for n, m in meshes.items()
    for az, el in [(0, 90), (60, 50), (200, 120)]
]
sliced = Slicer().fit_transform(ViewNormalizer().fit_transform(clouds))
n_slices = sum(c.n_slices for c in sliced)
print(
    f"{len(clouds)} views, {n_slices} slices, "
    f"{sum(len(s) for c in sliced for s in c.slices)} slice points"
)


def best_of(f, repeat=3):
    """Best wall time of ``repeat`` calls, and the last result."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


# %%
# Diagrams: the closed form against gudhi
# ---------------------------------------
t_exact, exact = best_of(lambda: SlicePersistence(method="exact").fit_transform(sliced))
t_gudhi, ref = best_of(lambda: SlicePersistence(method="gudhi").fit_transform(sliced), 1)
same = all(
    np.array_equal(a, b) for e, r in zip(exact, ref) for a, b in zip(e.diagrams, r.diagrams)
)
print(
    f"diagrams equal: {same}; exact {1e3 * t_exact:.1f} ms, gudhi {1e3 * t_gudhi:.0f} ms, "
    f"ratio {t_gudhi / t_exact:.0f}x"
)

# %%
# Images: ours against persim
# ---------------------------
# The same grid (30 × 30 pixels of 1 cm over (0, 0.3) m), the same Gaussian
# (covariance ``bandwidth**2`` times the identity), the same linear weight.
# persim takes (birth, death) diagrams one at a time.
imager = PersistenceImager().fit(exact)
t_ours, batch = best_of(lambda: imager.transform(exact))
ours = np.asarray(batch)
bw = imager.bandwidth
pim = persim.PersistenceImager(
    birth_range=imager.birth_range,
    pers_range=imager.persistence_range,
    pixel_size=imager.pixel_size,
    kernel_params={"sigma": [[bw**2, 0.0], [0.0, bw**2]]},
)
flat = [d for rec in exact for d in rec.diagrams]


def persim_images():
    """Return persim's image of every diagram (zeros for an empty one)."""
    return [pim.transform([d])[0] if len(d) else np.zeros(pim.resolution) for d in flat]


t_persim, theirs = best_of(persim_images, 1)
npix = int(np.prod(imager.image_shape_))
errors, at = [], 0
for i, rec in enumerate(exact):
    for j in range(rec.n_slices):
        mine = ours[i, j * npix : (j + 1) * npix]
        errors.append(np.abs(mine - theirs[at].ravel()).max() / max(theirs[at].max(), 1e-300))
        at += 1
print(f"grids: ours {imager.image_shape_}, persim {tuple(pim.resolution)}")
print(f"largest difference, relative to the image's maximum: {max(errors):.1e}")
print(
    f"images: ours {1e3 * t_ours:.1f} ms, persim {1e3 * t_persim:.0f} ms, "
    f"ratio {t_persim / t_ours:.0f}x"
)

# %%
# One slice, side by side
# -----------------------
# The slice with the most diagram points.
at = int(np.argmax([len(d) for d in flat]))
i = next(i for i in range(len(exact)) if sum(r.n_slices for r in exact[: i + 1]) > at)
j = at - sum(r.n_slices for r in exact[:i])
mine = ours[i, j * npix : (j + 1) * npix].reshape(imager.image_shape_)
fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
extent = (*imager.birth_range, *imager.persistence_range)
for ax, img, title in [(axes[0], mine, "skslice"), (axes[1], theirs[at], "persim")]:
    im = ax.imshow(img.T, origin="lower", extent=extent, cmap="magma")
    ax.set_title(title)
    ax.set_xlabel("birth (m)")
    fig.colorbar(im, ax=ax, shrink=0.8)
axes[0].set_ylabel("persistence (m)")
im = axes[2].imshow((mine - theirs[at]).T, origin="lower", extent=extent, cmap="coolwarm")
axes[2].set_title("difference")
axes[2].set_xlabel("birth (m)")
fig.colorbar(im, ax=axes[2], shrink=0.8)
fig.tight_layout()

# %%
# Speed
# -----
fig, ax = plt.subplots(figsize=(6, 2.6))
labels = ["diagrams: gudhi", "diagrams: exact", "images: persim", "images: skslice"]
times = np.array([t_gudhi, t_exact, t_persim, t_ours]) * 1e3
ax.barh(labels, times, color=["tab:gray", "tab:blue", "tab:gray", "tab:blue"])
ax.set_xscale("log")
ax.set_xlabel(f"milliseconds for {len(clouds)} views ({n_slices} slices), log scale")
ax.invert_yaxis()
fig.tight_layout()
plt.show()
