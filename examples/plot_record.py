"""
The ObjectCloud record
======================

Every stage of skslice takes and returns :class:`skslice.ObjectCloud` records:
one view of one object, its points in metres in the camera frame, which points
lie on an occlusion boundary, and the camera position. This example builds the
visible part of a box — the faces a camera at the origin sees — flags the
points along one edge as an occlusion boundary, and plots the cloud.
"""

# %%
# Build a cloud
# -------------
# A 10 × 6 × 4 cm box, 60 cm in front of the camera. The camera looks along +z,
# so it sees the face at the smallest z and, from slightly off-axis, a side face.
import matplotlib.pyplot as plt
import numpy as np

from skslice import ObjectCloud

rng = np.random.default_rng(0)
n = 1500
front = np.column_stack([rng.uniform(0.0, 0.10, n), rng.uniform(0.0, 0.06, n), np.full(n, 0.60)])
side = np.column_stack(
    [np.full(n // 2, 0.0), rng.uniform(0.0, 0.06, n // 2), rng.uniform(0.60, 0.64, n // 2)]
)
points = np.vstack([front, side]) + [0.05, 0.02, 0.0]

# Points within 5 mm of the right edge border a closer object: an occlusion boundary.
boundary = points[:, 0] > points[:, 0].max() - 0.005
cloud = ObjectCloud(points, boundary=boundary, instance_id=3)
print(cloud)
print("points:", cloud.n_points, "occluded:", cloud.occluded)

# %%
# Derive a record
# ---------------
# Records are immutable: ``replace`` returns a new one with some fields changed.
unknown = cloud.replace(boundary=None, occluded=None)
print("occluded after replace:", unknown.occluded)

# %%
# Plot the points
# ---------------
fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
p = cloud.points
ax.scatter(p[~boundary, 0], p[~boundary, 2], -p[~boundary, 1], s=1, c="tab:blue", label="object")
ax.scatter(p[boundary, 0], p[boundary, 2], -p[boundary, 1], s=2, c="tab:red", label="boundary")
ax.scatter([0], [0], [0], marker="^", s=60, c="k", label="camera")
ax.set_xlabel("x (m)")
ax.set_ylabel("z (m, depth)")
ax.set_zlabel("-y (m, up)")
ax.legend(loc="upper left")
ax.set_title("One view of one object")
plt.show()
