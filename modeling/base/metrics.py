"""Reconstruction against the truth: one Chamfer distance and one F-score for every stage.

With points ``P`` sampled (by area) from the reconstruction and ``T`` from the true
surface, the *accuracy* is ``mean_{p in P} d(p, truth)``, the *completeness*
``mean_{t in T} d(t, recon)``, and

    chamfer = accuracy + completeness                                    (metres)
    F@tau   = 2 precision recall / (precision + recall),
    precision = share of P within tau of the truth, recall = share of T within tau of
    the reconstruction,

with ``tau`` 1% and 2% of the object's bounding-box diagonal. Distances to a mesh are
exact point-to-triangle distances (:func:`mesh_distance`, Open3D's raycasting scene); a
reconstruction given as bare points (a baseline's point cloud) is reached by its nearest
point. The key is ``chamfer_m`` wherever it is reported.

Benchmarks summarise their runs with :func:`finite_median`.
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import sample_surface, surface_quadrature, triangle_areas

__all__ = ["mesh_distance", "object_diagonal", "surface_metrics", "fscore", "finite_median"]


def mesh_distance(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Exact distance (n,) of points (n, 3) to a triangle mesh (k, 3, 3), m (``inf``
    for an empty mesh)."""
    import open3d as o3d

    from graspsense.modeling.base.rays import open3d_scene

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(tris) == 0:
        return np.full(len(points), np.inf)
    scene = open3d_scene(tris)
    if len(points) == 0:
        return np.zeros(0)
    q = o3d.core.Tensor(points.astype(np.float32))
    return scene.compute_distance(q).numpy().astype(np.float64)


def object_diagonal(tris_object: np.ndarray) -> float:
    """Bounding-box diagonal (m) of a mesh (n, 3, 3) in its own frame."""
    return float(np.linalg.norm(np.ptp(np.asarray(tris_object).reshape(-1, 3), axis=0)))


def fscore(d_recon: np.ndarray, d_truth: np.ndarray, tau: float,
           w_recon: np.ndarray | None = None) -> float:
    """F-score at ``tau`` (m) from the reconstruction's distances to the truth (n,) and
    the truth's distances to the reconstruction (m,); ``w_recon`` (n,), optional, weighs
    the reconstruction's points (a quadrature's areas)."""
    near = d_recon < tau
    # np.sum, not a BLAS dot: its sum does not depend on how many threads BLAS runs
    p = float(np.mean(near)) if w_recon is None else \
        min(1.0, float(np.sum(w_recon * near) / np.sum(w_recon)))
    r = float(np.mean(d_truth < tau))
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def surface_metrics(recon: np.ndarray, tris: np.ndarray, n: int = 20000, seed: int = 0,
                    diagonal: float | None = None, quadrature: bool = False) -> dict:
    """Chamfer (m) and F-score at 1% and 2% of the diagonal, reconstruction vs truth.

    Parameters
    ----------
    recon : ndarray, shape (k, 3) or (k, 3, 3)
        Reconstructed points, or a reconstructed triangle mesh (sampled with ``n`` points,
        and reached exactly from the true samples).
    tris : ndarray, shape (m, 3, 3)
        The true surface.
    n : int
        Points sampled from each surface.
    seed : int
        Seed of the sampling.
    diagonal : float, optional
        The object's bounding-box diagonal (m) in its own frame; from ``tris`` otherwise.
    quadrature : bool
        For a mesh: integrate it triangle by triangle at the truth's sample density
        (:func:`~graspsense.modeling.base.geometry.surface_quadrature`) instead of
        drawing ``n`` points from it, so that two meshes that differ locally (a model
        before and after a touch) are measured on the same points wherever they agree.
        Drawn afresh, 8000 points put a standard deviation of 1-2.4% on the loop's
        whole-model Chamfer.

    Returns
    -------
    dict
        ``chamfer_m``, ``accuracy_m``, ``completeness_m``, ``diagonal_m``,
        ``fscore_1pct``, ``fscore_2pct`` (``chamfer_m`` is ``inf`` for an empty
        reconstruction).
    """
    rng = np.random.default_rng(seed)
    recon = np.asarray(recon, dtype=np.float64)
    if quadrature and recon.ndim != 3:
        raise ValueError(f"quadrature needs a triangle mesh (k, 3, 3), got points of shape "
                         f"{recon.shape}")
    truth = sample_surface(tris, n, rng)
    w = None
    if recon.ndim == 3:
        if quadrature and len(recon):
            pts, w = surface_quadrature(
                recon, n / triangle_areas(np.asarray(tris, dtype=np.float64)).sum())
        else:
            pts = sample_surface(recon, n, rng) if len(recon) else np.zeros((0, 3))
        d2 = mesh_distance(truth, recon)
    else:
        from scipy.spatial import cKDTree

        pts = recon.reshape(-1, 3)
        d2 = cKDTree(pts).query(truth)[0] if len(pts) else np.full(n, np.inf)
    d1 = mesh_distance(pts, tris)
    diag = object_diagonal(tris) if diagonal is None else float(diagonal)
    if len(pts) == 0:
        return {"chamfer_m": float("inf"), "diagonal_m": diag, "fscore_1pct": 0.0,
                "fscore_2pct": 0.0}
    # np.sum, not a BLAS dot: a run must measure the same in any worker (Ray's run BLAS
    # on one thread, and a dot's sum then differs in the last bits)
    acc = float(d1.mean()) if w is None else float(np.sum(w * d1) / np.sum(w))
    out = {"chamfer_m": acc + float(d2.mean()), "diagonal_m": diag,
           "accuracy_m": acc, "completeness_m": float(d2.mean())}
    for pct in (1, 2):
        out[f"fscore_{pct}pct"] = fscore(d1, d2, pct / 100 * diag, w)
    return out


def finite_median(values) -> float | None:
    """The median of the finite numbers among ``values`` (None and non-finite ones left
    out), or None when there are none: a benchmark's summary over its runs, where a run
    that found nothing reports None or infinity."""
    x = [float(v) for v in values if v is not None and np.isfinite(v)]
    return float(np.median(x)) if x else None
