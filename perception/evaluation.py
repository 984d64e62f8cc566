"""Evaluation of perception against ground truth (no stage of perception reads it).

Lengths are relative to the object's bounding-box diagonal in its own frame (``tau``
defaults to 2% of it), so that the metrics do not change with the object's yaw.

- 3-D line *precision*: the share of lines whose ends and midpoint lie within ``tau`` of
  a true crease (a mesh edge whose faces meet at more than ``crease_deg``) or of the true
  surface; ``crease_precision`` the share of lines labelled ``crease`` that lie on a true
  crease;
- *recall*: the share of true crease length within ``tau`` of a line that is not
  extremal (sampled every millimetre); *edges recovered*: the true edges (collinear
  crease pieces merged) of which at least 90% of the length is within ``tau`` of a line
  or of a patch face's boundary;
- *classification accuracy* against true labels: a line on a true crease is a
  ``crease``; one elsewhere on a curved surface (within ``tau`` of a mesh edge whose faces
  meet at between 1 degree and ``crease_deg``: the tessellation of a curved surface) is
  ``extremal`` (judged at its midpoint); any other line on the surface is a ``marking``;
- Chamfer distance (the sum of the two mean distances) and F-score at 1% and 2% of the
  diagonal. Distances to a mesh are exact point-to-triangle distances (Open3D's raycasting
  scene); a point cloud (the baselines) is reached by its nearest point.
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import sample_surface, surface_quadrature, triangle_areas
from graspsense.modeling.base.metrics import mesh_distance, object_diagonal

__all__ = ["mesh_edges", "true_creases", "true_edges", "object_diagonal",
           "point_segment_distance", "mesh_distance", "line_metrics", "recovered_edges",
           "edge_metrics",
           "tsdf_points", "near_metrics"]


def mesh_edges(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interior mesh edges (k, 2, 3) and their dihedral angles (k,), degrees (0: flat):
    the edges exactly two triangles share, vertices merged to 1e-7 m
    (:func:`graspsense.modeling.base.geometry.edge_pairs`)."""
    from graspsense.modeling.base.geometry import edge_pairs, triangle_normals

    t = np.asarray(tris, dtype=np.float64)
    if len(t) == 0:
        return np.zeros((0, 2, 3)), np.zeros(0)
    n = triangle_normals(t)
    v, edges, a, b, manifold = edge_pairs(t)
    a, b = a[manifold], b[manifold]
    ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n[a], n[b]), -1, 1)))
    return v[edges[manifold]].reshape(-1, 2, 3), ang


def true_creases(tris: np.ndarray, crease_deg: float = 30.0) -> np.ndarray:
    """Mesh edges (k, 2, 3) whose two faces meet at more than ``crease_deg``."""
    e, ang = mesh_edges(tris)
    return e[ang > crease_deg]


def true_edges(creases: np.ndarray, tol: float = 1e-6) -> list:
    """Crease pieces (k, 2, 3) merged into maximal straight edges: a list of (2, 3).

    Pieces that share an end (within ``tol``) and run along one line (the other end
    within ``tol`` of it) are one edge; each edge spans its pieces' extreme ends along
    that line. Connected pieces are found with a union-find over the shared ends, so a
    crease split into thousands of pieces (a subdivided mesh) merges in linear time."""
    c = np.asarray(creases, dtype=np.float64).reshape(-1, 2, 3)
    k = len(c)
    if k == 0:
        return []
    d = c[:, 1] - c[:, 0]
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    ends = np.round(c.reshape(-1, 3) / tol).astype(np.int64)
    _, vid = np.unique(ends, axis=0, return_inverse=True)
    vid = vid.reshape(k, 2)
    parent = np.arange(k)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    by_end: dict = {}
    for i, (u, w) in enumerate(vid.tolist()):
        for x in (u, w):
            by_end.setdefault(x, []).append(i)
    for members in by_end.values():
        for ii, i in enumerate(members):
            for j in members[ii + 1:]:
                # collinear: j's far end lies on i's line
                off = c[j] - c[i, 0]
                perp = off - (off @ d[i])[:, None] * d[i]
                if np.all(np.linalg.norm(perp, axis=1) <= tol):
                    ri, rj = root(i), root(j)
                    if ri != rj:
                        parent[rj] = ri
    groups: dict = {}
    for i in range(k):
        groups.setdefault(root(i), []).append(i)
    out = []
    for members in groups.values():
        pts = c[members].reshape(-1, 3)
        s = (pts - pts[0]) @ d[members[0]]
        out.append(np.array([pts[np.argmin(s)], pts[np.argmax(s)]]))
    return out


