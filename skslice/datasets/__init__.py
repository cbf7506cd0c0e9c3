"""Data for skslice: bundled meshes, training views, the OCID reader, synthetic scenes."""

__all__: list[str] = []
