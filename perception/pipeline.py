"""The vision pipeline over a run directory, as far as it is built (stages 1-4 and 6).

:func:`perceive` reads only frames, poses and the background plates (never the ground
truth), and returns per-frame segments, successive-frame matches, consistent tracks fitted
as 3-D lines with a first classification, and the visual hull:

- a line whose pairwise triangulations agree (``spread`` below ``fixed_spread``) and whose
  observing planes it lies on is *fixed* (a crease or a surface marking);
- one whose triangulations disagree is *extremal* (an occluding contour sliding over a
  curved surface);

telling creases from markings (the dihedral angle of the faces on either side) needs the
faces, which come with the patch stage. Per-stage times are recorded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .lines import LineParams, detect_lines
from .lines3d import grow_tracks
from .matching import MatchParams, fundamental, match_segments
from .runs import read_background, read_frames
from .silhouettes import hull_surface_points, silhouette, visual_hull

__all__ = ["PerceptionResult", "perceive", "classify"]


@dataclass
class PerceptionResult:
    camera: object
    frames: list
    segments: list
    matches: dict
    lines: list
    hull: object | None
    hull_points: np.ndarray | None
    masks: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


def _near_hull(line, tree, tol) -> bool:
    """Whether a line's ends and midpoint lie within ``tol`` of occupied hull voxels."""
    pts = np.r_[line.endpoints, line.endpoints.mean(0, keepdims=True)]
    d, _ = tree.query(pts)
    return bool(np.all(d <= tol))


def classify(lines, fixed_spread: float = 2e-3, max_residual: float = 1e-3) -> None:
    """Label 3-D lines ``fixed`` or ``extremal`` in place (see the module doc)."""
    for L in lines:
        L.label = "fixed" if (L.spread <= fixed_spread and L.plane_residual <= max_residual) \
            else "extremal"


def perceive(run_dir, line_params: LineParams | None = None,
             match_params: MatchParams | None = None, voxel: float = 0.002,
             work_box=((-0.15, -0.15, 0.0), (0.15, 0.15, 0.2)), progress=None
             ) -> PerceptionResult:
    """Run the built stages on a run directory.

    Parameters
    ----------
    work_box : ((3,), (3,))
        The workcell volume the visual hull carves (m): above the table, around its centre.
    """
    t = {}
    t0 = time.perf_counter()
    cam, frames = read_frames(run_dir)
    t["read_s"] = time.perf_counter() - t0
    warnings = []
    t0 = time.perf_counter()
    segs = [detect_lines(f.image, line_params) for f in frames]
    t["lines_s_per_frame"] = (time.perf_counter() - t0) / max(len(frames), 1)
    for f, s in zip(frames, segs, strict=True):
        if len(s) == 0:
            warnings.append(f"frame {f.index}: no line segments")
    if progress:
        progress(f"perceive: lines in {len(frames)} frames")
    t0 = time.perf_counter()
    matches = {}
    for i in range(len(frames) - 1):
        F = fundamental(cam.K, frames[i].X_WC, frames[i + 1].X_WC)
        matches[(i, i + 1)] = match_segments(F, segs[i], segs[i + 1], match_params)
    t["matching_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lines = grow_tracks(cam.K, [f.X_WC for f in frames], segs, matches)
    classify(lines)
    t["lines3d_s"] = time.perf_counter() - t0
    if progress:
        progress(f"perceive: {len(lines)} 3-D lines")
    hull = hull_pts = None
    masks = []
    t0 = time.perf_counter()
    try:
        masks = [silhouette(f.image, read_background(run_dir, f.index)) for f in frames]
    except ValueError as exc:
        warnings.append(f"no silhouettes: {exc}")
    if masks:
        hull = visual_hull(cam.K, [f.X_WC for f in frames], masks, work_box[0], work_box[1],
                           voxel)
        hull_pts = hull_surface_points(hull)
    t["silhouettes_s"] = time.perf_counter() - t0
    if hull is not None and hull.occupied.any():
        # lines of the scene off the object (the table's edges) are not the object's
        from scipy.spatial import cKDTree

        tree = cKDTree(hull.centres())
        lines = [L for L in lines if _near_hull(L, tree, 3 * voxel)]
    t["total_s"] = sum(v for k, v in t.items() if k != "lines_s_per_frame") + \
        t["lines_s_per_frame"] * len(frames)
    return PerceptionResult(cam, frames, segs, matches, lines, hull, hull_pts, masks, t,
                            warnings)