def point_segment_distance(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distance of points (n, 3) to their nearest segment (k, 2, 3): (n,)."""
    if len(segs) == 0:
        return np.full(len(p), np.inf)
    out = np.empty(len(p))
    a, b = segs[:, 0], segs[:, 1]
    d = b - a
    dd = np.maximum(np.einsum("kd,kd->k", d, d), 1e-300)
    for s in range(0, len(p), 2048):
        q = p[s:s + 2048]
        t = np.clip(np.einsum("nkd,kd->nk", q[:, None] - a[None], d) / dd, 0, 1)
        r = a[None] + t[..., None] * d[None]
        out[s:s + 2048] = np.min(np.linalg.norm(q[:, None] - r, axis=2), axis=1)
    return out


def _probes(lines) -> np.ndarray:
    ends = np.array([L.endpoints for L in lines])
    return np.concatenate([ends, ends.mean(axis=1, keepdims=True)], axis=1)  # (m, 3, 3)


def _crease_samples(creases: np.ndarray, step: float = 1e-3) -> np.ndarray:
    samples = []
    for a, b in creases:
        n = max(int(np.linalg.norm(b - a) / step), 1)
        samples.append(a + (np.arange(n) + 0.5)[:, None] / n * (b - a))
    return np.concatenate(samples) if samples else np.zeros((0, 3))


def line_metrics(lines, tris: np.ndarray, tau: float | None = None,
                 diagonal: float | None = None, crease_deg: float = 30.0) -> dict:
    """Precision, recall and classification of 3-D lines (see the module doc).

    Parameters
    ----------
    lines : list of Line3D
    tris : ndarray, shape (n, 3, 3)
        The true surface, in the lines' (world) frame.
    diagonal : float, optional
        The object's own bounding-box diagonal (m); the world box of ``tris`` otherwise.
    """
    edges, ang = mesh_edges(tris)
    creases = edges[ang > crease_deg]
    soft = edges[(ang > 1.0) & (ang <= crease_deg)]
    diag = object_diagonal(tris) if diagonal is None else float(diagonal)
    tau = 0.02 * diag if tau is None else tau
    base = {"tau_m": tau, "diagonal_m": diag, "creases": len(creases)}
    if not lines:
        return dict(base, lines=0, precision=0.0, crease_precision=None, recall=0.0,
                    classification_accuracy=None, confusion={})
    probe = _probes(lines)
    m = len(lines)
    d_crease = point_segment_distance(probe.reshape(-1, 3), creases).reshape(m, 3)
    d_surf = mesh_distance(probe.reshape(-1, 3), tris).reshape(m, 3)
    d_soft = point_segment_distance(probe.reshape(-1, 3), soft).reshape(m, 3)
    on_crease = np.all(d_crease <= tau, axis=1)
    on_surface = np.all(d_surf <= tau, axis=1)
    curved = d_soft[:, 2] <= tau  # the midpoint: a contour's ends reach past the rims
    labels = np.array([L.label for L in lines])
    truth = np.where(on_crease, "crease", np.where(curved, "extremal", "marking"))
    samples = _crease_samples(creases)
    edge_like = [i for i, L in enumerate(lines) if L.label != "extremal"]
    ends = np.array([lines[i].endpoints for i in edge_like]).reshape(-1, 2, 3)
    covered = point_segment_distance(samples, ends) <= tau
    is_crease = labels == "crease"
    confusion: dict = {}
    for t, lab in zip(truth, labels, strict=True):
        confusion.setdefault(str(t), {}).setdefault(str(lab), 0)
        confusion[str(t)][str(lab)] += 1
    return dict(base, lines=m, precision=float(np.mean(on_crease | on_surface)),
                crease_precision=float(on_crease[is_crease].mean()) if is_crease.any()
                else None,
                recall=float(covered.mean()) if len(samples) else 0.0,
                classification_accuracy=float(np.mean(labels == truth)),
                confusion=confusion)


def recovered_edges(lines, faces=()) -> np.ndarray:
    """Segments (k, 2, 3) a perception result claims as edges: its 3-D lines that are not
    extremal, and the boundary edges of its faces' polygons."""
    segs = [L.endpoints for L in lines if L.label != "extremal"]
    for f in faces:
        segs += [np.stack([a, b]) for a, b in zip(f.polygon, np.roll(f.polygon, -1, 0),
                                                   strict=True)]
    return np.array(segs, dtype=np.float64).reshape(-1, 2, 3)


def edge_metrics(tris: np.ndarray, segments: np.ndarray, tau: float | None = None,
                 diagonal: float | None = None, share: float = 0.9,
                 crease_deg: float = 30.0) -> dict:
    """How many true edges are recovered: at least ``share`` of an edge's length within
    ``tau`` of the recovered segments (k, 2, 3) (lines and patch-face boundaries)."""
    diag = object_diagonal(tris) if diagonal is None else float(diagonal)
    tau = 0.02 * diag if tau is None else tau
    edges = true_edges(true_creases(tris, crease_deg))
    cover = []
    for e in edges:
        s = _crease_samples(e[None])
        cover.append(float(np.mean(point_segment_distance(s, segments) <= tau)))
    cover = np.array(cover)
    return {"edges": len(edges), "edges_recovered": int(np.sum(cover >= share)),
            "worst_edge_coverage": float(cover.min()) if len(cover) else None,
            "tau_m": tau}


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


def near_metrics(recon: np.ndarray, tris: np.ndarray, centers: np.ndarray,
                 radius: float = 0.02, n: int = 20000, seed: int = 0) -> dict:
    """Chamfer (m) of a reconstructed mesh against the truth within ``radius`` (m) of
    any of ``centers`` (k, 3): the mean distance of the reconstruction's samples there to
    the true surface (accuracy) plus that of the true surface's samples there to the
    reconstruction (completeness). Where a grasp's contacts sit is where the model has to
    be right.

    The truth's ``n`` samples are drawn with ``seed``; the reconstruction is integrated
    triangle by triangle at the truth's sample density
    (:func:`~graspsense.modeling.base.geometry.surface_quadrature`), so two models that
    differ only locally (before and after a touch) are measured on the same points
    wherever they agree, and the difference of their Chamfers is the change, not
    resampling noise.

    Parameters
    ----------
    recon : ndarray, shape (r, 3, 3)
    tris : ndarray, shape (m, 3, 3)
    centers : ndarray, shape (k, 3)
    """
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    recon = np.asarray(recon, dtype=np.float64).reshape(-1, 3, 3)
    if len(c) == 0 or len(recon) == 0:
        return {"chamfer_m": float("inf"), "radius_m": float(radius), "samples": 0}
    rng = np.random.default_rng(seed)

    def near(p):
        return np.min(np.linalg.norm(p[:, None] - c[None], axis=2), axis=1) <= radius

    truth = sample_surface(tris, n, rng)
    truth = truth[near(truth)]
    if len(truth) == 0:
        return {"chamfer_m": float("inf"), "radius_m": float(radius), "samples": 0}
    pts, w = surface_quadrature(recon, n / triangle_areas(
        np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)).sum())
    keep = near(pts)
    pts, w = pts[keep], w[keep]
    comp = mesh_distance(truth, recon)
    # np.sum, not a BLAS dot, whose sum depends on BLAS's threads (one in a Ray worker)
    acc = float(np.sum(w * mesh_distance(pts, tris)) / np.sum(w)) if len(pts) else np.inf
    return {"chamfer_m": float(acc + comp.mean()), "accuracy_m": acc,
            "completeness_m": float(comp.mean()), "radius_m": float(radius),
            "samples": int(len(truth) + len(pts))}
