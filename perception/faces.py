"""Triangle patches from the 3-D lines (stages 4, 5 and 7 of docs/design.md section 8).

**Faces.** Fixed lines are grouped into planar faces. Every pair of fixed lines that are
coplanar (two crossing lines that meet, or two parallel lines at a distance) proposes a
plane; a proposal must have the visual hull on exactly one side over most of the region
between its two lines (a plane through the inside of the object, such as the diagonal of
a box between two opposite edges, has the object on both sides; one spanning the mouth
of a notch has it on neither), and it is supported by the fixed lines that lie in it.
Proposals are taken greedily by supported line length, refitted by least squares on
their lines' ends, and merged when they agree.

**Bounds.** In the face's plane, the ends of its lines are snapped onto the corners where
two of its crossing lines meet; the convex hull of those points bounds the face. Where
that hull leaves the visual hull (a concave face, such as the top of the L-prism), the
face is the outline of the part inside the visual hull, simplified and snapped onto the
same corners. A face must be mostly inside the visual hull (the mouth of a notch is not)
and must not have the hull on both sides nearly everywhere. (The hull's excess over the
true surface, large above the top of an object seen from low elevations and in notches,
rules out a stricter one-side test at this stage.) The polygon is triangulated by ear
clipping; its normal points out of the visual hull.

**Curved surfaces.** An envelope fit (a sliding contour) carries the contour generator of
each view; extended over the envelope's whole extent along its axis (a view sees pieces
of its contour only), consecutive generators bound a strip of two triangles, the normal
pointing away from the envelope's axis.

**Caps.** Where most of the envelopes' generators end off the support plane at points
that are coplanar (within ``2 COPLANAR_TOL``) on a plane across their axes (the top of a
cylinder, whose rim gives no straight line), the convex hull of those ends closes the
strips as a cap; its prism height adds the spread of the ends along the axis.

**Unseen faces (stage 7).** No camera sees the face the object rests on. It is closed on
the known support plane: a point of that plane belongs to it when it is inside the visual
hull (every silhouette cone) and, if anything above it was seen, under a seen face. Its
outline is snapped onto the seen faces' corners on the support plane, and its triangles
get the prism height ``UNSEEN_PRISM`` and ``seen = False``, so that touch and planning
know the face is inferred.

**Creases and markings.** A fixed line in two faces that meet at more than ``CREASE_DEG``
(the support plane counts as a face) is a crease; one whose midpoint is inside a single
face, away from its boundary, is a marking on it (a painted line may run up to the face's
edge); a line on the boundary of one face whose other side was not
reconstructed is a crease by the boundary (the evidence says so); a line in no face stays
``fixed``.

**Uncertainty.** A face's triangles get the prism height ``MIN_PRISM + 2 rms + spread``:
the RMS distance of its lines' ends from the fitted plane and the mean spread of their
pairwise triangulations; a strip's the envelope's tangency residual (twice), its radius's
standard error and the chord's sagitta.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.files import save_npz, write_obj
from graspsense.modeling.base.geometry import sample_surface, triangulate_polygon
from graspsense.modeling.base.geometry import tangent_basis as _basis

__all__ = ["Face", "PatchMesh", "find_faces", "triangulate_polygon", "build_patches",
           "label_fixed", "sample_surface", "SOURCES"]

#: Where a patch came from, as stored in ``source``.
SOURCES = ("face", "strip", "closed", "cap")


@dataclass
class Face:
    """A planar face.

    Attributes
    ----------
    plane : ndarray, shape (4,)
        ``(n, d)``: unit outward normal ``n`` and offset, ``n . x + d = 0`` (world, m).
    polygon : ndarray, shape (k, 3)
        Boundary, counterclockwise seen from outside (world, m).
    members : list of int
        Indices of the 3-D lines in the face.
    rms : float
        RMS distance (m) of the members' ends from the plane.
    seen : bool
        False for a face closed from the support plane and the cones.
    edges : ndarray, shape (e, 2, 3)
        Creases inferred where this face's plane meets a neighbouring face's (m): edges no
        3-D line covered.
    """

    plane: np.ndarray
    polygon: np.ndarray
    members: list = field(default_factory=list)
    rms: float = 0.0
    seen: bool = True
    edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))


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
    """

    triangles: np.ndarray
    normals: np.ndarray
    uncertainty: np.ndarray
    seen: np.ndarray
    source: np.ndarray
    faces: list = field(default_factory=list)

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


