"""From a depth frame (with its instance labels, or segmented) to one ObjectCloud per object."""

from ._extract import extract_objects
from ._match import match_segments
from ._register import MeshMatch, match_mesh, table_frame
from ._segment import segment_tabletop
from ._table import TablePlane, fit_table_plane

__all__: list[str] = [
    "MeshMatch",
    "TablePlane",
    "extract_objects",
    "fit_table_plane",
    "match_mesh",
    "match_segments",
    "segment_tabletop",
    "table_frame",
]
