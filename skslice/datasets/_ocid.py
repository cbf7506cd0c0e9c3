"""Reading and writing frames in the layout of OCID (Suchi et al., ICRA 2019).

OCID lays frames out as
``<subset>/{table,floor}/{top,bottom}/{cuboid,curved,mixed}/seqNN/{rgb,depth,label,pcd}/
result_<timestamp>.png``: depth is uint16 millimetres (0 = no reading), label
uint16 instance ids (table scenes: 0 no depth, 1 background, 2 table, objects
from 3; floor scenes: 0 no depth, 1 floor, objects from 2).
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._labels import FLOOR_IGNORE, TABLE_IGNORE

__all__ = ["OCIDFrame", "occlusion_level", "read_ocid", "read_png", "write_ocid"]

_TS = re.compile(r"(\d{4})-(\d{2})-(\d{2})-(\d{2})-(\d{2})-(\d{2})")


@dataclass(frozen=True, eq=False)
class OCIDFrame:
    """One frame of an OCID-style sequence.

    Parameters
    ----------
    sequence : pathlib.Path
        The sequence folder (the one holding ``depth/`` and ``label/``).
    stem : str
        The frame's file stem, e.g. ``result_2018-08-24-13-38-59``.
    depth : ndarray of shape (height, width), uint16
        Depth in millimetres, 0 = no reading.
    labels : ndarray of shape (height, width), uint16
        Instance ids.
    rgb : ndarray of shape (height, width, 3), uint8, or None, default=None
        The colour image, when the sequence has one.
    objects : mapping of int to str, default={}
        Object name of each annotated instance id in this frame.
    annotations : tuple of dict, default=()
        The annotation rows of this frame, all columns kept (values as strings,
        ``label_id`` as int).
    ignore : tuple of int, default=(0, 1, 2)
        Label ids that are not objects: ``(0, 1, 2)`` in table scenes,
        ``(0, 1)`` in floor scenes (a sequence is a floor scene when a folder
        of its path is called ``floor``).

    Examples
    --------
    >>> import numpy as np
    >>> from pathlib import Path
    >>> from skslice.datasets import OCIDFrame
    >>> labels = np.array([[0, 2, 3], [2, 3, 4]], dtype=np.uint16)
    >>> frame = OCIDFrame(Path("seq01"), "result_0", np.zeros((2, 3), np.uint16), labels,
    ...                   objects={3: "banana", 4: "apple"})
    >>> frame.scene_type, frame.instance_ids
    ('table', [3, 4])
    """

    sequence: Path
    stem: str
    depth: np.ndarray = field(repr=False)
    labels: np.ndarray = field(repr=False)
    rgb: np.ndarray | None = field(default=None, repr=False)
    objects: Any = field(default_factory=dict)
    annotations: tuple = field(default=(), repr=False)
    ignore: tuple = TABLE_IGNORE

    @property
    def scene_type(self) -> str:
        """``"table"`` or ``"floor"``."""
        return "floor" if self.ignore == FLOOR_IGNORE else "table"

    @property
    def instance_ids(self) -> list[int]:
        """The object instance ids present in ``labels`` (not in ``ignore``)."""
        ids = np.unique(self.labels)
        return [int(i) for i in ids if int(i) not in self.ignore]


def read_png(path: str | os.PathLike, kind: str = "depth") -> np.ndarray:
    """Read an OCID PNG: ``kind`` "depth" or "label" (16-bit, one channel) or "rgb".

    Parameters
    ----------
    path : path
        The PNG file.
    kind : {"depth", "label", "rgb"}, default="depth"
        What the file holds: a 16-bit single-channel depth image (millimetres), a
        single-channel label image (instance ids, 8 or 16 bit), or a colour image (grey or
        RGBA images are converted to RGB).

    Returns
    -------
    image : ndarray of shape (height, width) of uint16, or (height, width, 3) of uint8
        The depth in millimetres (0 = no reading) or the label ids; for ``kind="rgb"``
        the colour image.

    Raises
    ------
    ValueError
        Naming the file, when it cannot be read or does not hold what ``kind`` says: a
        depth image that is not 16-bit single-channel (an 8-bit depth would silently lose
        its millimetres), a label image with several channels, values outside 0..65535.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from PIL import Image
    >>> from skslice.datasets import read_png
    >>> path = os.path.join(tempfile.mkdtemp(), "d.png")
    >>> Image.fromarray(np.array([[1000, 0]], dtype=np.uint16)).save(path)
    >>> read_png(path)
    array([[1000,    0]], dtype=uint16)
    """
    from PIL import Image

    path = Path(path)
    try:
        with Image.open(path) as im:
            mode = im.mode
            arr = np.array(im)
    except (OSError, SyntaxError) as exc:
        raise ValueError(f"cannot read {kind} image {path}: {exc}") from None
    if kind == "rgb":
        if arr.ndim == 2:
            arr = np.repeat(arr[:, :, None], 3, axis=2)
        if arr.ndim != 3 or arr.shape[2] not in (3, 4):
            raise ValueError(f"rgb image {path} has shape {arr.shape}; expected (h, w, 3)")
        return np.ascontiguousarray(arr[:, :, :3]).astype(np.uint8, copy=False)
    if arr.ndim != 2:
        raise ValueError(
            f"{kind} image {path} has {arr.shape[2] if arr.ndim == 3 else arr.ndim} channels "
            f"(PIL mode {mode}); OCID {kind} images are single-channel 16-bit"
        )
    if kind == "depth" and arr.dtype.itemsize < 2:
        raise ValueError(
            f"depth image {path} is {8 * arr.dtype.itemsize}-bit (PIL mode {mode}); OCID depth is "
            "16-bit millimetres, and an 8-bit depth has lost them"
        )
    if not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{kind} image {path} holds {arr.dtype} values, not integers")
    if arr.max(initial=0) > np.iinfo(np.uint16).max or arr.min(initial=0) < 0:
        raise ValueError(f"{kind} image {path} holds values outside 0..65535")
    return arr.astype(np.uint16, copy=False)


def _frame_key(stem: str) -> tuple:
    m = _TS.search(stem)
    if m:
        return (0, tuple(int(g) for g in m.groups()), stem)
    return (1, (), stem)


def _read_annotations(path: Path) -> dict:
    """``{(sequence or None, frame stem): [row, ...]}`` from an annotations TSV."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh, delimiter="\t")
            fields = reader.fieldnames or []
            missing = {"frame", "label_id", "object"} - set(fields)
            if missing:
                raise ValueError(
                    f"annotations file {path} lacks the column(s) {sorted(missing)}; "
                    f"it has {fields}"
                )
            rows: dict = {}
            for lineno, row in enumerate(reader, start=2):
                try:
                    row["label_id"] = int(row["label_id"])
                except (TypeError, ValueError):
                    raise ValueError(
                        f"annotations file {path}, line {lineno}: label_id "
                        f"{row['label_id']!r} is not an integer"
                    ) from None
                seq = row.get("sequence") or None
                rows.setdefault((seq, row["frame"]), []).append(row)
    except FileNotFoundError:
        raise ValueError(f"annotations file {path} does not exist") from None
    return rows