# -- small geometry -------------------------------------------------------------------

def _probes(L) -> np.ndarray:
    e = L.endpoints
    return np.r_[e, e.mean(axis=0, keepdims=True)]


def _in_plane(lines, plane: np.ndarray) -> np.ndarray:
    """Which lines (bool per line) lie in the plane (4,)."""
    if not lines:
        return np.zeros(0, bool)
    P = np.array([_probes(L) for L in lines])  # (m, 3, 3)
    d = np.abs(P @ plane[:3] + plane[3])
    dirs = np.array([L.direction for L in lines])
    return (d.max(axis=1) <= tol.COPLANAR_TOL) & (
        np.abs(dirs @ plane[:3]) <= np.sin(np.radians(tol.IN_PLANE_DEG)))


def _fit_plane(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    c = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - c)
    if len(sv) < 2 or sv[1] < 1e-4:
        return None  # collinear
    n = vt[-1]
    plane = np.r_[n, -n @ c]
    return plane, float(np.sqrt(np.mean((points @ n - n @ c) ** 2)))


def _pair_plane(a, b) -> tuple[np.ndarray, np.ndarray] | None:
    """A plane (4,) through two coplanar lines and sample points (s, 3) of the region
    between them; None when they are not coplanar or too close to tell a plane."""
    da, db = a.direction, b.direction
    c = abs(da @ db)
    pa, pb = a.endpoints.mean(axis=0), b.endpoints.mean(axis=0)
    if c < np.cos(np.radians(tol.CROSS_DEG)):
        n = np.cross(da, db)
        n /= np.linalg.norm(n)
        if abs((pb - pa) @ n) > tol.COPLANAR_TOL:
            return None  # skew
        # where they meet, and whether that is near both segments
        M = np.c_[da, -db]
        s, t = np.linalg.lstsq(M, pb - pa, rcond=None)[0]
        q = pa + s * da
        for L, par in ((a, s), (b, t)):
            half = L.length / 2
            if abs(par) > half + tol.CORNER_REACH:
                return None
        far_a = a.endpoints[np.argmax(np.linalg.norm(a.endpoints - q, axis=1))]
        far_b = b.endpoints[np.argmax(np.linalg.norm(b.endpoints - q, axis=1))]
        w = np.linspace(0.1, 0.9, 5)
        samples = np.array([q + u * (far_a - q) + v * (far_b - q)
                            for u in w for v in w if u + v <= 1.0])
    elif c > np.cos(np.radians(tol.PARALLEL_DEG)):
        w = (pb - pa) - ((pb - pa) @ da) * da
        if np.linalg.norm(w) < 2 * tol.CORNER_REACH:
            return None  # the same line, or two pieces of it
        n = np.cross(da, w)
        n /= np.linalg.norm(n)
        bb = b.endpoints if (b.endpoints[1] - b.endpoints[0]) @ da > 0 else b.endpoints[::-1]
        aa = a.endpoints if (a.endpoints[1] - a.endpoints[0]) @ da > 0 else a.endpoints[::-1]
        g = np.linspace(0.1, 0.9, 5)
        samples = np.array([(1 - v) * ((1 - u) * aa[0] + u * aa[1])
                            + v * ((1 - u) * bb[0] + u * bb[1]) for u in g for v in g])
    else:
        return None
    n = n / np.linalg.norm(n)
    return np.r_[n, -n @ (pa + pb) / 2], samples


def _same_face(p: np.ndarray, q: np.ndarray) -> bool:
    c = p[:3] @ q[:3]
    if abs(c) < np.cos(np.radians(tol.SAME_FACE_DEG)):
        return False
    return abs(p[3] - np.sign(c) * q[3]) < tol.SAME_FACE_OFFSET


