"""Data for skslice: bundled meshes, training views, the OCID reader, synthetic scenes."""

from .._labels import FLOOR_IGNORE, TABLE_IGNORE
from ._meshes import BENCHMARK_OBJECTS, BUNDLED_MESHES, load_meshes, mesh_names
from ._occlusion import occlude_views
from ._ocid import OCIDFrame, read_ocid, read_png, write_ocid
from ._scenes import Scene, SceneObject, make_cluttered_scenes
from ._table_views import make_table_views
from ._training import make_training_views

__all__: list[str] = [
    "BENCHMARK_OBJECTS",
    "BUNDLED_MESHES",
    "FLOOR_IGNORE",
    "TABLE_IGNORE",
    "OCIDFrame",
    "Scene",
    "SceneObject",
    "load_meshes",
    "make_cluttered_scenes",
    "make_table_views",
    "make_training_views",
    "mesh_names",
    "occlude_views",
    "read_ocid",
    "read_png",
    "write_ocid",
]
