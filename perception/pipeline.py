"""The vision pipeline over a run directory (docs/design.md section 8, stages 1 to 7).

:func:`perceive` reads only frames, poses and the background plates (never the ground
truth) and returns per-frame segments, successive-frame matches, 3-D lines, the visual
hull and the triangle patches:

- tracks that triangulate consistently are fitted as 3-D lines; the rest of the matched
  observations are grown as sliding contours and fitted as envelopes
  (:func:`perception.lines.segments.lines3d.fit_envelope`), which carry surface points and a radius;
- lines are clipped to the support plane (nothing is below the table) and those off the
  visual hull (the table's own edges) dropped;
- :func:`classify` labels a line ``fixed`` when its pairwise triangulations agree
  (``spread`` at most 2 mm, planes within 1 mm) and ``extremal`` otherwise or when it is
  an envelope; :func:`perception.faces.build_patches` then tells the fixed lines apart as
  ``crease`` or ``marking`` by the dihedral angle of the faces on either side.

Per-stage times are recorded in ``timings``; problems that leave a stage empty (a frame
without lines, no background plates) are warnings, not errors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.reprs import short_repr
from graspsense.perception.dataset.runs import read_background, read_frames, read_transforms
from graspsense.perception.faces import build_patches
from graspsense.perception.hull.silhouettes import hull_surface_points, silhouette, visual_hull
from graspsense.perception.lines.lines3d import grow_tracks
from graspsense.perception.lines.matching import MatchParams, fundamental, match_segments
from graspsense.perception.lines.segments import LineParams, detect_lines

__all__ = ["PerceptionResult", "perceive", "classify", "clip_to_support", "matched_pairs"]


@dataclass
class PerceptionResult:
    __repr__ = short_repr

    camera: object
    frames: list
    segments: list
    matches: dict
    lines: list
    hull: object | None
    hull_points: np.ndarray | None
    masks: list = field(default_factory=list)
    patches: object | None = None
    model: object | None = None
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


def _near_hull(line, tree, tol) -> bool:
    """Whether a line's ends and midpoint lie within ``tol`` of occupied hull voxels."""
    pts = np.r_[line.endpoints, line.endpoints.mean(0, keepdims=True)]
    d, _ = tree.query(pts)
    return bool(np.all(d <= tol))


def clip_to_support(lines, support_plane) -> list:
    """Clip lines (and envelope generators) to the upper side of the support plane (4,):
    nothing of the object is below the table; a line entirely below it is dropped."""
    n, d = np.asarray(support_plane[:3], dtype=np.float64), float(support_plane[3])
    out = []
    for L in lines:
        e = L.endpoints
        s = e @ n + d
        if np.all(s < 0):
            continue
        if np.any(s < 0):
            lo = int(np.argmin(s))
            t = s[lo] / (s[lo] - s[1 - lo])
            e = e.copy()
            e[lo] = e[lo] + t * (e[1 - lo] - e[lo])
            L.endpoints = e
        if L.generators is not None:
            g = L.generators.copy()
            sg = g @ n + d
            a = L.direction
            na = a @ n
            if abs(na) > 1e-9:
                below = sg < 0
                g[below] -= (sg[below] / na)[:, None] * a
            L.generators = g
        out.append(L)
    return out


def classify(lines, fixed_spread: float = 2e-3, max_residual: float = 1e-3) -> None:
    """Label 3-D lines ``fixed`` or ``extremal`` in place (see the module doc)."""
    for L in lines:
        if L.generators is not None:
            L.label = "extremal"
            L.evidence = {"radius_m": L.radius, "radius_sigma_m": L.radius_sigma,
                          "tangency_rms_m": L.plane_residual, "views": len(L.views)}
        elif L.spread <= fixed_spread and L.plane_residual <= max_residual:
            L.label = "fixed"
            L.evidence = {"spread_m": L.spread, "plane_rms_m": L.plane_residual}
        else:
            L.label = "extremal"
            L.evidence = {"spread_m": L.spread, "plane_rms_m": L.plane_residual}


def _read(run_dir):
    """The camera and frames of a run (``frames.json``), or of a NeRF-style dataset
    (``transforms.json`` and no ``frames.json``)."""
    from pathlib import Path

    run = Path(run_dir)
    if not (run / "frames.json").exists() and (run / "transforms.json").exists():
        return read_transforms(run / "transforms.json")
    return read_frames(run_dir)


def matched_pairs(poses, neighbours: int = 1,
                  max_deg: float = tol.MATCH_MAX_DEG) -> list[tuple[int, int]]:
    """The frame pairs whose segments are matched: each frame ``i`` with the next
    ``neighbours`` frames ``j``, where their optical axes (the third column of ``X_WC``
    (4, 4) in ``poses``) are within ``max_deg`` degrees (a path may jump)."""
    z = np.array([np.asarray(X)[:3, 2] for X in poses]).reshape(-1, 3)
    near = z @ z.T >= np.cos(np.radians(max_deg))
    return [(i, j) for i in range(len(z) - 1)
            for j in range(i + 1, min(i + 1 + neighbours, len(z))) if near[i, j]]


