"""Library files: a fitted pipeline and what it was trained on, safe to share.

A library file is a skops file (:mod:`skops.io`: no pickle, every type checked
before anything is built) of the fitted pipeline, plus a ``skslice.json``
member with the metadata: the format name, the skslice version that wrote it,
when, the objects and the training configuration. Files are written to a
temporary file in the same folder and then renamed over the target, so an
interrupted write never leaves a half-written file in place of a good one.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import json
import os
import tempfile
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._config import TrainingConfig

__all__ = ["LIBRARY_FORMAT", "LIBRARY_TYPES", "LibraryFile", "load_library", "save_library"]

#: The ``format`` of skslice's library files.
LIBRARY_FORMAT = "skslice-library"

#: The metadata member of a library file.
METADATA = "skslice.json"

#: Types a library file may hold beyond those skops trusts by default: skslice's
#: steps and records, and scikit-learn's internals of the default classifiers.
LIBRARY_TYPES = (
    "skslice._images.PersistenceImager",
    "skslice._library.ObjectUnityLibrary",
    "skslice._library._Constant",
    "skslice._library._Tempered",
    "skslice._calibration.TemperatureScaling",
    "skslice._size.SizeModel",
    "skslice._open_set.KnownScore",
    "skslice._open_set.FeatureNovelty",
    "skslice._noise.DepthNoise",
    "skslice._sensor.SensorModel",
    "skslice._normalize.ViewNormalizer",
    "skslice._persistence.SlicePersistence",
    "skslice._slicing.Slicer",
    "skslice.training._config.TrainingConfig",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn.ensemble._hist_gradient_boosting.binning._BinMapper",
    "sklearn._loss.loss.HalfMultinomialLoss",
    "sklearn._loss.loss.HalfBinomialLoss",
    "sklearn._loss.link.MultinomialLogit",
    "sklearn._loss.link.LogitLink",
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._SigmoidCalibration",
    "sklearn.frozen._frozen.FrozenEstimator",
)


@dataclass(frozen=True, eq=False)
class LibraryFile:
    """A library read by :func:`load_library`: the pipeline and its metadata.

    Parameters
    ----------
    pipeline : Pipeline
        The fitted :func:`~skslice.slicing_pipeline`.
    objects : list of str
        The objects it tells apart.
    training : dict or None
        The training configuration, as :meth:`TrainingConfig.to_dict` gives it.
    skslice_version : str
        The skslice version that wrote the file.
    created : str or None
        When, ISO 8601 (UTC).
    path : pathlib.Path
        The file.

    Examples
    --------
    >>> import os, tempfile
    >>> import open3d as o3d
    >>> import skslice
    >>> from skslice.training import TrainingConfig, load_library, save_library, train_library
    >>> meshes = {"box": o3d.geometry.TriangleMesh.create_box(0.12, 0.08, 0.05),
    ...           "can": o3d.geometry.TriangleMesh.create_cylinder(0.035, 0.12)}
    >>> cfg = TrainingConfig(azimuth_step=120, elevation_step=80, mirror=False, view_sets=None)
    >>> pipe = train_library(meshes, cfg)
    >>> lib = load_library(save_library(pipe, os.path.join(tempfile.mkdtemp(), "lib.skops")))
    >>> lib.path.name, lib.objects, lib.skslice_version == skslice.__version__
    ('lib.skops', ['box', 'can'], True)
    >>> lib.training["azimuth_step"], lib.training["mirror"]
    (120.0, False)
    """

    pipeline: Any = field(repr=False)
    objects: list
    training: dict | None
    skslice_version: str
    created: str | None
    path: Path


def _version() -> str:
    from .. import __version__

    return __version__


def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file next to ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def save_library(
    pipeline,
    path: str | os.PathLike,
    *,
    objects: list | None = None,
    config: TrainingConfig | None = None,
) -> Path:
    """Write a fitted pipeline as a library file (skops, with metadata).

    Parameters
    ----------
    pipeline : Pipeline
        A fitted :func:`~skslice.slicing_pipeline` (as :func:`train_library`
        returns it).
    path : str or path-like
        The file to write (its folder is created); an existing file is
        replaced only once the new one is complete.
    objects : list of str, default=None
        The objects; None: the pipeline's classes.
    config : TrainingConfig, default=None
        The training configuration; None: the pipeline's ``training_config_``
        when it has one.

    Returns
    -------
    path : pathlib.Path
        ``path`` as a path, once the file is complete.

    Examples
    --------
    >>> import tempfile, os
    >>> from skslice.datasets import load_meshes
    >>> from skslice.training import TrainingConfig, load_library, save_library, train_library
    >>> cfg = TrainingConfig(azimuth_step=120, elevation_step=80, mirror=False, view_sets=None)
    >>> pipe = train_library(load_meshes(["058_golf_ball", "077_rubiks_cube"]), cfg)
    >>> path = save_library(pipe, os.path.join(tempfile.mkdtemp(), "lib.skops"))
    >>> lib = load_library(path)
    >>> lib.objects, lib.training["azimuth_step"]
    (['058_golf_ball', '077_rubiks_cube'], 120.0)
    """
    import skops.io as sio

    if not hasattr(pipeline, "classes_"):
        raise ValueError("save_library needs a fitted pipeline (train_library returns one)")
    if config is None:
        config = getattr(pipeline, "training_config_", None)
    if config is not None and not isinstance(config, TrainingConfig):
        raise TypeError(f"config must be a TrainingConfig or None, got {type(config).__name__}")
    objects = [str(o) for o in (pipeline.classes_ if objects is None else objects)]
    metadata = {
        "format": LIBRARY_FORMAT,
        "skslice_version": _version(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "objects": objects,
        "training": None if config is None else config.to_dict(),
    }
    buffer = io.BytesIO(sio.dumps(pipeline))
    with zipfile.ZipFile(buffer, "a", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(METADATA, json.dumps(metadata, indent=2))
    path = Path(path)
    _atomic_write(path, buffer.getvalue())
    return path


def _unreadable(path: Path, exc: BaseException) -> ValueError:
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return ValueError(
        f"library file {str(path)!r} is not readable ({type(exc).__name__}: {msg}); "
        "train it again with 'skslice train'"
    )


def _check_metadata(path: Path, meta: Any) -> dict:
    if not isinstance(meta, dict) or meta.get("format") != LIBRARY_FORMAT:
        raise ValueError(f"{str(path)!r} is not an skslice library (written by 'skslice train')")
    version = meta.get("skslice_version")
    if version != _version():
        raise ValueError(
            f"library {str(path)!r} was written by skslice {version}, this is skslice "
            f"{_version()}: train it again with 'skslice train'"
        )
    return meta


def _load_skops(path: Path, trusted: bool) -> tuple[dict, Any]:
    import skops.io as sio

    try:
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
            if METADATA not in names:
                raise ValueError(
                    f"{str(path)!r} is not an skslice library (written by 'skslice train')"
                )
            meta = json.loads(zf.read(METADATA))
    except (zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise _unreadable(path, exc) from None
    meta = _check_metadata(path, meta)
    data = path.read_bytes()  # read once: skops reads a file's members one open at a time
    try:
        # one pass: skops refuses any type beyond its defaults and skslice's
        return meta, _skops_loads(sio, data, sorted(LIBRARY_TYPES))
    except sio.exceptions.UntrustedTypesFoundException:
        pass
    except Exception as exc:
        raise _unreadable(path, exc) from None
    try:
        untrusted = sio.get_untrusted_types(data=data)
    except Exception as exc:
        raise _unreadable(path, exc) from None
    if not trusted:
        unexpected = sorted(t for t in untrusted if t not in LIBRARY_TYPES)
        raise ValueError(
            f"library {str(path)!r} holds types that skslice's libraries do not: "
            f"{', '.join(unexpected)}; it may have been tampered with. Load it only if you "
            "trust its source (load_library(..., trusted=True), or --trusted)"
        )
    try:
        return meta, _skops_loads(sio, data, untrusted)
    except Exception as exc:
        raise _unreadable(path, exc) from None


def _skops_loads(sio, data: bytes, trusted: list) -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sio.loads(data, trusted=trusted)


def _load_pickle(path: Path, trusted: bool) -> tuple[dict, Any]:
    import joblib

    if not trusted:
        raise ValueError(
            f"library file {str(path)!r} is not a skops file: a joblib (pickle) library of an "
            "older skslice runs any code it holds when loaded. Load it only if you trust its "
            "source (load_library(..., trusted=True), or --trusted), or train it again with "
            "'skslice train'"
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = joblib.load(path)
    except Exception as exc:
        raise _unreadable(path, exc) from None
    if not isinstance(data, dict):
        raise ValueError(f"{str(path)!r} is not an skslice library (written by 'skslice train')")
    meta = _check_metadata(path, {k: v for k, v in data.items() if k != "pipeline"})
    return meta, data.get("pipeline")


def load_library(path: str | os.PathLike, *, trusted: bool = False) -> LibraryFile:
    """Read a library file written by :func:`save_library` (or ``skslice train``).

    Parameters
    ----------
    path : str or path-like
        The file.
    trusted : bool, default=False
        Load types that skslice's libraries do not hold, and joblib (pickle)
        files of older skslice versions. Both can run any code when loaded:
        only for files from a source you trust.

    Returns
    -------
    library : LibraryFile
        The fitted pipeline, ready to ``predict``, with the file's metadata (objects,
        training configuration, skslice version, creation time).

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        For a file that is not a library, is unreadable, was written by another
        skslice version (naming both), holds unexpected types, or is a pickle,
        unless ``trusted``.

    Examples
    --------
    >>> from skslice.training import load_library
    >>> load_library("no-such-library.skops")
    Traceback (most recent call last):
    ...
    FileNotFoundError: library file 'no-such-library.skops' does not exist
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"library file {str(path)!r} does not exist")
    if zipfile.is_zipfile(path):
        meta, pipeline = _load_skops(path, trusted)
    else:
        meta, pipeline = _load_pickle(path, trusted)
    return LibraryFile(
        pipeline=pipeline,
        objects=list(meta.get("objects", [])),
        training=meta.get("training"),
        skslice_version=str(meta.get("skslice_version")),
        created=meta.get("created"),
        path=path,
    )
