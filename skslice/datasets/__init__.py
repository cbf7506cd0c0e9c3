"""Data for skslice: bundled meshes, training views, the OCID reader, synthetic scenes."""

from ._ocid import OCIDFrame, read_ocid, write_ocid
from ._scenes import Scene, SceneObject, make_cluttered_scenes

__all__: list[str] = [
    "OCIDFrame",
    "Scene",
    "SceneObject",
    "make_cluttered_scenes",
    "read_ocid",
    "write_ocid",
]