def find_faces(lines, contains, voxel: float) -> list:
    """Planes of fixed lines (see the module doc); the polygons are set by
    :func:`build_patches`.

    Parameters
    ----------
    lines : list of Line3D
    contains : callable or None
        The visual hull's occupancy test (points (n, 3) -> bool (n,)); None skips the
        check that a proposal has the outside on one side.
    voxel : float
        The hull's voxel (m).

    Returns
    -------
    list of Face
        With ``plane`` (unoriented until bounded), ``members`` and ``rms``.
    """
    fixed = [i for i, L in enumerate(lines) if L.generators is None and L.label != "extremal"]
    props = []
    for ii, i in enumerate(fixed):
        for j in fixed[ii + 1:]:
            r = _pair_plane(lines[i], lines[j])
            if r is None:
                continue
            plane, samples = r
            if contains is not None:
                off = tol.HULL_SIDE_VOXELS * voxel * plane[:3]
                one_side = contains(samples + off) ^ contains(samples - off)
                if np.mean(one_side) < tol.PAIR_SIDE_SHARE:
                    continue
            props.append(plane)
    fl = [lines[i] for i in fixed]
    scored = []
    for plane in props:
        m = _in_plane(fl, plane)
        scored.append((sum(fl[k].length for k in np.flatnonzero(m)), plane))
    scored.sort(key=lambda x: -x[0])
    faces: list = []
    for _, plane in scored:
        if any(_same_face(plane, f.plane) for f in faces):
            continue
        for _ in range(2):  # refit on the members, then re-collect them
            m = np.flatnonzero(_in_plane(fl, plane))
            if len(m) < 2:
                break
            fit = _fit_plane(np.concatenate([fl[k].endpoints for k in m]))
            if fit is None:
                break
            plane, rms = fit
        else:
            if any(_same_face(plane, f.plane) for f in faces):
                continue
            m = np.flatnonzero(_in_plane(fl, plane))
            if len(m) >= 2:
                faces.append(Face(plane, np.zeros((0, 3)), [fixed[k] for k in m], rms))
    return faces


# -- bounding faces --------------------------------------------------------------------

def _corners(seg2: np.ndarray) -> np.ndarray:
    """Meeting points (c, 2) of crossing 2-D segments (m, 2, 2) near an end of each."""
    out = []
    for i in range(len(seg2)):
        for j in range(i + 1, len(seg2)):
            a0, a1 = seg2[i]
            b0, b1 = seg2[j]
            da, db = a1 - a0, b1 - b0
            la, lb = np.linalg.norm(da), np.linalg.norm(db)
            if la < 1e-9 or lb < 1e-9:
                continue
            s = (da[0] * db[1] - da[1] * db[0]) / (la * lb)
            if abs(s) < np.sin(np.radians(tol.CROSS_DEG)):
                continue
            t, u = np.linalg.solve(np.c_[da, -db], b0 - a0)
            q = a0 + t * da
            if (min(np.linalg.norm(q - a0), np.linalg.norm(q - a1)) <= tol.CORNER_REACH
                    and min(np.linalg.norm(q - b0), np.linalg.norm(q - b1))
                    <= tol.CORNER_REACH):
                out.append(q)
    return np.array(out).reshape(-1, 2)


def _snap(points: np.ndarray, targets: np.ndarray, reach: float) -> np.ndarray:
    if len(targets) == 0 or len(points) == 0:
        return points
    d = np.linalg.norm(points[:, None] - targets[None], axis=2)
    k = np.argmin(d, axis=1)
    near = d[np.arange(len(points)), k] <= reach
    out = points.copy()
    out[near] = targets[k[near]]
    return out


