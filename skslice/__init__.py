"""skslice: slicing-based topological descriptors for recognising occluded objects.

The method of Samani & Banerjee, *Topologically Persistent Features-based Object
Recognition in Cluttered Indoor Environments*, as scikit-learn estimators:
:class:`ViewNormalizer` → :class:`Slicer` → :class:`SlicePersistence` →
:class:`PersistenceImager` → :class:`ObjectUnityLibrary`.
"""

from ._camera import Intrinsics
from ._cloud import ObjectCloud
from ._render import DepthNoise, render_view, viewpoint_grid, viewpoint_view_sets

__version__ = "0.1.0"

__all__ = [
    "DepthNoise",
    "Intrinsics",
    "ObjectCloud",
    "__version__",
    "render_view",
    "viewpoint_grid",
    "viewpoint_view_sets",
]
