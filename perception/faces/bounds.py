"""A face's outline in its plane: its lines' ends snapped onto the corners where its
crossing lines meet, bounded by their convex hull or, where that leaves the visual hull,
by the outline of the part inside it; then oriented and triangulated (the package doc,
**Bounds**)."""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.geometry import tangent_basis as _basis
from graspsense.modeling.base.geometry import triangulate_polygon
from graspsense.perception.faces.planes import Face

__all__ = ["bound_face", "clip_lines", "meeting_edges", "orient_face", "face_triangles",
           "overlaps", "outline", "raster", "snap", "convex_hull", "simplify",
           "boundary_distance", "chain_loop", "loop_inside"]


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


def snap(points: np.ndarray, targets: np.ndarray, reach: float) -> np.ndarray:
    if len(targets) == 0 or len(points) == 0:
        return points
    d = np.linalg.norm(points[:, None] - targets[None], axis=2)
    k = np.argmin(d, axis=1)
    near = d[np.arange(len(points)), k] <= reach
    out = points.copy()
    out[near] = targets[k[near]]
    return out


def simplify(poly: np.ndarray, merge: float = 5e-4, eps: float = 1e-4) -> np.ndarray:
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


def convex_hull(points: np.ndarray) -> np.ndarray:
    import cv2

    h = cv2.convexHull(points.astype(np.float32)).reshape(-1, 2)
    # map back to the float64 points (cv2 works in float32)
    d = np.linalg.norm(points[:, None] - h[None].astype(np.float64), axis=2)
    return points[np.argmin(d, axis=0)]


def chain_loop(seg2: np.ndarray, reach: float) -> np.ndarray | None:
    """The closed outline (k, 2) that segments (m, 2, 2) in a plane (m) make end to end,
    or None when they make none.

    Ends within ``reach`` (m) of each other are one corner (their mean). The segments must
    then form one simple cycle: every corner the end of exactly two of them, all joined,
    no two crossing. A face's lines that run all the way round it give its outline
    exactly, concave corners included, where the raster of the visual hull gives a
    staircase. Two segments between the same two corners are one edge (a line and the
    crease inferred along it); gaps, lines inside the face or a branch give None.
    """
    seg2 = np.asarray(seg2, dtype=np.float64).reshape(-1, 2, 2)
    if len(seg2) < 3:
        return None
    ends = seg2.reshape(-1, 2)
    label = -np.ones(len(ends), np.int64)
    for i in range(len(ends)):  # ends within reach of a labelled one join its corner
        if label[i] < 0:
            near = np.linalg.norm(ends - ends[i], axis=1) <= reach
            label[near & (label < 0)] = label.max() + 1
    k = label.max() + 1
    corner = np.array([ends[label == c].mean(axis=0) for c in range(k)])
    edge = np.unique(np.sort(label.reshape(-1, 2), axis=1), axis=0)  # one edge, seen twice
    if k != len(edge) or np.any(edge[:, 0] == edge[:, 1]) or \
            np.any(np.bincount(edge.ravel(), minlength=k) != 2):
        return None
    order, used, at = [int(edge[0, 0])], {0}, int(edge[0, 1])
    while at != order[0]:
        order.append(at)
        nxt = [j for j in np.flatnonzero((edge == at).any(axis=1)) if j not in used]
        if not nxt:
            return None
        used.add(int(nxt[0]))
        e = edge[nxt[0]]
        at = int(e[1] if e[0] == at else e[0])
    if len(order) != k:
        return None  # more than one cycle
    poly = corner[order]
    a, b = poly, np.roll(poly, -1, axis=0)
    for i in range(k):  # no two edges that share no corner may cross
        for j in range(i + 2, k):
            if (j + 1) % k == i:
                continue
            if _crosses(a[i], b[i], a[j], b[j]):
                return None
    return poly


def _crosses(p, q, r, s) -> bool:
    """Whether 2-D segments pq and rs cross (properly or touching)."""
    def side(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = side(r, s, p), side(r, s, q)
    d3, d4 = side(p, q, r), side(p, q, s)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0)


def loop_inside(poly2: np.ndarray, o, e1, e2, dilated, step: float) -> float:
    """The share (0-1) of a plane polygon's raster (``poly2`` (k, 2) in the plane's
    coordinates: origin ``o``, axes ``e1``, ``e2``, m) inside the dilated visual hull."""
    lo, _, ij = raster(poly2, step)
    if not len(ij):
        return 0.0
    q2 = lo + ij * step
    return float(np.mean(dilated(o + q2[:, :1] * e1 + q2[:, 1:] * e2)))


def outline(region: np.ndarray, origin: np.ndarray, step: float) -> np.ndarray | None:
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


