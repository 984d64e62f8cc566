"""Triangles, polygons, frames and surface sampling: the geometry every stage shares.

Triangles are ``(n, 3, 3)`` float64 arrays (triangle, corner, xyz) in metres,
counterclockwise seen from outside, so ``cross(b - a, c - a)`` points outward. Polygons
are ``(k, 2)`` rows. Nothing here knows what the triangles stand for.

- :func:`triangle_normals`, :func:`triangle_areas`: per-triangle outward unit normals and
  areas;
- :func:`edge_pairs`: the edges two triangles share and which two (the crease finder
  and the evaluation's mesh edges both read them);
- :func:`sample_surface`: area-weighted uniform points on a triangle set. A triangle is
  picked with probability ``area / total`` and a point inside it from two uniforms
  ``r1, r2`` as ``(1 - sqrt r1) a + sqrt r1 (1 - r2) b + sqrt r1 r2 c`` (uniform over the
  triangle);
- :func:`point_triangle_distance`: exact Euclidean distance of a point to each triangle
  (the plane when the foot falls inside, else the nearest edge);
- :func:`tangent_basis`: two unit tangents completing a unit normal to a right-handed
  frame ``(t1, t2, n)``;
- :func:`triangulate_polygon`: ear clipping of a simple polygon (convex or not, either
  orientation);
- :func:`polygon_signed_area`: the shoelace formula, positive counterclockwise.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "edge_pairs",
    "triangle_normals",
    "triangle_areas",
    "sample_surface",
    "surface_quadrature",
    "point_triangle_distance",
    "points_triangle_distances",
    "closest_point_on_triangles",
    "segment_columns",
    "nearest_segment_distance",
    "tangent_basis",
    "triangulate_polygon",
    "polygon_signed_area",
    "split_long_edges",
]


def triangle_normals(tris: np.ndarray) -> np.ndarray:
    """Outward unit normals of triangles (n, 3, 3): (n, 3)."""
    c = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def split_long_edges(tris: np.ndarray, max_edge: float,
                     max_rounds: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Split triangles into four at their edge midpoints until no edge is longer than
    ``max_edge``.

    Parameters
    ----------
    tris : ndarray, shape (n, 3, 3)
        m; each piece keeps its parent's winding.
    max_edge : float
        m, positive.
    max_rounds : int
        Splits of one triangle at most (4**max_rounds pieces).

    Returns
    -------
    pieces : ndarray, shape (m, 3, 3)
        The triangles short enough from the start, then the pieces, covering the same
        surface.
    parent : ndarray, shape (m,), int
        The index in ``tris`` of each piece's triangle.
    """
    if not max_edge > 0:
        raise ValueError(f"max_edge must be positive (m), got {max_edge}")
    T = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    parent = np.arange(len(T))
    for _ in range(int(max_rounds)):
        long = np.linalg.norm(T - np.roll(T, -1, axis=1), axis=2).max(axis=1) > max_edge
        if not long.any():
            break
        a, b, c = T[long, 0], T[long, 1], T[long, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        kids = np.stack([np.stack(k, axis=1) for k in
                         ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))], axis=1)
        T = np.concatenate([T[~long], kids.reshape(-1, 3, 3)])
        parent = np.concatenate([parent[~long], np.repeat(parent[long], 4)])
    return T, parent


def edge_pairs(tris: np.ndarray) -> tuple:
    """The edges two triangles (n, 3, 3) share, vertices merged to 1e-7 m (vectorised).

    Returns
    -------
    v : ndarray, shape (m, 3)
        The merged vertices (m).
    edges : ndarray, shape (k, 2), int
        Each shared edge's vertex indices into ``v``, sorted by edge; an edge that three
        or more triangles share appears once per neighbouring pair of them.
    a, b : ndarray, shape (k,), int
        The two triangles of each (``a < b``).
    manifold : ndarray, shape (k,), bool
        The edge belongs to exactly these two triangles.
    """
    t = np.asarray(tris, dtype=np.float64)
    v, inv = np.unique(np.round(t.reshape(-1, 3), 7), axis=0, return_inverse=True)
    f = inv.reshape(-1, 3)
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(t)), 3)
    order = np.lexsort((owner, e[:, 1], e[:, 0]))
    es, os_ = e[order], owner[order]
    same = np.all(es[1:] == es[:-1], axis=1)
    # an edge of exactly two triangles differs from the edges before and after its pair
    before = np.r_[True, ~same[:-1]]
    after = np.r_[~same[1:], True]
    return v, es[:-1][same], os_[:-1][same], os_[1:][same], (before & after)[same]


def triangle_areas(tris: np.ndarray) -> np.ndarray:
    """Areas of triangles (n, 3, 3): (n,), m^2."""
    return 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]),
                                axis=1)