def _simplify(poly: np.ndarray, merge: float = 5e-4, eps: float = 1e-4) -> np.ndarray:
    """Merge vertices closer than ``merge`` (m) and drop those within ``eps`` of the line
    through their neighbours."""
    keep = []
    for i in range(len(poly)):
        if not keep or np.linalg.norm(poly[i] - keep[-1]) > merge:
            keep.append(poly[i])
    if len(keep) > 1 and np.linalg.norm(keep[0] - keep[-1]) <= merge:
        keep.pop()
    p = np.array(keep).reshape(-1, 2)
    changed = True
    while changed and len(p) > 3:
        changed = False
        for i in range(len(p)):
            a, b, c = p[i - 1], p[i], p[(i + 1) % len(p)]
            ab, ac = b - a, c - a
            if abs(ab[0] * ac[1] - ab[1] * ac[0]) / max(np.linalg.norm(ac), 1e-12) < eps:
                p = np.delete(p, i, axis=0)
                changed = True
                break
    return p


def _convex_hull(points: np.ndarray) -> np.ndarray:
    import cv2

    h = cv2.convexHull(points.astype(np.float32)).reshape(-1, 2)
    # map back to the float64 points (cv2 works in float32)
    d = np.linalg.norm(points[:, None] - h[None].astype(np.float64), axis=2)
    return points[np.argmin(d, axis=0)]


