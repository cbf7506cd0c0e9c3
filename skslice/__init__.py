"""skslice: slicing-based topological descriptors for recognising occluded objects.

The method of Samani & Banerjee, *Topologically Persistent Features-based Object
Recognition in Cluttered Indoor Environments*, as scikit-learn estimators:
:class:`ViewNormalizer` → :class:`Slicer` → :class:`SlicePersistence` →
:class:`PersistenceImager` → :class:`ObjectUnityLibrary`, or all of them at once
with :func:`slicing_pipeline`. :mod:`skslice.datasets` holds the data (meshes,
training views, OCID frames, synthetic scenes), :mod:`skslice.scene` turns a
frame into object clouds, :mod:`skslice.training` trains and saves libraries,
and :mod:`skslice.evaluation` recognises frames and scores the answers.
"""

from ._calibration import (
    accuracy_at_coverage,
    brier_score,
    calibration_summary,
    expected_calibration_error,
    reliability_bins,
)
from ._camera import Intrinsics
from ._cloud import ObjectCloud
from ._descriptor import DescriptorBatch
from ._images import PersistenceImager
from ._library import (
    UNKNOWN_THRESHOLD,
    ObjectUnityLibrary,
    default_estimator,
    published_estimator,
)
from ._noise import DepthNoise
from ._normalize import ViewNormalizer
from ._parallel import fit_in_chunks, transform_in_chunks
from ._persistence import SliceDiagrams, SlicePersistence, exact_diagrams, gudhi_diagram
from ._pipeline import slicing_pipeline
from ._render import render_view, viewpoint_grid
from ._sensor import SensorModel
from ._slicing import Slicer
from ._view_sets import candidate_view_sets, geometric_view_set, viewpoint_view_sets

#: The skslice version (the only place it is written; pyproject.toml reads it from here).
__version__ = "0.2.0"

__all__ = [
    "UNKNOWN_THRESHOLD",
    "DepthNoise",
    "DescriptorBatch",
    "Intrinsics",
    "ObjectCloud",
    "ObjectUnityLibrary",
    "PersistenceImager",
    "SensorModel",
    "SliceDiagrams",
    "SlicePersistence",
    "Slicer",
    "ViewNormalizer",
    "__version__",
    "accuracy_at_coverage",
    "brier_score",
    "calibration_summary",
    "candidate_view_sets",
    "default_estimator",
    "exact_diagrams",
    "expected_calibration_error",
    "fit_in_chunks",
    "geometric_view_set",
    "gudhi_diagram",
    "published_estimator",
    "reliability_bins",
    "render_view",
    "slicing_pipeline",
    "transform_in_chunks",
    "viewpoint_grid",
    "viewpoint_view_sets",
]