def sample_surface(tris: np.ndarray, n: int, rng: np.random.Generator,
                   areas: np.ndarray | None = None, return_index: bool = False):
    """``n`` points uniformly distributed by area over triangles (k, 3, 3).

    Parameters
    ----------
    tris : ndarray, shape (k, 3, 3)
    n : int
        How many points.
    rng : numpy.random.Generator
    areas : ndarray, shape (k,), optional
        The triangles' areas (m^2) when the caller keeps them already.
    return_index : bool
        Also return the triangle each point lies on.

    Returns
    -------
    points : ndarray, shape (n, 3)
        m.
    index : ndarray, shape (n,), int
        Only with ``return_index``.

    Raises
    ------
    ValueError
        When the triangles have no area to sample.
    """
    a = triangle_areas(tris) if areas is None else np.asarray(areas, dtype=np.float64)
    if not a.sum() > 0:
        raise ValueError("cannot sample a surface of zero area")
    k = rng.choice(len(tris), size=n, p=a / a.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], 1)
    pts = np.einsum("nk,nkd->nd", w, tris[k])
    return (pts, k) if return_index else pts


#: The R2 sequence's steps (the plastic number's inverse powers): a low-discrepancy set
#: of points in the unit square, each prefix spread evenly.
_R2 = (0.7548776662466927, 0.5698402909980532)


def surface_quadrature(tris: np.ndarray, density: float) -> tuple[np.ndarray, np.ndarray]:
    """Points and weights that integrate over triangles (k, 3, 3), each triangle on its
    own: ``ceil(area x density)`` points (at least one) at the first terms of the R2
    sequence folded into it, each weighted by the triangle's area over its count.

    A triangle's points depend on nothing but its corners, so two meshes that share most
    triangles share most points: a difference between their integrals (a Chamfer before
    and after a local change, say) has none of the noise that drawing every point afresh
    gives it.

    Parameters
    ----------
    tris : ndarray, shape (k, 3, 3)
        m.
    density : float
        Points per m^2, > 0.

    Returns
    -------
    points : ndarray, shape (s, 3)
        m.
    weights : ndarray, shape (s,)
        m^2; they sum to the triangles' area.
    """
    T = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a positive number of points per m^2, got "
                         f"{density}")
    a = triangle_areas(T)
    count = np.maximum(np.ceil(a * density), 1).astype(np.int64)
    owner = np.repeat(np.arange(len(T)), count)
    j = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)
    u = (0.5 + j * _R2[0]) % 1.0
    v = (0.5 + j * _R2[1]) % 1.0
    fold = u + v > 1
    u[fold], v[fold] = 1 - u[fold], 1 - v[fold]
    t = T[owner]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return pts, (a / count)[owner]


def _nearest_on_each(p: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For points (k, 3), the nearest point (k, n, 3) of each triangle of (n, 3, 3) and
    its distance (k, n): the foot on the plane when it falls inside the triangle, else the
    nearest point of its edges (a triangle of no area has only its edges)."""
    p = p[:, None, :]
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    nrm = np.cross(b - a, c - a)
    nn = np.linalg.norm(nrm, axis=1)
    nhat = nrm / np.where(nn > 0, nn, 1.0)[:, None]
    d_plane = np.einsum("kij,ij->ki", p - a, nhat)
    where = p - d_plane[..., None] * nhat  # the projection onto each plane
    inside = np.broadcast_to(nn > 0, d_plane.shape).copy()
    for x, y in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("kij,ij->ki", np.cross(y - x, where - x), nhat) >= 0
    best = np.where(inside, np.abs(d_plane), np.inf)
    for x, y in ((a, b), (b, c), (c, a)):
        e = y - x
        t = np.clip(np.einsum("kij,ij->ki", p - x, e)
                    / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0, 1)
        on_edge = x + t[..., None] * e
        d = np.linalg.norm(p - on_edge, axis=-1)
        closer = d < best
        best = np.where(closer, d, best)
        where[closer] = on_edge[closer]
    return where, best


def point_triangle_distance(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Euclidean distance from one point (3,) to each triangle of (n, 3, 3): (n,), m."""
    return _nearest_on_each(np.asarray(p, dtype=np.float64).reshape(1, 3),
                            np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3))[1][0]


