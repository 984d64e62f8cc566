"""Perception: from an image sequence with known camera poses to a triangle-patch model.

- :mod:`~graspsense.perception.dataset`: the sensor streams on disk (camera models,
  frames, touches, NeRF transforms, ground truth, the run directory).
- :mod:`~graspsense.perception.lines`: line segments, epipolar matching, 3-D lines.
- :mod:`~graspsense.perception.hull`: silhouettes, the visual hull and its surface.
- :mod:`~graspsense.perception.faces`: planar faces, strips and caps as triangle patches.
- :mod:`~graspsense.perception.pipeline`: all of it over a run.
- :mod:`~graspsense.perception.evaluation`: against ground truth (its only reader).

Entry point: :func:`perceive` (a run directory to lines, the visual hull and patches).

perception never imports sim or planning: it reads files and hands arrays on.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "PerceptionResult": "graspsense.perception.pipeline",
    "perceive": "graspsense.perception.pipeline",
    "LineParams": "graspsense.perception.lines.segments",
    "Segments": "graspsense.perception.lines.segments",
    "detect_lines": "graspsense.perception.lines.segments",
    "Line3D": "graspsense.perception.lines.lines3d",
    "chain_tracks": "graspsense.perception.lines.lines3d",
    "fit_line": "graspsense.perception.lines.lines3d",
    "grow_tracks": "graspsense.perception.lines.lines3d",
    "triangulate_pair": "graspsense.perception.lines.lines3d",
    "MatchParams": "graspsense.perception.lines.matching",
    "fundamental": "graspsense.perception.lines.matching",
    "match_segments": "graspsense.perception.lines.matching",
    "CameraModel": "graspsense.perception.dataset.runs",
    "Frame": "graspsense.perception.dataset.runs",
    "RunManifest": "graspsense.perception.dataset.runs",
    "RunWriter": "graspsense.perception.dataset.runs",
    "check_pose": "graspsense.perception.dataset.runs",
    "read_background": "graspsense.perception.dataset.runs",
    "read_frames": "graspsense.perception.dataset.runs",
    "read_ground_truth": "graspsense.perception.dataset.runs",
    "read_manifest": "graspsense.perception.dataset.runs",
    "read_transforms": "graspsense.perception.dataset.runs",
    "VoxelHull": "graspsense.perception.hull.silhouettes",
    "hull_surface_points": "graspsense.perception.hull.silhouettes",
    "silhouette": "graspsense.perception.hull.silhouettes",
    "silhouette_polygons": "graspsense.perception.hull.silhouettes",
    "visual_hull": "graspsense.perception.hull.silhouettes",
    "Touch": "graspsense.perception.dataset.touches",
    "read_touches": "graspsense.perception.dataset.touches",
    "write_touches": "graspsense.perception.dataset.touches",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
