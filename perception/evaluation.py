"""Evaluation of perception against ground truth (read here and only here).

- 3-D line *precision*: the share of lines whose endpoints and midpoint lie within ``tau``
  of a true crease (a mesh edge whose faces meet at more than ``crease_deg``);
- *recall*: the share of true crease length within ``tau`` of some 3-D line (sampled every
  millimetre);
- *classification accuracy*: a line near a true crease should be ``fixed``, any other
  (a contour of a curved surface) ``extremal``;
- Chamfer distance and F-score at 1% and 2% of the bounding-box diagonal between sampled
  reconstruction points and the true surface.
``tau`` defaults to 2% of the object's bounding-box diagonal.
"""

from __future__ import annotations

import numpy as np

__all__ = ["true_creases", "point_segment_distance", "line_metrics", "surface_metrics",
           "tsdf_points"]


def true_creases(tris: np.ndarray, crease_deg: float = 30.0) -> np.ndarray:
    """Mesh edges (k, 2, 3) whose two faces meet at more than ``crease_deg``."""
    edges: dict = {}
    for t in tris:
        n = np.cross(t[1] - t[0], t[2] - t[0])
        n /= np.linalg.norm(n)
        for a, b in ((0, 1), (1, 2), (2, 0)):
            k = tuple(sorted([tuple(np.round(t[a], 7)), tuple(np.round(t[b], 7))]))
            edges.setdefault(k, []).append(n)
    out = [k for k, ns in edges.items()
           if len(ns) == 2 and ns[0] @ ns[1] < np.cos(np.radians(crease_deg))]
    return np.array(out, dtype=np.float64).reshape(-1, 2, 3)


def point_segment_distance(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distance of points (n, 3) to their nearest segment (k, 2, 3): (n,)."""
    if len(segs) == 0:
        return np.full(len(p), np.inf)
    a, b = segs[:, 0], segs[:, 1]
    d = b - a
    t = np.clip(np.einsum("nkd,kd->nk", p[:, None] - a[None], d) / np.maximum(
        np.einsum("kd,kd->k", d, d), 1e-300), 0, 1)
    q = a[None] + t[..., None] * d[None]
    return np.min(np.linalg.norm(p[:, None] - q, axis=2), axis=1)


def line_metrics(lines, tris: np.ndarray, tau: float | None = None) -> dict:
    """Precision, recall and classification accuracy of 3-D lines (see module doc)."""
    creases = true_creases(tris)
    diag = float(np.linalg.norm(np.ptp(tris.reshape(-1, 3), axis=0)))
    tau = 0.02 * diag if tau is None else tau
    if not lines:
        return {"lines": 0, "precision": 0.0, "recall": 0.0, "classification_accuracy": None,
                "tau_m": tau, "creases": len(creases)}
    ends = np.array([L.endpoints for L in lines])
    probe = np.concatenate([ends, ends.mean(axis=1, keepdims=True)], axis=1)
    d = point_segment_distance(probe.reshape(-1, 3), creases).reshape(len(lines), 3)
    on_crease = np.all(d <= tau, axis=1)
    samples = []
    for a, b in creases:
        n = max(int(np.linalg.norm(b - a) / 1e-3), 1)
        samples.append(a + (np.arange(n) + 0.5)[:, None] / n * (b - a))
    samples = np.concatenate(samples) if samples else np.zeros((0, 3))
    covered = point_segment_distance(samples, ends) <= tau
    truth_label = np.where(on_crease, "fixed", "extremal")
    labels = np.array([L.label for L in lines])
    return {"lines": len(lines), "precision": float(on_crease.mean()),
            "recall": float(covered.mean()) if len(samples) else 0.0,
            "classification_accuracy": float(np.mean(labels == truth_label)),
            "tau_m": tau, "creases": len(creases)}


def surface_metrics(points: np.ndarray, tris: np.ndarray, n: int = 20000, seed: int = 0) -> dict:
    """Chamfer (m) and F-score at 1% and 2% of the diagonal, points (k, 3) vs the truth."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    a = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    k = rng.choice(len(tris), n, p=a / a.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], 1)
    truth = np.einsum("nk,nkd->nd", w, tris[k])
    d1, _ = cKDTree(truth).query(points)
    d2, _ = cKDTree(points).query(truth)
    diag = float(np.linalg.norm(np.ptp(tris.reshape(-1, 3), axis=0)))
    out = {"chamfer_m": float(d1.mean() + d2.mean()), "diagonal_m": diag}
    for pct in (1, 2):
        tau = pct / 100 * diag
        p, r = float(np.mean(d1 < tau)), float(np.mean(d2 < tau))
        out[f"fscore_{pct}pct"] = 0.0 if p + r == 0 else 2 * p * r / (p + r)
    return out


def tsdf_points(K, width, height, poses, depths, origin=(-0.15, -0.15, -0.05),
                length: float = 0.3, voxel: float = 0.002, trunc: float = 0.008,
                max_depth: float = 1.0) -> np.ndarray:
    """Baseline: Open3D TSDF fusion of (ground-truth) depth maps, as surface points (n, 3).

    A privileged upper bound for the vision pipeline: it fuses the true metric depth. A
    uniform volume of side ``length`` (m) from ``origin`` (Open3D's scalable volume
    returned nothing here, measured with open3d-cpu 0.20).
    """
    import open3d as o3d

    vol = o3d.pipelines.integration.UniformTSDFVolume(
        length=length, resolution=int(round(length / voxel)), sdf_trunc=trunc,
        color_type=o3d.pipelines.integration.TSDFVolumeColorType.RGB8,
        origin=np.asarray(origin, dtype=np.float64))
    intr = o3d.camera.PinholeCameraIntrinsic(int(width), int(height), float(K[0, 0]),
                                             float(K[1, 1]), float(K[0, 2]), float(K[1, 2]))
    color = o3d.geometry.Image(np.zeros((height, width, 3), np.uint8))
    for X, d in zip(poses, depths, strict=True):
        depth = o3d.geometry.Image(np.ascontiguousarray(d, dtype=np.float32))
        rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
            color, depth, depth_scale=1.0, depth_trunc=max_depth, convert_rgb_to_intensity=False)
        vol.integrate(rgbd, intr, np.linalg.inv(X))
    return np.asarray(vol.extract_point_cloud().points)
