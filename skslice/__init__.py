"""skslice: slicing-based topological descriptors for recognising occluded objects.

The method of Samani & Banerjee, *Topologically Persistent Features-based Object
Recognition in Cluttered Indoor Environments*, as scikit-learn estimators:
:class:`ViewNormalizer` → :class:`Slicer` → :class:`SlicePersistence` →
:class:`PersistenceImager` → :class:`ObjectUnityLibrary`.
"""

from ._camera import Intrinsics
from ._cloud import ObjectCloud
from ._descriptor import DescriptorBatch
from ._images import PersistenceImager
from ._normalize import ViewNormalizer, geometric_view_set
from ._persistence import SliceDiagrams, SlicePersistence
from ._slicing import Slicer

__version__ = "0.1.0"

__all__ = [
    "DescriptorBatch",
    "Intrinsics",
    "PersistenceImager",
    "ObjectCloud",
    "SliceDiagrams",
    "SlicePersistence",
    "Slicer",
    "ViewNormalizer",
    "__version__",
    "geometric_view_set",
]
