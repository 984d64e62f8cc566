"""The patch mesh perception writes, the closed unseen face on the support plane, the
crease and marking labels, and :func:`build_patches`, which runs every stage of the
package (its doc)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.files import save_npz, write_obj
from graspsense.modeling.base.geometry import sample_surface
from graspsense.modeling.base.geometry import tangent_basis as _basis
from graspsense.perception.faces.bounds import (
    bound_face,
    boundary_distance,
    clip_lines,
    convex_hull,
    face_triangles,
    meeting_edges,
    orient_face,
    outline,
    overlaps,
    raster,
    simplify,
    snap,
)
from graspsense.perception.faces.curved import cap_face, sagitta, strips
from graspsense.perception.faces.planes import Face, find_faces, in_plane, same_face

__all__ = ["PatchMesh", "build_patches", "label_fixed", "unambiguous"]


@dataclass
class PatchMesh:
    """Triangle patches with uncertainty, as perception writes them.

    Attributes
    ----------
    triangles : ndarray, shape (n, 3, 3)
        Corners (world, m), counterclockwise from outside.
    normals : ndarray, shape (n, 3)
        Outward unit normals.
    uncertainty : ndarray, shape (n,)
        Prism heights (m).
    seen : ndarray, shape (n,), bool
    source : ndarray, shape (n,), int8
        Index into :data:`SOURCES`.
    faces : list of Face
    face_id : ndarray, shape (n,), int, optional
        The index in ``faces`` of each triangle's face (-1: a strip); None when unknown.
    """

    triangles: np.ndarray
    normals: np.ndarray
    uncertainty: np.ndarray
    seen: np.ndarray
    source: np.ndarray
    faces: list = field(default_factory=list)
    face_id: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.triangles)

    def sample(self, n: int = 20000, seed: int = 0) -> np.ndarray:
        """Area-weighted random surface points (n, 3), m; empty for an empty mesh."""
        if len(self.triangles) == 0:
            return np.zeros((0, 3))
        return sample_surface(self.triangles, n, np.random.default_rng(seed))

    def save(self, path) -> Path:
        """Write ``model/patches_vision.npz`` (the modeling format, plus ``seen`` and
        ``source``), atomically."""
        return save_npz(path, triangles=self.triangles, normals=self.normals,
                        uncertainty=self.uncertainty, seen=self.seen, source=self.source,
                        provenance=np.zeros(len(self), np.int8))

    def save_obj(self, path) -> Path:
        """Write the triangles as a Wavefront OBJ mesh (shared corners merged), atomically."""
        return write_obj(path, self.triangles, merge=True,
                         header="graspsense perception patches")


def _support_face(support_plane, seen_tris, seen_normals, dilated_contains, bound_pts,
                  step: float = tol.FACE_RASTER) -> Face | None:
    """The face on the support plane (see the module doc), or None."""
    n = -support_plane[:3]  # outward: into the support
    e1, e2 = _basis(n)
    o = -support_plane[3] * support_plane[:3]
    if len(bound_pts) < 3:
        return None
    q2all = np.c_[(bound_pts - o) @ e1, (bound_pts - o) @ e2]
    hull2 = convex_hull(q2all)
    lo, img, ij = raster(hull2, step)
    q2 = lo + ij * step
    q3 = o + q2[:, :1] * e1 + q2[:, 1:] * e2
    keep = dilated_contains(q3) if dilated_contains is not None else np.ones(len(q3), bool)
    up = support_plane[:3]
    cover = np.abs(seen_normals @ up) > 0.2 if len(seen_normals) else np.zeros(0, bool)
    if cover.any():
        # under a seen face: the point's projection along the support normal falls in a
        # seen, non-vertical triangle
        T = seen_tris[cover]
        T2 = np.stack([(T - o) @ e1, (T - o) @ e2], axis=-1)  # (t, 3, 2)
        under = np.zeros(len(q2), bool)
        for chunk in range(0, len(q2), 4096):
            p = q2[chunk:chunk + 4096, None, :]
            a, b, c = T2[None, :, 0], T2[None, :, 1], T2[None, :, 2]

            def cr(u, v, w):
                return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (
                    v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

            s1, s2, s3 = cr(a, b, p), cr(b, c, p), cr(c, a, p)
            inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
            under[chunk:chunk + 4096] = inside.any(axis=1)
        keep &= under
    if keep.sum() < 3:
        return None
    region = np.zeros_like(img)
    region[tuple(ij[keep].T)] = True
    out = outline(region, lo, step)
    if out is None:
        return None
    poly2 = simplify(snap(out, q2all, tol.VERTEX_SNAP))  # snapped corners may coincide
    if len(poly2) < 3:
        return None
    poly3 = o + poly2[:, :1] * e1 + poly2[:, 1:] * e2
    f = Face(np.r_[n, -n @ o], poly3, [], 0.0, seen=False)
    c = poly3.mean(axis=0)
    if np.cross(poly3 - c, np.roll(poly3, -1, axis=0) - c).sum(axis=0) @ n < 0:
        f.polygon = poly3[::-1].copy()
    return f




def label_fixed(lines, faces) -> None:
    """Label each fixed line ``crease``, ``marking`` or leave it ``fixed`` (module doc),
    with its evidence, in place."""
    for i, L in enumerate(lines):
        if L.label != "fixed":
            continue
        inside = [f for f in faces if (i in f.members) or (
            not f.seen and in_plane([L], f.plane)[0])]
        if not inside:
            L.evidence = {"faces": 0}
            continue
        best = 0.0
        for a in range(len(inside)):
            for b in range(a + 1, len(inside)):
                c = np.clip(inside[a].plane[:3] @ inside[b].plane[:3], -1.0, 1.0)
                best = max(best, float(np.degrees(np.arccos(c))))
        if best > tol.CREASE_DEG:
            L.label = "crease"
            L.evidence = {"faces": len(inside), "dihedral_deg": best}
            continue
        dist, ins = boundary_distance(inside[0], L.endpoints.mean(axis=0, keepdims=True))
        if ins[0] and dist[0] > tol.MARKING_INSET:
            L.label = "marking"
            L.evidence = {"faces": len(inside), "dihedral_deg": best,
                          "inset_m": float(dist[0])}
        else:
            L.label = "crease"
            L.evidence = {"faces": len(inside), "dihedral_deg": None,
                          "note": "on the boundary of one face; the other side was not "
                                  "reconstructed"}


def _hull_queries(hull, lines):
    """``(contains, dilated, voxel, centroid)``: the hull's membership test and that of
    the hull grown by a voxel (None without a hull), its voxel (m), and the object's
    centroid (3,) (the hull's, else the lines')."""
    if hull is not None and hull.occupied.any():
        from scipy import ndimage

        from graspsense.perception.hull.silhouettes import VoxelHull

        dil = VoxelHull(hull.origin, hull.voxel,
                        ndimage.binary_dilation(hull.occupied, iterations=1))
        return hull.contains, dil.contains, hull.voxel, hull.centres().mean(axis=0)
    centroid = np.concatenate([L.endpoints for L in lines]).mean(axis=0) if lines \
        else np.zeros(3)
    return None, None, 2e-3, centroid


def _seen_faces(lines, sp, contains, dilated, voxel) -> list:
    """The faces of the fixed lines, bounded (the support plane's left out: nobody saw
    it), without overlaps, bounded again once their meeting edges are known."""
    faces = []
    for f in find_faces(lines, contains, voxel):
        if sp is not None and same_face(f.plane, sp):
            continue  # the face the object rests on: it is closed below
        if bound_face(f, lines, contains, dilated, voxel) and not any(
                overlaps(f, g) for g in faces):
            faces.append(f)
    if meeting_edges(faces, dilated):
        faces = [f for f in faces if bound_face(f, lines, contains, dilated, voxel)]
    return faces


class _Pieces:
    """Triangles (k, 3, 3) gathered with their normals, prism heights and sources."""

    def __init__(self):
        self.tris, self.nrms, self.unc, self.src, self.fid = [], [], [], [], []

    def add(self, tris, normals, height, source: int, face: int = -1) -> None:
        self.tris.append(tris)
        self.nrms.append(normals)
        self.unc.append(np.broadcast_to(height, (len(tris),)).astype(np.float64))
        self.src.append(np.full(len(tris), source, np.int8))
        self.fid.append(np.full(len(tris), face, np.int64))

    def add_face(self, f, height, source: int, face: int) -> None:
        t = face_triangles(f)
        self.add(t, np.repeat(f.plane[None, :3], len(t), axis=0), height, source, face)

    def arrays(self):
        T = np.concatenate(self.tris) if self.tris else np.zeros((0, 3, 3))
        N = np.concatenate(self.nrms) if self.nrms else np.zeros((0, 3))
        U = np.concatenate(self.unc) if self.unc else np.zeros(0)
        S = np.concatenate(self.src) if self.src else np.zeros(0, np.int8)
        return T, N, U, S

    def face_ids(self) -> np.ndarray:
        return np.concatenate(self.fid) if self.fid else np.zeros(0, np.int64)


def _closed_support(pieces: _Pieces, sp, hull, dilated):
    """The unseen face on the support plane under what was seen, or None."""
    seen_t, seen_n, _, _ = pieces.arrays()
    near = seen_t.reshape(-1, 3)
    near = near[np.abs(near @ sp[:3] + sp[3]) <= 3e-3] if len(near) else near
    if len(near) < 3:
        near = hull.centres()
        near = near[np.abs(near @ sp[:3] + sp[3]) <= hull.voxel]
    return _support_face(sp, seen_t, seen_n, dilated, near)


def build_patches(lines, hull=None, support_plane=(0.0, 0.0, 1.0, 0.0)) -> PatchMesh:
    """Faces, strips and the closed support face of a perception result.

    Parameters
    ----------
    lines : list of Line3D
        Labelled ``fixed`` / ``extremal`` (relabelled ``crease`` / ``marking`` here).
    hull : VoxelHull or None
        The visual hull; without it faces are not checked against the cones and the
        support face is not closed.
    support_plane : (4,) or None
        ``(n, d)`` of the plane the object rests on, ``n`` up (world).

    Returns
    -------
    PatchMesh
    """
    sp = None if support_plane is None else np.asarray(support_plane, dtype=np.float64)
    contains, dilated, voxel, centroid = _hull_queries(hull, lines)
    faces = _seen_faces(lines, sp, contains, dilated, voxel)
    clip_lines(lines, faces)
    pieces = _Pieces()
    member_of = Counter(k for f in faces for k in f.members)
    for i, f in enumerate(faces):
        orient_face(f, contains, voxel, centroid)
        f.shared = max((member_of[k] for k in f.members), default=0)
        spread = float(np.mean([lines[k].spread for k in f.members])) if f.members else 0.0
        pieces.add_face(f, tol.MIN_PRISM + 2 * f.rms + spread, 0, i)
    for L in lines:
        if L.generators is not None:
            t, nn = strips(L, sp)
            pieces.add(t, nn, tol.MIN_PRISM + 2 * L.plane_residual + L.radius_sigma
                       + sagitta(L), 1)
    cap = cap_face(lines, sp)
    if cap is not None:
        faces.append(cap[0])
        pieces.add_face(cap[0], cap[1], 3, len(faces) - 1)
    if sp is not None and hull is not None and hull.occupied.any():
        sf = _closed_support(pieces, sp, hull, dilated)
        if sf is not None:
            faces.append(sf)
            pieces.add_face(sf, tol.UNSEEN_PRISM, 2, len(faces) - 1)
    label_fixed(lines, faces)
    T, N, U, S = pieces.arrays()
    return PatchMesh(T, N, U, S != 2, S, faces, pieces.face_ids())


def unambiguous(patches) -> np.ndarray:
    """Which vision triangles (n,) bool belong to a seen face none of whose lines is in
    more than two faces (``Face.shared``): on a polyhedron each line is the crease
    between two faces; the planes proposed through a curved surface share lines among
    three to five."""
    fid, faces = patches.face_id, patches.faces
    if fid is None or not faces:
        return np.zeros(len(patches), bool)
    good = np.array([f.seen and len(f.members) >= 2 and f.shared <= 2 for f in faces])
    return (fid >= 0) & good[np.clip(fid, 0, len(faces) - 1)]
