"""Training libraries from meshes, and library files that are safe to share.

:class:`TrainingConfig` says how the training views are made (and the
pipeline's parameters); :func:`train_library` renders them and fits
:func:`skslice.slicing_pipeline`; :func:`save_library` and
:func:`load_library` write and read library files (skops, with metadata);
:func:`parse_pipeline_params` reads pipeline parameters written as text.
"""

from ._config import TrainingConfig
from ._files import LIBRARY_FORMAT, LIBRARY_TYPES, LibraryFile, load_library, save_library
from ._params import parse_pipeline_params
from ._train import train_library, training_groups, training_set, training_view_kinds

__all__: list[str] = [
    "LIBRARY_FORMAT",
    "LIBRARY_TYPES",
    "LibraryFile",
    "TrainingConfig",
    "load_library",
    "parse_pipeline_params",
    "save_library",
    "train_library",
    "training_groups",
    "training_set",
    "training_view_kinds",
]
