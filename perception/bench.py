"""``graspsense bench perception``: the vision stages against the visual hull and TSDF.

On renders of the square prism, the L-shape prism, the hexagonal prism and a box, and
for the labels a cylinder and the box painted with stripes (24 views, 640 x 480, one
orbit at 25 degrees), side by side in one process: per-stage time (line extraction per
frame, matching, 3-D lines, silhouettes and hull, patches, whole run), the 3-D line
metrics and label confusion of perception, the envelope radii, the surface metrics of the
patch mesh, of the visual hull of the same views and of Open3D TSDF fusion of the
ground-truth depth (a privileged upper bound), and how many true edges were recovered.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["bench_perception", "side_by_side", "BENCH_OBJECTS"]

#: (object spec, painted stripes): the four polyhedra of the geometric targets, then the
#: cylinder (extremal contours, radius) and the striped box (markings).
BENCH_OBJECTS = (("square", False), ("lshape", False), ("ngon:6", False),
                 ("box:0.1,0.06,0.04", False), ("cylinder", False),
                 ("box:0.1,0.06,0.04", True))


def _model_metrics(model, tris, diag) -> dict | None:
    """Surface metrics of the fused model, its size, and the share of its hull
    triangles whose centroid is within its prism height of the true surface."""
    from graspsense.modeling.base.metrics import mesh_distance, surface_metrics

    if model is None or len(model) == 0:
        return None
    h = model.from_hull
    within = None
    if h.any():
        err = mesh_distance(model.triangles[h].mean(axis=1), tris)
        within = float(np.mean(err <= model.uncertainty[h]))
    return dict(surface_metrics(model.triangles, tris, diagonal=diag),
                triangles=len(model), from_hull=int(h.sum()),
                vision_dropped=model.vision_dropped, hull_within_prism=within)


def _summary(rows) -> dict:
    """Medians of the model's and the hull's F@2% and Chamfer (% of the diagonal) over
    the objects that have both, and on how many the model's F@2% is at least the hull's."""
    from graspsense.modeling.base.metrics import finite_median

    both = [r for r in rows if r["model"] and r["visual_hull"]]

    def med(key, name):
        return finite_median([r[key][name] * (100 / r[key]["diagonal_m"]
                                              if name == "chamfer_m" else 1) for r in both])

    return {"objects": len(both),
            "model_fscore_2pct_median": med("model", "fscore_2pct"),
            "visual_hull_fscore_2pct_median": med("visual_hull", "fscore_2pct"),
            "model_chamfer_pct_median": med("model", "chamfer_m"),
            "visual_hull_chamfer_pct_median": med("visual_hull", "chamfer_m"),
            "model_at_least_hull_fscore_2pct": sum(
                r["model"]["fscore_2pct"] >= r["visual_hull"]["fscore_2pct"] for r in both),
            "hull_within_prism_median": finite_median(
                [r["model"]["hull_within_prism"] for r in both])}


def side_by_side(runs: dict) -> dict:
    """Camera paths compared on the same objects: ``runs`` maps a path's name to its
    :func:`bench_perception` result. Per object, each path's model F@2%, Chamfer (% of
    the diagonal) and visual hull F@2%; and per path after the first, on how many objects
    its model's F@2% and Chamfer are at least as good as the first path's."""
    names = list(runs)

    def cell(row):
        m, h = row["model"], row["visual_hull"]
        return {"model_fscore_2pct": m["fscore_2pct"] if m else None,
                "model_chamfer_pct": 100 * m["chamfer_m"] / m["diagonal_m"] if m else None,
                "hull_fscore_2pct": h["fscore_2pct"] if h else None}

    rows = [{"object": rs[0]["object"], **{n: cell(r) for n, r in zip(names, rs,
                                                                        strict=True)}}
            for rs in zip(*(runs[n]["objects"] for n in names), strict=True)]
    first = names[0]
    out = {"first": first, "objects": rows,
           "summary": {n: runs[n]["summary"] for n in names}}
    for n in names[1:]:
        ok = [r for r in rows if r[n]["model_fscore_2pct"] is not None
              and r[first]["model_fscore_2pct"] is not None]
        out[f"{n}_fscore_2pct_at_least_{first}"] = sum(
            r[n]["model_fscore_2pct"] >= r[first]["model_fscore_2pct"] for r in ok)
        out[f"{n}_chamfer_at_most_{first}"] = sum(
            r[n]["model_chamfer_pct"] <= r[first]["model_chamfer_pct"] for r in ok)
    return out


def bench_perception(objects=BENCH_OBJECTS, views: int = 24, size=(640, 480),
                     render=None, progress=None) -> dict:
    """Render, perceive and evaluate every object.

    Parameters
    ----------
    objects : sequence of (str, bool)
        Object spec and whether its surface is painted with stripes.
    render : callable
        ``render(obj, directory, views, size, markings)`` makes the run (the workcell's
        recorder: perception never imports sim, the caller passes it).
    """
    from graspsense.modeling.base.metrics import object_diagonal, surface_metrics
    from graspsense.perception.dataset.runs import read_frames, read_ground_truth
    from graspsense.perception.evaluation import (
        edge_metrics,
        line_metrics,
        recovered_edges,
        tsdf_points,
    )
    from graspsense.perception.pipeline import perceive

    if render is None:
        raise ValueError("bench_perception needs a render(obj, directory, views, size, "
                         "markings) function")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (obj, markings) in enumerate(objects):
            d = Path(tmp) / f"{k}"
            t0 = time.perf_counter()
            render(obj, d, views, size, markings)
            render_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = perceive(d)
            wall = time.perf_counter() - t0
            gt = read_ground_truth(d)
            tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
            diag = object_diagonal(gt["triangles"])
            cam, frames = read_frames(d, load_images=False)
            t0 = time.perf_counter()
            depths = [np.where(gt["mask"](f.index), gt["depth"](f.index), 0.0) for f in frames]
            tsdf = tsdf_points(cam.K, cam.width, cam.height, [f.X_WC for f in frames], depths)
            tsdf_s = time.perf_counter() - t0
            P = res.patches
            row = {"object": obj, "markings": markings, "frames": len(frames),
                   "model": _model_metrics(res.model, tris, diag),
                   "render_s": render_s, "perceive_s": wall, "stages": res.timings,
                   "stages_per_frame_s": {
                       k.removesuffix("_s"): v / max(len(frames), 1)
                       for k, v in res.timings.items() if k.endswith("_s")}
                   | {"lines": res.timings["lines_s_per_frame"]},
                   "perception_lines": line_metrics(res.lines, tris, diagonal=diag),
                   "envelope_radii_m": [L.radius for L in res.lines
                                        if L.generators is not None],
                   "patches": dict(surface_metrics(P.triangles, tris, diagonal=diag),
                                   faces=len(P.faces), triangles=len(P),
                                   unseen=int((~P.seen).sum()))
                   if P is not None and len(P) else None,
                   "edges": edge_metrics(tris, recovered_edges(
                       res.lines, res.patches.faces if P is not None else ()), diagonal=diag),
                   "visual_hull": surface_metrics(res.hull_points, tris, diagonal=diag)
                   if res.hull_points is not None else None,
                   "tsdf_ground_truth_depth": dict(surface_metrics(tsdf, tris, diagonal=diag),
                                                   time_s=tsdf_s)}
            rows.append(row)
            if progress:
                m, p = row["perception_lines"], row["patches"] or {}
                progress(f"bench perception: {obj}{' (stripes)' if markings else ''}: "
                         f"{wall:.2f} s, lines precision {m['precision']:.2f} recall "
                         f"{m['recall']:.2f} labels {m['classification_accuracy']:.2f}, "
                         f"patch Chamfer {p.get('chamfer_m', float('nan')) * 1e3:.2f} mm, "
                         f"model F@2% {(row['model'] or {}).get('fscore_2pct', 0):.3f} "
                         "against the hull's "
                         f"{(row['visual_hull'] or {}).get('fscore_2pct', 0):.3f}")
    return {"benchmark": "perception", "views": views, "size": list(size), "objects": rows,
            "summary": _summary(rows),
            "lines_s_per_frame_median": float(np.median(
                [r["stages"]["lines_s_per_frame"] for r in rows])),
            "perceive_s_median": float(np.median([r["perceive_s"] for r in rows])),
            "perceive_s_max": float(np.max([r["perceive_s"] for r in rows]))}
