"""From a depth frame (and its instance labels, or a segmentation) to one ObjectCloud per object."""

from ._extract import extract_objects
from ._match import match_segments
from ._segment import segment_tabletop
from ._table import TablePlane, fit_table_plane

__all__: list[str] = ["TablePlane", "extract_objects", "fit_table_plane", "match_segments",
                      "segment_tabletop"]