def _outline(region: np.ndarray, origin: np.ndarray, step: float) -> np.ndarray | None:
    """Simplified outline (k, 2) of the largest region of a raster (plane coordinates)."""
    import cv2

    contours, _ = cv2.findContours(region.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    c = max(contours, key=cv2.contourArea)
    c = cv2.approxPolyDP(c, tol.OUTLINE_EPS / step, True).reshape(-1, 2)
    if len(c) < 3:
        return None
    # raster (col, row) -> plane coordinates; pixel centres, outline on the boundary
    return origin + c[:, ::-1].astype(np.float64) * step


def _raster(poly2: np.ndarray, step: float):
    import cv2

    lo = poly2.min(axis=0) - 2 * step
    hi = poly2.max(axis=0) + 2 * step
    shape = np.ceil((hi - lo) / step).astype(int) + 1
    img = np.zeros((shape[0], shape[1]), np.uint8)
    pts = np.rint((poly2 - lo) / step).astype(np.int32)[:, ::-1]  # (row=u, col=v) -> x,y
    cv2.fillPoly(img, [pts.reshape(-1, 1, 2)], 1)
    ij = np.argwhere(img > 0)
    return lo, img.astype(bool), ij


def _bound_face(face: Face, lines, contains, dilated, voxel: float,
                step: float = tol.FACE_RASTER) -> bool:
    """Set ``face.polygon`` (see the module doc); False when the face is not one: no
    area, mostly outside the visual hull, or with the hull on both sides nearly all over."""
    n = face.plane[:3]
    e1, e2 = _basis(n)
    o = -face.plane[3] * n
    seg3 = np.concatenate([np.array([lines[k].endpoints for k in face.members]).reshape(
        -1, 2, 3), face.edges])
    seg2 = np.stack([(seg3 - o) @ e1, (seg3 - o) @ e2], axis=-1)  # (m, 2, 2)
    corners = _corners(seg2)
    ends = _snap(seg2.reshape(-1, 2), corners, tol.CORNER_REACH)
    pts = np.unique(np.round(np.r_[ends, corners], 9), axis=0)
    if len(pts) < 3:
        return False
    hull2 = _simplify(_convex_hull(pts))
    if len(hull2) < 3:
        return False
    poly2 = hull2
    if contains is not None:
        lo, img, ij = _raster(hull2, step)
        q2 = lo + ij * step
        q3 = o + q2[:, :1] * e1 + q2[:, 1:] * e2
        keep = dilated(q3)
        if len(keep) == 0 or keep.mean() < tol.FACE_INSIDE_SHARE:
            return False
        off = tol.HULL_SIDE_VOXELS * voxel * n
        both = contains(q3[keep] + off) & contains(q3[keep] - off)
        if both.mean() > tol.FACE_BOTH_SHARE:
            return False  # through the inside
        if keep.mean() < 0.98:
            region = np.zeros_like(img)
            region[tuple(ij[keep].T)] = True
            out = _outline(region, lo, step)
            if out is None:
                return False
            poly2 = _simplify(_snap(out, np.r_[corners, ends], tol.VERTEX_SNAP))
            if len(poly2) < 3:
                return False
    face.polygon = o + poly2[:, :1] * e1 + poly2[:, 1:] * e2
    return True


def _meeting_edges(faces, dilated, reach: float = tol.CORNER_REACH) -> int:
    """Add to ``Face.edges`` the creases where two bounded faces' planes meet near both
    (one polygon's boundary runs along the other plane, and the other polygon comes near)
    and the meeting line lies in the visual hull; returns how many were added."""
    added = 0
    for i in range(len(faces)):
        for j in range(i + 1, len(faces)):
            f, g = faces[i], faces[j]
            nf, ng = f.plane[:3], g.plane[:3]
            u = np.cross(nf, ng)
            if np.linalg.norm(u) < np.sin(np.radians(tol.CREASE_DEG)):
                continue
            u /= np.linalg.norm(u)
            # a point on both planes
            A = np.array([nf, ng, u])
            p0 = np.linalg.solve(A, [-f.plane[3], -g.plane[3], 0.0])
            best = None
            for a, b in ((f, g), (g, f)):
                near = a.polygon[np.abs(a.polygon @ b.plane[:3] + b.plane[3]) <= reach]
                if len(near) < 2:
                    continue
                t = (near - p0) @ u
                if np.ptp(t) < 2 * reach:
                    continue
                seg = np.array([p0 + t.min() * u, p0 + t.max() * u])
                d, _ = _boundary_distance(b, seg)
                if np.max(d) > 2 * reach:
                    continue
                if best is None or np.ptp(t) > np.linalg.norm(best[1] - best[0]):
                    best = seg
            if best is None:
                continue
            if dilated is not None:
                probe = best[0] + np.linspace(0.05, 0.95, 10)[:, None] * (best[1] - best[0])
                if not dilated(probe).all():
                    continue
            covered = False
            for h in (f, g):
                for e in h.edges:
                    if (np.linalg.norm(e - best, axis=1).max() < reach
                            or np.linalg.norm(e[::-1] - best, axis=1).max() < reach):
                        covered = True
            if covered:
                continue
            for h in (f, g):
                h.edges = np.concatenate([h.edges, best[None]])
            added += 1
    return added


def _clip_lines(lines, faces) -> None:
    """Shorten a line that overshoots the polygon of a face it belongs to (by at most
    ``CORNER_REACH`` at each end): its back-projected ends are looser than the corners."""
    for i, L in enumerate(lines):
        for f in faces:
            if i not in f.members or len(f.polygon) < 3:
                continue
            e1, e2 = _basis(f.plane[:3])
            P = np.c_[f.polygon @ e1, f.polygon @ e2]
            a, b = L.endpoints
            a2, b2 = np.r_[a @ e1, a @ e2], np.r_[b @ e1, b @ e2]
            d = b2 - a2
            ts = []
            for k in range(len(P)):
                p, q = P[k], P[(k + 1) % len(P)]
                e = q - p
                den = d[0] * e[1] - d[1] * e[0]
                if abs(den) < 1e-12:
                    continue
                w = p - a2
                t = (w[0] * e[1] - w[1] * e[0]) / den
                s_ = (w[0] * d[1] - w[1] * d[0]) / den
                if -1e-9 <= s_ <= 1 + 1e-9:
                    ts.append(t)
            if len(ts) < 2:
                continue
            lo, hi = max(min(ts), 0.0), min(max(ts), 1.0)
            length = L.length
            if lo * length <= tol.CORNER_REACH and (1 - hi) * length <= tol.CORNER_REACH \
                    and hi > lo:
                L.endpoints = np.array([a + lo * (b - a), a + hi * (b - a)])


def _overlaps(f: Face, g: Face, max_deg: float = 3 * tol.SAME_FACE_DEG) -> bool:
    """Whether face ``f`` lies over the accepted face ``g`` (a near-copy of it)."""
    if abs(f.plane[:3] @ g.plane[:3]) < np.cos(np.radians(max_deg)):
        return False
    c = f.polygon.mean(axis=0)
    if abs(c @ g.plane[:3] + g.plane[3]) > tol.SAME_FACE_OFFSET:
        return False
    _, inside = _boundary_distance(g, c[None])
    return bool(inside[0])


def _orient(face: Face, contains, voxel: float, centroid: np.ndarray) -> None:
    """Make the normal point out of the hull and the polygon counterclockwise around it."""
    n = face.plane[:3]
    c = face.polygon.mean(axis=0)
    out = None
    if contains is not None:
        fwd, back = contains(np.array([c + 2 * voxel * n, c - 2 * voxel * n]))
        if fwd != back:
            out = bool(back)  # the inside is behind the plane
    if out is None:
        out = bool((c - centroid) @ n > 0)
    if not out:
        face.plane = -face.plane
        n = face.plane[:3]
    p = face.polygon
    area_n = np.cross(p - c, np.roll(p, -1, axis=0) - c).sum(axis=0) @ n
    if area_n < 0:
        face.polygon = p[::-1].copy()


def _face_triangles(face: Face) -> np.ndarray:
    n = face.plane[:3]
    e1, e2 = _basis(n)
    p = face.polygon
    tri = triangulate_polygon(np.c_[p @ e1, p @ e2], strict=False)
    t = p[tri]
    if len(t):
        wrong = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) @ n < 0
        t[wrong] = t[wrong][:, ::-1]
    return t