def read_ocid(
    root: str | os.PathLike,
    annotations: str | os.PathLike | bool | None = None,
) -> Iterator[OCIDFrame]:
    """Walk a folder in OCID's layout and yield its frames, sequence by sequence, in time order.

    A sequence is any folder under ``root`` holding ``depth/`` and ``label/``
    sub-folders; sequences come in sorted path order, frames within a sequence
    in the order of the timestamps in their stems (``result_<Y-m-d-H-M-S>``;
    stems without one come last, by name). A frame needs a depth and a label
    PNG of the same stem; the rgb PNG is optional.

    Parameters
    ----------
    root : path
        The folder to walk (the dataset root or any folder inside it).
    annotations : path, bool or None, default=None
        A TSV with columns ``frame`` (file stem), ``label_id`` and ``object``;
        further columns (``occlusion``, ``confidence``, ...) are kept in each
        frame's ``annotations``. An optional ``sequence`` column (the sequence
        folder relative to ``root``) disambiguates equal stems. None: use
        ``root/annotations.tsv`` when it exists; False: none.

    Yields
    ------
    frame : OCIDFrame

    Examples
    --------
    >>> import tempfile
    >>> from skslice.datasets import make_cluttered_scenes, read_ocid, write_ocid
    >>> from skslice import Intrinsics
    >>> import open3d as o3d
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04)
    >>> K = Intrinsics(fx=80.0, fy=80.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> scenes = make_cluttered_scenes({"box": box}, 2, n_objects=1, random_state=0,
    ...                                intrinsics=K)
    >>> root = tempfile.mkdtemp()
    >>> _ = write_ocid(scenes, root)
    >>> frames = list(read_ocid(root))
    >>> len(frames), frames[0].objects, frames[0].depth.dtype
    (2, {3: 'box'}, dtype('uint16'))
    """
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"OCID root {root} is not a folder")
    if annotations is None:
        ann_path = root / "annotations.tsv"
        ann = _read_annotations(ann_path) if ann_path.is_file() else {}
    elif annotations is False:
        ann = {}
    else:
        ann = _read_annotations(Path(annotations))
    sequences = sorted(
        {p.parent for p in root.rglob("depth") if p.is_dir() and (p.parent / "label").is_dir()}
    )
    if (root / "depth").is_dir() and (root / "label").is_dir():
        sequences = sorted(set(sequences) | {root})
    for seq in sequences:
        rel = seq.relative_to(root).as_posix() if seq != root else "."
        parts = {p.lower() for p in seq.resolve().parts}
        ignore = FLOOR_IGNORE if "floor" in parts else TABLE_IGNORE
        stems = sorted((p.stem for p in (seq / "depth").glob("*.png")), key=_frame_key)
        for stem in stems:
            label_path = seq / "label" / f"{stem}.png"
            if not label_path.is_file():
                raise ValueError(f"frame {stem} of sequence {seq} has a depth but no label image")
            depth = read_png(seq / "depth" / f"{stem}.png", "depth")
            labels = read_png(label_path, "label")
            if labels.shape != depth.shape:
                raise ValueError(
                    f"frame {stem} of sequence {seq}: label image {labels.shape} and depth image "
                    f"{depth.shape} differ in size"
                )
            rgb_path = seq / "rgb" / f"{stem}.png"
            rgb = read_png(rgb_path, "rgb") if rgb_path.is_file() else None
            rows = ann.get((rel, stem)) or ann.get((None, stem)) or []
            rows = tuple(dict(r) for r in rows)
            objects = {r["label_id"]: r["object"] for r in rows}
            yield OCIDFrame(
                sequence=seq,
                stem=stem,
                depth=depth,
                labels=labels,
                rgb=rgb,
                objects=objects,
                annotations=rows,
                ignore=ignore,
            )