def raster(poly2: np.ndarray, step: float):
    import cv2

    lo = poly2.min(axis=0) - 2 * step
    hi = poly2.max(axis=0) + 2 * step
    shape = np.ceil((hi - lo) / step).astype(int) + 1
    img = np.zeros((shape[0], shape[1]), np.uint8)
    pts = np.rint((poly2 - lo) / step).astype(np.int32)[:, ::-1]  # (row=u, col=v) -> x,y
    cv2.fillPoly(img, [pts.reshape(-1, 1, 2)], 1)
    ij = np.argwhere(img > 0)
    return lo, img.astype(bool), ij


def bound_face(face: Face, lines, contains, dilated, voxel: float,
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
    ends = snap(seg2.reshape(-1, 2), corners, tol.CORNER_REACH)
    pts = np.unique(np.round(np.r_[ends, corners], 9), axis=0)
    if len(pts) < 3:
        return False
    hull2 = simplify(convex_hull(pts))
    if len(hull2) < 3:
        return False
    poly2 = hull2
    if contains is not None:
        lo, img, ij = raster(hull2, step)
        q2 = lo + ij * step
        q3 = o + q2[:, :1] * e1 + q2[:, 1:] * e2
        keep = dilated(q3)
        if len(keep) == 0 or keep.mean() < tol.FACE_INSIDE_SHARE:
            return False
        off = tol.HULL_SIDE_VOXELS * voxel * n
        both = contains(q3[keep] + off) & contains(q3[keep] - off)
        if both.mean() > tol.FACE_BOTH_SHARE:
            return False  # through the inside
        loop = chain_loop(ends.reshape(-1, 2, 2), tol.LOOP_REACH) \
            if keep.mean() < tol.BOUND_INSIDE_SHARE else None
        if loop is not None and loop_inside(loop, o, e1, e2, dilated, step) >= \
                tol.BOUND_INSIDE_SHARE:
            poly2 = simplify(loop)  # the face's own lines go all the way round it
        elif keep.mean() < tol.BOUND_INSIDE_SHARE:
            region = np.zeros_like(img)
            region[tuple(ij[keep].T)] = True
            out = outline(region, lo, step)
            if out is None:
                return False
            poly2 = simplify(snap(out, np.r_[corners, ends], tol.VERTEX_SNAP))
            if len(poly2) < 3:
                return False
    face.polygon = o + poly2[:, :1] * e1 + poly2[:, 1:] * e2
    return True


def meeting_edges(faces, dilated, reach: float = tol.CORNER_REACH) -> int:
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
                d, _ = boundary_distance(b, seg)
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


def clip_lines(lines, faces) -> None:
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


def overlaps(f: Face, g: Face, max_deg: float = 3 * tol.SAME_FACE_DEG) -> bool:
    """Whether face ``f`` lies over the accepted face ``g`` (a near-copy of it)."""
    if abs(f.plane[:3] @ g.plane[:3]) < np.cos(np.radians(max_deg)):
        return False
    c = f.polygon.mean(axis=0)
    if abs(c @ g.plane[:3] + g.plane[3]) > tol.SAME_FACE_OFFSET:
        return False
    _, inside = boundary_distance(g, c[None])
    return bool(inside[0])


def orient_face(face: Face, contains, voxel: float, centroid: np.ndarray) -> None:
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


def face_triangles(face: Face) -> np.ndarray:
    """The face's polygon triangulated, (t, 3, 3) (world, m), each counterclockwise seen
    from outside; a corner repeated in a row is taken once, and triangles of zero area
    (collinear corners) carry no surface and are left out."""
    n = face.plane[:3]
    e1, e2 = _basis(n)
    p = face.polygon
    # a corner repeated in a row (snapped corners that coincide) stalls the ear clipping,
    # which then returns part of the face: drop the repeats first
    p = p[np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1) > tol.MIN_NORM] if len(p) > 1 else p
    tri = triangulate_polygon(np.c_[p @ e1, p @ e2], strict=False)
    t = p[tri].reshape(-1, 3, 3)
    if len(t):
        cross = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        real = np.linalg.norm(cross, axis=1) > tol.MIN_TRIANGLE_AREA2
        t, cross = t[real], cross[real]
        wrong = cross @ n < 0
        t[wrong] = t[wrong][:, ::-1]
    return t


def boundary_distance(face: Face, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) of points (s, 3) to the face's polygon boundary, and whether inside."""
    import cv2

    e1, e2 = _basis(face.plane[:3])
    p2 = np.c_[face.polygon @ e1, face.polygon @ e2].astype(np.float32)
    q2 = np.c_[pts @ e1, pts @ e2]
    d = np.array([cv2.pointPolygonTest(p2.reshape(-1, 1, 2), (float(x), float(y)), True)
                  for x, y in q2])
    return np.abs(d), d > 0