def _full_generators(line) -> np.ndarray:
    """Each view's generator (k, 2, 3) over the envelope's whole extent along its axis:
    a view sees only pieces of its contour, but on the locally cylindrical patch the
    envelope models, the generator runs the whole way."""
    a = line.direction
    g = line.generators
    t = g @ a  # (k, 2)
    foot = g[:, 0] - t[:, :1] * a
    return np.stack([foot + t.min() * a, foot + t.max() * a], axis=1)


def _strips(line, support_plane) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (2(k-1), 3, 3) and outward normals between consecutive generators."""
    g = _full_generators(line)
    a = line.direction
    if support_plane is not None:
        nz = support_plane[:3] @ a
        if abs(nz) > 1e-6:  # clip each generator to the support plane's upper side
            for i in range(len(g)):
                for e in range(2):
                    s = g[i, e] @ support_plane[:3] + support_plane[3]
                    if s < 0:
                        g[i, e] = g[i, e] - s / nz * a
    tris, nrm = [], []
    c = line.centre if line.centre is not None else g.reshape(-1, 3).mean(axis=0)
    for i in range(len(g) - 1):
        A, B = g[i], g[i + 1]
        ta, tb = A @ a, B @ a
        lo, hi = (min(ta) + min(tb)) / 2, (max(ta) + max(tb)) / 2
        if hi - lo < 1e-4:
            continue
        pa, pb = A[0] - (A[0] @ a) * a, B[0] - (B[0] @ a) * a
        q = [pa + lo * a, pa + hi * a, pb + hi * a, pb + lo * a]
        mid = (pa + pb) / 2
        out = mid - c - ((mid - c) @ a) * a
        for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
            t = np.array(t)
            nn = np.cross(t[1] - t[0], t[2] - t[0])
            if np.linalg.norm(nn) < 1e-12:
                continue
            nn /= np.linalg.norm(nn)
            if nn @ out < 0:
                t, nn = t[::-1], -nn
            tris.append(t)
            nrm.append(nn)
    return np.array(tris).reshape(-1, 3, 3), np.array(nrm).reshape(-1, 3)


def _sagitta(line) -> float:
    """Largest gap (m) between a strip's chord and the envelope circle."""
    if line.centre is None or len(line.generators) < 2:
        return 0.0
    a = line.direction
    g = line.generators[:, 0] - line.centre
    g = g - (g @ a)[:, None] * a
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    ang = np.arccos(np.clip(np.einsum("kd,kd->k", g[:-1], g[1:]), -1.0, 1.0))
    return float(line.radius * (1 - np.cos(np.max(ang) / 2)))


