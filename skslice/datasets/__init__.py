"""Data for skslice: bundled meshes, training views, the OCID reader, synthetic scenes."""

from ._meshes import BUNDLED_MESHES, load_meshes
from ._training import make_training_views

__all__: list[str] = ["BUNDLED_MESHES", "load_meshes", "make_training_views"]
