"""OCID's label conventions: the label ids that are not objects.

An OCID label image holds 0 where the sensor has no depth, 1 for the
background, 2 for the table in table-top scenes, and the objects' instance ids
from 3 (from 2 in floor scenes, where 1 is the floor). The synthetic scenes of
:func:`skslice.datasets.make_cluttered_scenes` follow the table-top layout.
"""

__all__ = [
    "BACKGROUND_LABEL",
    "FIRST_OBJECT_LABEL",
    "FLOOR_IGNORE",
    "NO_DEPTH_LABEL",
    "TABLE_IGNORE",
    "TABLE_LABEL",
]

#: No depth reading.
NO_DEPTH_LABEL = 0
#: The background (the floor beyond the table; the floor itself in floor scenes).
BACKGROUND_LABEL = 1
#: The table top, in table-top scenes.
TABLE_LABEL = 2
#: The first object instance id of a table-top scene.
FIRST_OBJECT_LABEL = 3

#: The label ids that are not objects in table-top scenes: ``(0, 1, 2)``.
TABLE_IGNORE = (NO_DEPTH_LABEL, BACKGROUND_LABEL, TABLE_LABEL)
#: The label ids that are not objects in floor scenes: ``(0, 1)``.
FLOOR_IGNORE = (NO_DEPTH_LABEL, BACKGROUND_LABEL)