def _cap(lines, support_plane) -> tuple[Face, float] | None:
    """A planar cap over the generators' free ends (module doc), with its prism height."""
    env = [L for L in lines if L.generators is not None]
    if not env:
        return None
    pts, axes = [], []
    for L in env:
        for g in _full_generators(L):
            h = g @ support_plane[:3] + support_plane[3] if support_plane is not None \
                else g @ L.direction
            pts.append(g[int(np.argmax(h))])
        axes.append(L.direction)
    pts = np.array(pts)
    if support_plane is not None:
        pts = pts[pts @ support_plane[:3] + support_plane[3] > 3e-3]
    if len(pts) < 6:
        return None
    # inliers of the plane across the mean axis at the median height (an envelope that
    # stops short, seen only part of the way up, is left out), then refitted
    a = np.array(axes)
    axis = np.sign(a @ a[0])[:, None] * a
    axis = axis.sum(axis=0) / np.linalg.norm(axis.sum(axis=0))
    h = pts @ axis
    inl = np.abs(h - np.median(h)) <= 2 * tol.COPLANAR_TOL
    if inl.sum() < max(6, 0.6 * len(pts)):
        return None
    pts = pts[inl]
    fit = _fit_plane(pts)
    if fit is None:
        return None
    plane, rms = fit
    if rms > 2 * tol.COPLANAR_TOL:
        return None
    if np.min(np.abs(a @ plane[:3])) < np.cos(np.radians(10.0)):
        return None
    if support_plane is not None and plane[:3] @ support_plane[:3] < 0:
        plane = -plane
    elif support_plane is None and plane[:3] @ a[0] < 0:
        plane = -plane
    n = plane[:3]
    e1, e2 = _basis(n)
    q = pts - np.outer(pts @ n + plane[3], n)
    h2 = _simplify(_convex_hull(np.c_[q @ e1, q @ e2]))
    if len(h2) < 3:
        return None
    o = -plane[3] * n
    poly = o + h2[:, :1] * e1 + h2[:, 1:] * e2
    c = poly.mean(axis=0)
    if np.cross(poly - c, np.roll(poly, -1, axis=0) - c).sum(axis=0) @ n < 0:
        poly = poly[::-1].copy()
    spread = float(np.std(pts @ n))
    return Face(plane, poly, [], rms), tol.MIN_PRISM + 2 * rms + spread


def _support_face(support_plane, seen_tris, seen_normals, dilated_contains, bound_pts,
                  step: float = tol.FACE_RASTER) -> Face | None:
    """The face on the support plane (see the module doc), or None."""
    n = -support_plane[:3]  # outward: into the support
    e1, e2 = _basis(n)
    o = -support_plane[3] * support_plane[:3]
    if len(bound_pts) < 3:
        return None
    q2all = np.c_[(bound_pts - o) @ e1, (bound_pts - o) @ e2]
    hull2 = _convex_hull(q2all)
    lo, img, ij = _raster(hull2, step)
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
    out = _outline(region, lo, step)
    if out is None:
        return None
    poly2 = _snap(out, q2all, tol.VERTEX_SNAP)
    poly3 = o + poly2[:, :1] * e1 + poly2[:, 1:] * e2
    f = Face(np.r_[n, -n @ o], poly3, [], 0.0, seen=False)
    c = poly3.mean(axis=0)
    if np.cross(poly3 - c, np.roll(poly3, -1, axis=0) - c).sum(axis=0) @ n < 0:
        f.polygon = poly3[::-1].copy()
    return f


def _boundary_distance(face: Face, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) of points (s, 3) to the face's polygon boundary, and whether inside."""
    import cv2

    e1, e2 = _basis(face.plane[:3])
    p2 = np.c_[face.polygon @ e1, face.polygon @ e2].astype(np.float32)
    q2 = np.c_[pts @ e1, pts @ e2]
    d = np.array([cv2.pointPolygonTest(p2.reshape(-1, 1, 2), (float(x), float(y)), True)
                  for x, y in q2])
    return np.abs(d), d > 0


