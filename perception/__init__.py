"""Perception: sensor-stream types and their on-disk format, line extraction, epipolar
matching, 3-D lines, contour reconstruction (Giblin-Weiss) and triangle-patch building.

So far it holds the sensor-stream records and the run directory format (camera models,
frames, manifests, NeRF transforms, ground truth: :mod:`perception.runs`; touches:
:mod:`perception.streams`); the perception issue adds the vision pipeline. perception never
imports sim (DESIGN.md section 2).
"""

from .runs import (
    CameraModel,
    Frame,
    RunManifest,
    RunWriter,
    check_pose,
    read_frames,
    read_ground_truth,
    read_manifest,
    read_transforms,
)
from .streams import Touch, read_touches, write_touches

__all__ = ["CameraModel", "Frame", "RunManifest", "RunWriter", "check_pose", "read_frames",
           "read_ground_truth", "read_manifest", "read_transforms", "Touch", "read_touches",
           "write_touches"]