def _lines3d(cam, frames, segs, match_params, neighbours, support_plane, t):
    """Matches of the frame pairs :func:`matched_pairs` gives, and the 3-D lines of
    their tracks, clipped to the support and classified."""
    t0 = time.perf_counter()
    matches = {}
    for i, j in matched_pairs([f.X_WC for f in frames], neighbours):
        F = fundamental(cam.K, frames[i].X_WC, frames[j].X_WC)
        matches[(i, j)] = match_segments(F, segs[i], segs[j], match_params)
    t["matching_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lines = grow_tracks(cam.K, [f.X_WC for f in frames], segs, matches)
    if support_plane is not None:
        lines = clip_to_support(lines, support_plane)
    classify(lines)
    t["lines3d_s"] = time.perf_counter() - t0
    return matches, lines


def _hull(run_dir, cam, frames, work_box, voxel, warnings, t):
    """Silhouettes against the background plates and the visual hull: ``(masks, hull,
    hull surface points)`` (no hull without plates; a warning says why)."""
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
    return masks, hull, hull_pts


def _table_z(support_plane) -> float | None:
    """The height (m) of a horizontal support plane ``(n, d)``, or None (none, or tilted)."""
    if support_plane is None:
        return None
    n, d = np.asarray(support_plane[:3], dtype=np.float64), float(support_plane[3])
    norm = float(np.linalg.norm(n))
    if norm == 0 or abs(n[2]) / norm < 1 - 1e-9:
        return None
    return -d / n[2]


def _fuse(patches, hull, cam, frames, masks, say, t, contours: bool = True,
          table_z: float | None = None):
    """Vision fused with the visual hull (:mod:`perception.hull.fuse`), with the contour
    generators' strips (:mod:`perception.contours.strips`, when ``contours``; a view with
    no neighbour on either side within 35 degrees gives none), or None without a hull.
    ``table_z``: the table's height (m), which bounds the hull's face on it."""
    if hull is None or not hull.occupied.any():
        return None
    from graspsense.perception.hull.fuse import fuse_with_hull

    poses = [f.X_WC for f in frames]
    images = [f.image for f in frames]
    images = None if any(im is None for im in images) else images
    strips = None
    t0 = time.perf_counter()
    if contours and len(frames) >= 3:
        from graspsense.perception.contours.strips import contour_strips

        strips = contour_strips(cam.K, poses, masks)
    t["contours_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    model = fuse_with_hull(patches, hull, cam.K, poses, masks, strips=strips,
                           table_z=table_z, images=images)
    t["fuse_s"] = time.perf_counter() - t0
    say(f"perceive: model of {len(model)} triangles, {int(model.from_hull.sum())} of them "
        f"the hull's, {int(model.from_contours.sum())} the contour generators' "
        f"({model.vision_dropped} pieces of vision off the hull left out)")
    return model


def perceive(run_dir, line_params: LineParams | None = None,
             match_params: MatchParams | None = None, voxel: float = 0.002,
             work_box=((-0.15, -0.15, 0.0), (0.15, 0.15, 0.2)),
             support_plane=(0.0, 0.0, 1.0, 0.0), neighbours: int = 1,
             contours: bool = True, progress=None) -> PerceptionResult:
    """Run the built stages on a run directory (``frames.json``, or a NeRF-style
    ``transforms.json`` when there is no ``frames.json``; silhouettes need the
    ``background/`` plates).

    Parameters
    ----------
    work_box : ((3,), (3,))
        The workcell volume the visual hull carves (m): above the table, around its centre.
    support_plane : (4,) or None
        ``(n, d)`` of the table top the object rests on (world, ``n`` up): the unseen face
        is closed on it.
    neighbours : int
        Each frame's segments are matched with the next ``neighbours`` frames (1: only
        successive frames); tracks chain successive matches first and bridge a missed
        segment with a later one. Measured on the renders of the bench: 2 leaves the
        polyhedra's metrics unchanged and recovers part of the cylinder's rims, but its
        bridged tracks let short stretches of the cylinder's sliding contours pass as
        fixed lines (3 of 8 contour lines extremal, against 4 of 4 with 1), so 1 is the
        default.
    contours : bool
        Mesh the contour generators of the silhouettes' outlines
        (:func:`perception.contours.strips.contour_strips`) into the model.
    """
    if int(neighbours) != neighbours or neighbours < 1:
        raise ValueError(f"neighbours must be a whole number >= 1, got {neighbours}")
    say = progress or (lambda msg: None)
    t, warnings = {}, []
    t0 = time.perf_counter()
    cam, frames = _read(run_dir)
    t["read_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    segs = [detect_lines(f.image, line_params) for f in frames]
    t["lines_s_per_frame"] = (time.perf_counter() - t0) / max(len(frames), 1)
    warnings += [f"frame {f.index}: no line segments"
                 for f, s in zip(frames, segs, strict=True) if len(s) == 0]
    say(f"perceive: lines in {len(frames)} frames")
    matches, lines = _lines3d(cam, frames, segs, match_params, neighbours, support_plane, t)
    masks, hull, hull_pts = _hull(run_dir, cam, frames, work_box, voxel, warnings, t)
    found = len(lines)
    if hull is not None and hull.occupied.any():
        # lines of the scene off the object (the table's edges) are not the object's
        from scipy.spatial import cKDTree

        tree = cKDTree(hull.centres())
        lines = [L for L in lines if _near_hull(L, tree, 3 * voxel)]
    elif hull is not None:
        warnings.append("the silhouettes leave nothing of the work volume: no object seen")
        lines = []
    # the count lines3d.json will hold: those on the object
    off = found - len(lines)
    say(f"perceive: {len(lines)} 3-D lines" + (f" ({off} off the object left out)" if off
                                               else ""))
    t0 = time.perf_counter()
    patches = build_patches(lines, hull, support_plane)
    t["patches_s"] = time.perf_counter() - t0
    say(f"perceive: {len(patches.faces)} faces, {len(patches)} triangle patches")
    model = _fuse(patches, hull, cam, frames, masks, say, t, contours,
                  _table_z(support_plane))
    t["total_s"] = sum(v for k, v in t.items() if k != "lines_s_per_frame") + \
        t["lines_s_per_frame"] * len(frames)
    return PerceptionResult(cam, frames, segs, matches, lines, hull, hull_pts, masks=masks,
                            timings=t, warnings=warnings, patches=patches, model=model)