def label_fixed(lines, faces) -> None:
    """Label each fixed line ``crease``, ``marking`` or leave it ``fixed`` (module doc),
    with its evidence, in place."""
    for i, L in enumerate(lines):
        if L.label != "fixed":
            continue
        inside = [f for f in faces if (i in f.members) or (
            not f.seen and _in_plane([L], f.plane)[0])]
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
        dist, ins = _boundary_distance(inside[0], L.endpoints.mean(axis=0, keepdims=True))
        if ins[0] and dist[0] > tol.MARKING_INSET:
            L.label = "marking"
            L.evidence = {"faces": len(inside), "dihedral_deg": best,
                          "inset_m": float(dist[0])}
        else:
            L.label = "crease"
            L.evidence = {"faces": len(inside), "dihedral_deg": None,
                          "note": "on the boundary of one face; the other side was not "
                                  "reconstructed"}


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
    contains = dilated = None
    voxel = 2e-3
    centroid = np.zeros(3)
    if hull is not None and hull.occupied.any():
        from scipy import ndimage

        from graspsense.perception.hull.silhouettes import VoxelHull

        voxel = hull.voxel
        contains = hull.contains
        dil = VoxelHull(hull.origin, hull.voxel,
                        ndimage.binary_dilation(hull.occupied, iterations=1))
        dilated = dil.contains
        centroid = hull.centres().mean(axis=0)
    elif lines:
        centroid = np.concatenate([L.endpoints for L in lines]).mean(axis=0)
    faces = []
    for f in find_faces(lines, contains, voxel):
        if sp is not None and _same_face(f.plane, sp):
            continue  # the face the object rests on: nobody saw it, it is closed below
        if _bound_face(f, lines, contains, dilated, voxel) and not any(
                _overlaps(f, g) for g in faces):
            faces.append(f)
    if _meeting_edges(faces, dilated):
        faces = [f for f in faces if _bound_face(f, lines, contains, dilated, voxel)]
    _clip_lines(lines, faces)
    tris, nrms, unc, src = [], [], [], []
    for f in faces:
        _orient(f, contains, voxel, centroid)
        t = _face_triangles(f)
        spread = float(np.mean([lines[k].spread for k in f.members])) if f.members else 0.0
        tris.append(t)
        nrms.append(np.repeat(f.plane[None, :3], len(t), axis=0))
        unc.append(np.full(len(t), tol.MIN_PRISM + 2 * f.rms + spread))
        src.append(np.zeros(len(t), np.int8))
    for L in lines:
        if L.generators is None:
            continue
        t, nn = _strips(L, sp)
        sag = _sagitta(L)
        tris.append(t)
        nrms.append(nn)
        unc.append(np.full(len(t), tol.MIN_PRISM + 2 * L.plane_residual + L.radius_sigma
                           + sag))
        src.append(np.ones(len(t), np.int8))
    cap = _cap(lines, sp)
    if cap is not None:
        f, h = cap
        t = _face_triangles(f)
        faces.append(f)
        tris.append(t)
        nrms.append(np.repeat(f.plane[None, :3], len(t), axis=0))
        unc.append(np.full(len(t), h))
        src.append(np.full(len(t), 3, np.int8))
    seen_t = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
    seen_n = np.concatenate(nrms) if nrms else np.zeros((0, 3))
    if sp is not None and hull is not None and hull.occupied.any():
        near = seen_t.reshape(-1, 3)
        near = near[np.abs(near @ sp[:3] + sp[3]) <= 3e-3] if len(near) else near
        if len(near) < 3:
            near = hull.centres()
            near = near[np.abs(near @ sp[:3] + sp[3]) <= voxel]
        sf = _support_face(sp, seen_t, seen_n, dilated, near)
        if sf is not None:
            faces.append(sf)
            t = _face_triangles(sf)
            tris.append(t)
            nrms.append(np.repeat(sf.plane[None, :3], len(t), axis=0))
            unc.append(np.full(len(t), tol.UNSEEN_PRISM))
            src.append(np.full(len(t), 2, np.int8))
    label_fixed(lines, faces)
    T = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
    N = np.concatenate(nrms) if nrms else np.zeros((0, 3))
    U = np.concatenate(unc) if unc else np.zeros(0)
    S = np.concatenate(src) if src else np.zeros(0, np.int8)
    return PatchMesh(T, N, U, S != 2, S, faces)
