"""Recognising the objects of frames and scoring the answers.

Frames to recognise (:func:`read_frames`; :func:`format_record` prints an answer),
one frame (:func:`recognise_frame`, :func:`recognise_clouds`; from its own
segmentation, :func:`recognise_segmented`), the paper's
protocol on frames in OCID's layout (:func:`evaluate_ocid` and its
:class:`OCIDReport`), and synthetic cluttered scenes, whose ground truth is
known (:func:`score_scenes`, :func:`scene_instances`,
:func:`extraction_scores`; the demo, :func:`run_demo`).
"""

from ._demo import DEMO_OBJECTS, DemoResult, run_demo
from ._figures import scene_figure
from ._frames import InputFrame, format_record, read_frames
from ._occlusion import ConsultationTable, consultation_table
from ._ocid import UNMESHED_OBJECTS, OCIDReport, evaluate_ocid, ocid_sequences
from ._recognise import frame_clouds, frame_intrinsics, recognise_clouds, recognise_frame
from ._report import accuracy, percent, write_tsv
from ._scenes import (
    SceneInstance,
    extraction_scores,
    format_scene_scores,
    scene_instances,
    scene_scores,
    score_scenes,
)
from ._segmented import recognise_segmented, segmentation_summary

__all__: list[str] = [
    "DEMO_OBJECTS",
    "UNMESHED_OBJECTS",
    "ConsultationTable",
    "DemoResult",
    "InputFrame",
    "OCIDReport",
    "SceneInstance",
    "accuracy",
    "consultation_table",
    "evaluate_ocid",
    "extraction_scores",
    "format_record",
    "format_scene_scores",
    "frame_clouds",
    "frame_intrinsics",
    "ocid_sequences",
    "percent",
    "read_frames",
    "recognise_clouds",
    "recognise_frame",
    "recognise_segmented",
    "run_demo",
    "scene_figure",
    "scene_instances",
    "scene_scores",
    "score_scenes",
    "segmentation_summary",
    "write_tsv",
]
