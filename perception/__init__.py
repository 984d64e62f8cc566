"""Perception: sensor-stream types and their on-disk format, line extraction, epipolar
matching, 3-D lines, contour reconstruction (Giblin-Weiss) and triangle-patch building.

It holds the sensor-stream records and the run directory format (camera models, frames,
manifests, NeRF transforms, ground truth: :mod:`perception.runs`; touches:
:mod:`perception.streams`) and the first stages of the vision pipeline: line segments
(:mod:`perception.lines`), epipolar matching (:mod:`perception.matching`) and 3-D lines
from consistent tracks (:mod:`perception.lines3d`), silhouettes from the known
background and the visual hull (:mod:`perception.silhouettes`), a first fixed/extremal
classification and the pipeline over a run (:mod:`perception.pipeline`), evaluation
against ground truth with the TSDF baseline (:mod:`perception.evaluation`, the only
reader of ground truth) and figures (:mod:`perception.drawings`). Crease/marking
labels, triangle patches and closing unseen faces are still to come. perception never
imports sim (DESIGN.md section 2).
"""

from .lines import LineParams, Segments, detect_lines
from .lines3d import Line3D, chain_tracks, fit_line, grow_tracks, triangulate_pair
from .matching import MatchParams, fundamental, match_segments
from .runs import (
    CameraModel,
    Frame,
    RunManifest,
    RunWriter,
    check_pose,
    read_background,
    read_frames,
    read_ground_truth,
    read_manifest,
    read_transforms,
)
from .silhouettes import (
    VoxelHull,
    hull_surface_points,
    silhouette,
    silhouette_polygons,
    visual_hull,
)
from .streams import Touch, read_touches, write_touches

__all__ = ["LineParams", "Segments", "detect_lines", "Line3D", "chain_tracks", "fit_line",
           "grow_tracks", "triangulate_pair", "MatchParams", "fundamental", "match_segments",
           "VoxelHull", "hull_surface_points", "silhouette", "silhouette_polygons",
           "visual_hull", "read_background",
           "CameraModel", "Frame", "RunManifest", "RunWriter", "check_pose", "read_frames",
           "read_ground_truth", "read_manifest", "read_transforms", "Touch", "read_touches",
           "write_touches"]
