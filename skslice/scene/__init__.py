"""From a depth frame and its instance labels to one ObjectCloud per object."""

from ._extract import extract_objects
from ._table import TablePlane, fit_table_plane

__all__: list[str] = ["TablePlane", "extract_objects", "fit_table_plane"]