def occlusion_level(hidden_fraction: float) -> str:
    """``"none"`` (hidden ≤ 10 %), ``"partial"`` (≤ 50 %) or ``"heavy"``.

    Examples
    --------
    >>> from skslice.datasets._ocid import occlusion_level
    >>> occlusion_level(0.05), occlusion_level(0.3), occlusion_level(0.7)
    ('none', 'partial', 'heavy')
    """
    if hidden_fraction <= 0.1:
        return "none"
    return "partial" if hidden_fraction <= 0.5 else "heavy"


def _stem(i: int) -> str:
    # one frame per second from 2000-01-01 00:00:00; days roll over after 86,400 frames
    day, rest = divmod(i, 86400)
    h, rest = divmod(rest, 3600)
    m, s = divmod(rest, 60)
    return f"result_2000-01-{day + 1:02d}-{h:02d}-{m:02d}-{s:02d}"


def write_ocid(
    scenes: Iterable[Any],
    root: str | os.PathLike,
    *,
    subset: str = "synthetic",
    arrangement: str = "mixed",
) -> Path:
    """Write synthetic scenes in OCID's layout, with an ``annotations.tsv``.

    Each scene becomes its own sequence
    ``root/<subset>/table/top/<arrangement>/seqNNN/{depth,label[,rgb]}/result_<stamp>.png``
    (one frame; stamps increase by one second per scene, so frames sort in scene
    order), and ``root/annotations.tsv`` gets one row per object with columns
    ``frame``, ``label_id``, ``object``, ``occlusion`` (none/partial/heavy from
    the hidden fraction, :func:`occlusion_level`) and ``hidden_fraction``.

    Parameters
    ----------
    scenes : iterable of Scene
        From :func:`~skslice.datasets.make_cluttered_scenes`.
    root : path
        Output folder (created; an existing ``annotations.tsv`` is replaced).
    subset, arrangement : str
        Folder names standing in for OCID's ``YCB10`` and ``cuboid``/``curved``/``mixed``.

    Returns
    -------
    root : pathlib.Path
        ``root`` as a path: the folder holding ``annotations.tsv`` and ``<subset>/``, the
        argument :func:`read_ocid` takes.

    Examples
    --------
    >>> import tempfile
    >>> import open3d as o3d
    >>> from skslice import Intrinsics
    >>> from skslice.datasets import make_cluttered_scenes, write_ocid
    >>> box = o3d.geometry.TriangleMesh.create_box(0.1, 0.06, 0.04)
    >>> K = Intrinsics(fx=80.0, fy=80.0, cx=39.5, cy=29.5, width=80, height=60)
    >>> scenes = make_cluttered_scenes({"box": box}, 1, n_objects=1, random_state=0,
    ...                                intrinsics=K)
    >>> root = write_ocid(scenes, tempfile.mkdtemp())
    >>> sorted(p.name for p in (root / "synthetic/table/top/mixed/seq000").iterdir())
    ['depth', 'label']
    >>> (root / "annotations.tsv").read_text().split()[:3]
    ['frame', 'label_id', 'object']

    :func:`read_ocid` reads them back.
    """
    from PIL import Image

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    n = 0
    for i, scene in enumerate(scenes):
        for name in ("depth", "labels", "objects"):
            if not hasattr(scene, name):
                raise TypeError(f"scenes[{i}] is not a scene record: it has no {name!r}")
        depth = np.asarray(scene.depth)
        labels = np.asarray(scene.labels)
        if depth.dtype != np.uint16 or labels.dtype != np.uint16 or depth.ndim != 2:
            raise ValueError(f"scenes[{i}]: depth and labels must be 2-D uint16 images")
        seq = root / subset / "table" / "top" / arrangement / f"seq{i:03d}"
        stem = _stem(i)
        for sub in ("depth", "label"):
            (seq / sub).mkdir(parents=True, exist_ok=True)
        Image.fromarray(depth).save(seq / "depth" / f"{stem}.png")
        Image.fromarray(labels).save(seq / "label" / f"{stem}.png")
        rgb = getattr(scene, "rgb", None)
        if rgb is not None:
            (seq / "rgb").mkdir(exist_ok=True)
            Image.fromarray(np.asarray(rgb, dtype=np.uint8)).save(seq / "rgb" / f"{stem}.png")
        for obj in scene.objects:
            rows.append(
                (
                    stem,
                    obj.label_id,
                    obj.name,
                    occlusion_level(obj.hidden_fraction),
                    f"{obj.hidden_fraction:.4f}",
                )
            )
        n += 1
    with open(root / "annotations.tsv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, delimiter="\t", lineterminator="\n")
        w.writerow(("frame", "label_id", "object", "occlusion", "hidden_fraction"))
        w.writerows(rows)
    return root
