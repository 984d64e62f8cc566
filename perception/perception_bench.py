"""``graspsense bench perception``: the vision stages against the visual hull and TSDF.

On renders of the square prism, the L-shape prism, the hexagonal prism and a box (24
views, 640 x 480, one orbit at 25 degrees), side by side in one process: per-stage time
(line extraction per frame, matching, 3-D lines, silhouettes and hull, whole run), the
3-D line metrics of perception, and the surface metrics of the visual hull of the same
views and of Open3D TSDF fusion of the ground-truth depth (a privileged upper bound).
Patches from vision are not built yet, so the perception row has no surface metrics.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["bench_perception", "BENCH_OBJECTS"]

BENCH_OBJECTS = ("square", "lshape", "ngon:6", "box:0.1,0.06,0.04")


def bench_perception(objects=BENCH_OBJECTS, views: int = 24, size=(640, 480),
                     render=None, progress=None) -> dict:
    """Render, perceive and evaluate every object; ``render(obj, dir)`` makes the run
    (the workcell's recorder by default: perception never imports sim, the caller does)."""
    from .evaluation import line_metrics, surface_metrics, tsdf_points
    from .pipeline import perceive
    from .runs import read_frames, read_ground_truth

    if render is None:
        raise ValueError("bench_perception needs a render(obj, directory) function")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for obj in objects:
            d = Path(tmp) / obj.replace(":", "_").replace(",", "_")
            t0 = time.perf_counter()
            render(obj, d, views, size)
            render_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = perceive(d)
            wall = time.perf_counter() - t0
            gt = read_ground_truth(d)
            tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
            cam, frames = read_frames(d, load_images=False)
            t0 = time.perf_counter()
            depths = [np.where(gt["mask"](f.index), gt["depth"](f.index), 0.0) for f in frames]
            tsdf = tsdf_points(cam.K, cam.width, cam.height, [f.X_WC for f in frames], depths)
            tsdf_s = time.perf_counter() - t0
            row = {"object": obj, "frames": len(frames), "render_s": render_s,
                   "perceive_s": wall, "stages": res.timings,
                   "perception_lines": line_metrics(res.lines, tris),
                   "visual_hull": surface_metrics(res.hull_points, tris)
                   if res.hull_points is not None else None,
                   "tsdf_ground_truth_depth": dict(surface_metrics(tsdf, tris), time_s=tsdf_s)}
            rows.append(row)
            if progress:
                m = row["perception_lines"]
                progress(f"bench perception: {obj}: {wall:.2f} s, lines precision "
                         f"{m['precision']:.2f} recall {m['recall']:.2f}")
    return {"benchmark": "perception", "views": views, "size": list(size), "objects": rows,
            "lines_s_per_frame_median": float(np.median(
                [r["stages"]["lines_s_per_frame"] for r in rows])),
            "perceive_s_median": float(np.median([r["perceive_s"] for r in rows]))}
