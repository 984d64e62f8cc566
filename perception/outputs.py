"""Perception's outputs in a run directory: the 3-D lines, the visual hull's surface
points, the patch model (npz and OBJ), its figures, and the metrics against ground truth.
Used by ``graspsense perceive`` and by the closed loop's report.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json, save_npz, write_text
from graspsense.perception.dataset.runs import RUN_FILES

__all__ = ["write_outputs"]


def _save_model(M, out, truth) -> None:
    """``model/patches_model.npz`` and ``figures/model.png``: the model fused from vision
    and the hull (``truth`` (m, 3, 3), world, m, beside it when known)."""
    from graspsense.modeling.base.plots import patches_figure

    if M is None:
        return
    save_npz(out / "model" / "patches_model.npz", triangles=M.triangles,
             normals=M.normals, uncertainty=M.uncertainty, from_hull=M.from_hull,
             from_contours=M.from_contours)
    hull, contours = int(M.from_hull.sum()), int(M.from_contours.sum())
    patches_figure(M.triangles, M.uncertainty, out / "figures" / "model.png",
                   truth=truth, truth_beside=truth is not None,
                   title=f"model: {len(M) - hull - contours} vision triangles, {contours} of "
                         f"the contour generators, {hull} of the visual hull")


def _evaluate(res, tris, diag) -> dict:
    """The lines, the patches, the fused model, the edges and the visual hull against the
    true surface ``tris`` (n, 3, 3) (world, m) of diagonal ``diag`` (m)."""
    from graspsense.modeling.base.metrics import surface_metrics
    from graspsense.perception.evaluation import edge_metrics, line_metrics, recovered_edges

    P = res.patches
    metrics = {"lines": line_metrics(res.lines, tris, diagonal=diag)}
    if P is not None and len(P):
        metrics["patches"] = surface_metrics(P.triangles, tris, diagonal=diag)
        metrics["edges"] = edge_metrics(tris, recovered_edges(res.lines, P.faces),
                                        diagonal=diag)
    if res.model is not None and len(res.model):
        metrics["model"] = surface_metrics(res.model.triangles, tris, diagonal=diag)
    if res.hull_points is not None:
        metrics["visual_hull"] = surface_metrics(res.hull_points, tris, diagonal=diag)
    return metrics


def write_outputs(run, res, out) -> dict:
    """Write what :func:`~graspsense.perception.pipeline.perceive` produced into ``out``
    and evaluate it against the run's ground truth when the run has one.

    Parameters
    ----------
    run : str or Path
        The run directory that was perceived (its ``ground_truth/`` is read here, through
        :func:`~graspsense.perception.dataset.runs.read_ground_truth`, and nowhere else).
    res : PerceptionResult
    out : str or Path
        Where ``model/`` (lines3d.json, visual_hull.npz, patches_vision.npz/.obj and
        patches_model.npz, vision fused with the hull), ``figures/`` and ``metrics.json``
        go.

    Returns
    -------
    dict
        The metrics (empty without ground truth).
    """
    out = Path(out)
    from graspsense.modeling.base.metrics import object_diagonal
    from graspsense.modeling.base.plots import patches_figure
    from graspsense.perception.dataset.runs import read_ground_truth
    from graspsense.perception.evaluation import true_creases
    from graspsense.perception.figures import lines3d_figure, lines_figure, matches_figure
    from graspsense.perception.lines.matching import fundamental

    def line_json(L):
        d = {"endpoints": L.endpoints.tolist(), "label": L.label, "views": L.views,
             "plane_residual_m": L.plane_residual, "spread_m": L.spread,
             "evidence": L.evidence}
        if L.generators is not None:
            d.update(radius_m=L.radius, radius_sigma_m=L.radius_sigma,
                     generators=L.generators.tolist())
        return d

    write_text(out / "model" / "lines3d.json",
                json.dumps(clean_json({"lines": [line_json(L) for L in res.lines]})) + "\n")
    if res.hull_points is not None:
        save_npz(out / "model" / "visual_hull.npz", surface_points=res.hull_points,
                  origin=res.hull.origin, voxel=np.array(res.hull.voxel))
    P = res.patches
    if P is not None:
        P.save(out / "model" / "patches_vision.npz")
        P.save_obj(out / "model" / "patches_vision.obj")
    f0 = res.frames[0]
    lines_figure(f0.image, res.segments[0], out / "figures" / "lines.png")
    if (0, 1) in res.matches:  # (views too far apart are not matched)
        F = fundamental(res.camera.K, res.frames[0].X_WC, res.frames[1].X_WC)
        matches_figure(res.frames[0].image, res.frames[1].image, res.segments[0],
                       res.segments[1], res.matches[(0, 1)], F, out / "figures" / "matches.png")
    metrics = {}
    truth_edges = tris = None
    if (Path(run) / RUN_FILES["pose"]).exists():
        gt = read_ground_truth(run)
        tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
        diag = object_diagonal(gt["triangles"])
        truth_edges = true_creases(tris)
        metrics = _evaluate(res, tris, diag)
        write_text(out / "metrics.json", json.dumps(clean_json(metrics)) + "\n")
    lines3d_figure(res.lines, res.hull_points, out / "figures" / "lines3d.png", truth_edges)
    _save_model(res.model, out, tris)
    if P is not None:
        patches_figure(P.triangles, P.uncertainty, out / "figures" / "patches.png",
                       seen=P.seen, truth=tris, truth_beside=tris is not None,
                       title=f"patches: {len(P.faces)} faces, {len(P)} triangles")
    return metrics