def points_triangle_distances(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point of (k, 3) to each triangle of (n, 3, 3):
    (k, n), m (:func:`point_triangle_distance` for k points at once)."""
    return _nearest_on_each(np.asarray(points, dtype=np.float64).reshape(-1, 3),
                            np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3))[1]


def closest_point_on_triangles(p: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, int]:
    """The point of a triangle soup nearest to one point.

    Parameters
    ----------
    p : ndarray, shape (3,)
        The query point (m).
    tris : ndarray, shape (n, 3, 3)
        Triangles (m), n >= 1.

    Returns
    -------
    point : ndarray, shape (3,)
        The nearest point on any triangle (m).
    index : int
        The triangle it lies on (the first of those at the least distance).
    """
    p = np.asarray(p, dtype=np.float64).reshape(3)
    tris = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    if len(tris) == 0:
        raise ValueError("closest_point_on_triangles needs at least one triangle, got none")
    where, dist = _nearest_on_each(p[None], tris)
    k = int(np.argmin(dist[0]))
    return where[0, k], k


def segment_columns(segs: np.ndarray) -> tuple:
    """Segments as the columns :func:`nearest_segment_distance` reads.

    Parameters
    ----------
    segs : ndarray, shape (k, 2, 3)
        Each segment's two ends (m, any one frame).

    Returns
    -------
    tuple of 7 ndarrays, shape (k,)
        The starts' x, y, z, the directions' (end minus start) x, y, z and the squared
        lengths (at least 1e-300, so that a point segment divides safely).
    """
    segs = np.asarray(segs, dtype=np.float64).reshape(-1, 2, 3)
    a, d = segs[:, 0], segs[:, 1] - segs[:, 0]
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    return (*(np.ascontiguousarray(a[:, k]) for k in range(3)),
            *(np.ascontiguousarray(d[:, k]) for k in range(3)), dd)


def nearest_segment_distance(p: np.ndarray, cols: tuple) -> np.ndarray:
    """Distance of each point to the nearest of some segments.

    Parameters
    ----------
    p : ndarray, shape (n, 3)
        Points (m), in the segments' frame.
    cols : tuple
        The segments as :func:`segment_columns` gives them.

    Returns
    -------
    ndarray, shape (n,)
        Distances (m); ``inf`` for every point when there is no segment.
    """
    ax, ay, az, dx, dy, dz, dd = cols
    if len(ax) == 0:
        return np.full(len(p), np.inf)
    rx, ry, rz = (p[:, k, None] - c for k, c in enumerate((ax, ay, az)))  # (n, k) each
    # np.minimum/maximum: np.clip's dispatch costs more than the work on few rows
    t = np.minimum(np.maximum((rx * dx + ry * dy + rz * dz) / dd, 0.0), 1.0)
    ex, ey, ez = rx - t * dx, ry - t * dy, rz - t * dz
    return np.sqrt((ex * ex + ey * ey + ez * ez).min(axis=1))


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents ``t1, t2`` (3,) with ``(t1, t2, n)`` right-handed, for a unit
    ``n`` (3,). ``t1 = n x a / |n x a|`` with ``a`` the x axis, or the y axis when ``n``
    is within about 25 degrees of x; ``t2 = n x t1``."""
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def polygon_signed_area(v: np.ndarray) -> float:
    """Signed area of a polygon (k, 2): positive when counterclockwise (shoelace)."""
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _ear(v, idx, k) -> tuple | None:
    """The ear at position ``k`` of the remaining corners ``idx``, or None."""
    m = len(idx)
    i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % m]
    a, b, c = v[i0], v[i1], v[i2]
    if _cross(a, b, c) <= 1e-12:
        return None  # reflex or flat corner: not an ear
    for j in idx:
        if j in (i0, i1, i2):
            continue
        p = v[j]
        if _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0:
            return None
    return i0, i1, i2


def triangulate_polygon(poly: np.ndarray, strict: bool = True) -> np.ndarray:
    """Ear-clipping triangulation of a simple polygon.

    The corners are scaled to a unit box first, so the test for a flat corner
    (``cross <= 1e-12``) does not depend on the units.

    Parameters
    ----------
    poly : ndarray, shape (k, 2)
        Corners in order, counterclockwise or clockwise.
    strict : bool
        Raise when no complete triangulation exists (a self-intersecting or degenerate
        outline); otherwise return the triangles found until then.

    Returns
    -------
    ndarray, shape (k - 2, 3), int
        Corner indices of counterclockwise triangles (fewer when not ``strict`` and the
        polygon is degenerate).

    Raises
    ------
    ValueError
        With ``strict``, when the polygon could not be triangulated.
    """
    v = np.asarray(poly, dtype=np.float64)
    k = len(v)
    if k < 3:
        if strict:
            raise ValueError(f"a polygon needs at least 3 corners, got {k}")
        return np.zeros((0, 3), int)
    v = (v - v.min(0)) / max(float(np.max(np.ptp(v, axis=0))), 1e-300)
    idx = list(range(k)) if polygon_signed_area(v) > 0 else list(range(k))[::-1]
    out = []
    guard = 0
    while len(idx) > 3 and guard < 10 * k * k:
        guard += 1
        for m in range(len(idx)):
            ear = _ear(v, idx, m)
            if ear is not None:
                out.append(ear)
                idx.pop(m)
                break
        else:
            break  # no ear: a degenerate polygon
    if len(idx) == 3:
        out.append(tuple(idx))
    if strict and len(out) != k - 2:
        raise ValueError("polygon could not be triangulated (is it simple?)")
    return np.array(out, dtype=int).reshape(-1, 3)
