"""Objects made of convex parts: the parts, and the outer surface of their union.

pybullet_data's ``random_urdfs`` objects are unions of convex primitives stored as one
triangle soup, each primitive a closed shell of its own, overlapping the others. Taken as
they are, a tenth to a third of their surface lies inside another part: it is no surface
anyone can see or touch, yet a Chamfer distance samples it as truth, and its volume counts
twice in the mass.

- :func:`convex_parts` splits a soup into its shells (triangles connected across edges
  that two triangles share, so that shells meeting at a corner or an edge stay apart)
  and says whether every one is closed and convex (then each is exactly a collision
  hull);
- :func:`union_surface` keeps of every part's triangles what lies outside every other
  part: each triangle is clipped against the other parts' planes, and the pieces outside
  (convex polygons) are fanned into triangles. Faces where two parts touch, coplanar and
  facing each other, are inside both and go; where two parts are flush (coplanar faces
  facing the same way, overlapping), the first part keeps the face.

Triangles are ``(n, 3, 3)`` float64 (m), counterclockwise seen from outside.
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import triangle_normals

__all__ = ["convex_parts", "union_surface", "ON_PLANE"]

#: a polygon within this many tolerances of a plane lies on it
ON_PLANE = 10.0


def _corner_ids(tris: np.ndarray, tol: float) -> np.ndarray:
    """One id per distinct corner (corners merged to ``tol`` m), per triangle (n, 3)."""
    keys = np.round(tris.reshape(-1, 3) / tol).astype(np.int64)
    _, vid = np.unique(keys, axis=0, return_inverse=True)
    return vid.reshape(-1, 3)


def _components(tris: np.ndarray, tol: float) -> np.ndarray:
    """A shell label per triangle (n,): triangles are connected across an edge that
    exactly two triangles share (corners merged to ``tol`` m).

    A closed shell is a 2-manifold, so each of its edges has two triangles; where two
    shells touch at a corner or along an edge, that corner joins them in no edge, and the
    edge has four triangles: they stay apart. (Connected by shared corners, two convex
    shells meeting at one corner made one shell that is not convex.)
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    vid = _corner_ids(tris, tol)
    n = len(vid)
    _, edge, count = np.unique(_edges(vid), axis=0, return_inverse=True,
                               return_counts=True)
    edge = edge.reshape(-1)
    owner = np.repeat(np.arange(n), 3)
    two = count[edge] == 2
    order = np.argsort(edge[two], kind="stable")  # an edge's two triangles side by side
    pairs = owner[two][order].reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _edges(vid: np.ndarray) -> np.ndarray:
    """The edges (3n, 2) of triangles given by corner ids (n, 3), each as its two ids in
    order; triangle k's at rows 3k to 3k + 2."""
    return np.sort(np.stack([vid[:, [0, 1]], vid[:, [1, 2]], vid[:, [2, 0]]], axis=1),
                   axis=2).reshape(-1, 2)


def _closed(tris: np.ndarray, tol: float) -> bool:
    """Every edge shared by exactly two triangles (corners merged to ``tol`` m)."""
    _, counts = np.unique(_edges(_corner_ids(tris, tol)), axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def convex_parts(tris, tol: float = 1e-7) -> tuple[list, bool]:
    """The connected shells of a triangle soup, and whether each is closed and convex.

    Parameters
    ----------
    tris : ndarray, shape (n, 3, 3)
        Wound counterclockwise seen from outside (m).
    tol : float
        Corners closer than this (m) are one; a corner counts as behind a face plane
        within ``tol`` times 10 of the part's size.

    Returns
    -------
    parts : list of ndarray, each (k_i, 3, 3)
        The shells, in the order of their first triangle.
    convex : bool
        Every shell is closed and every one of its corners lies on or behind every one of
        its face planes.
    """
    t = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    label = _components(t, tol)
    order = np.unique(label, return_index=True)[1]
    parts = [t[label == label[i]] for i in sorted(order)]
    convex = True
    for p in parts:
        v = p.reshape(-1, 3)
        size = float(np.max(np.ptp(v, axis=0)))
        n = triangle_normals(p)
        ahead = np.einsum("fj,fvj->fv", n, v[None, :, :] - p[:, None, 0, :])
        if np.any(ahead > 10 * tol * max(size, 1.0)) or not _closed(p, tol):
            convex = False
            break
    return parts, convex


def _split(poly: np.ndarray, n: np.ndarray, d: float, tol: float):
    """A convex polygon (k, 3) split by the plane ``n . x + d = 0``: the part behind it
    (``<= tol``: inside) and the part ahead; each (j, 3), or None when empty."""
    s = poly @ n + d
    inside, outside = [], []
    k = len(poly)
    for i in range(k):
        a, b = poly[i], poly[(i + 1) % k]
        sa, sb = s[i], s[(i + 1) % k]
        (inside if sa <= tol else outside).append(a)
        if (sa <= tol) != (sb <= tol):
            x = a + (b - a) * ((tol - sa) / (sb - sa))
            inside.append(x)
            outside.append(x)
    return (np.array(inside) if len(inside) >= 3 else None,
            np.array(outside) if len(outside) >= 3 else None)


def _thin(poly: np.ndarray | None, tol: float) -> bool:
    """No polygon (k, 3), or one no wider than 10 ``tol`` (m) across its longest edge: a
    sliver a cut on a plane leaves."""
    if poly is None:
        return True
    c = np.cross(poly[1:-1] - poly[0], poly[2:] - poly[0])
    area = float(np.linalg.norm(c.sum(axis=0))) / 2
    edge = float(np.max(np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1)))
    return 2 * area <= 10 * tol * edge


def _outside(poly: np.ndarray, normal: np.ndarray, planes: np.ndarray, tol: float,
             flush_inside: bool) -> list:
    """The parts of a convex polygon (k, 3) outside a convex solid given by its planes
    (m, 4) (``n . x + d <= 0`` inside), as convex polygons. A polygon lying on a face of
    the solid counts as inside it when it faces that face (two parts touching there),
    and when it faces the same way only if ``flush_inside`` (two parts flush there: one
    of them keeps the face)."""
    out, rest = [], poly
    for pl in planes:
        nb, d = pl[:3], pl[3]
        s = rest @ nb + d
        # on the plane: within ON_PLANE tolerances (a face stored as several facets a few
        # micrometres apart is still one face)
        on = bool(np.all(np.abs(s) <= ON_PLANE * tol))
        facing = normal @ nb
        t = ON_PLANE * tol if on and (facing < -0.99 or (flush_inside and facing > 0.99)) \
            else -tol
        inside, ahead = _split(rest, nb, d, t)
        if not _thin(ahead, tol):
            out.append(ahead)
        if _thin(inside, tol):
            return out
        rest = inside
    return out  # what is left, ``rest``, lies inside the solid


def _planes(part: np.ndarray, tol: float) -> np.ndarray:
    """The distinct face planes (m, 4) of a convex part (k, 3, 3): ``n . x + d <= 0``
    inside, unit ``n`` (qhull's, its triangulated facets merged)."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(part.reshape(-1, 3)).equations
    key = np.round(np.c_[eq[:, :3] / 1e-6, eq[:, 3] / max(tol, 1e-12)]).astype(np.int64)
    return eq[np.sort(np.unique(key, axis=0, return_index=True)[1])]


def union_surface(parts, tol: float | None = None) -> np.ndarray:
    """The outer surface of a union of closed convex parts (module doc).

    Parameters
    ----------
    parts : list of ndarray, each (k_i, 3, 3)
        Closed convex shells, wound counterclockwise seen from outside (m).
    tol : float, optional
        Distances (m) below this count as on a plane; default 1e-4 of the union's size
        (files store parts that touch a micrometre apart).

    Returns
    -------
    ndarray, shape (n, 3, 3)
        Every part's triangles less what lies inside another part, wound as they came.
    """
    parts = [np.asarray(p, dtype=np.float64).reshape(-1, 3, 3) for p in parts]
    if tol is None:
        v = np.concatenate([p.reshape(-1, 3) for p in parts])
        tol = 1e-4 * float(np.max(np.ptp(v, axis=0)))
    planes = [_planes(p, tol) for p in parts]
    boxes = [(p.reshape(-1, 3).min(0) - tol, p.reshape(-1, 3).max(0) + tol) for p in parts]
    out = []
    for a, tris in enumerate(parts):
        normals = triangle_normals(tris)
        # hit[t, b]: triangle t of part a may reach into part b
        hit = np.zeros((len(tris), len(parts)), dtype=bool)
        for b, pl in enumerate(planes):
            if b == a:
                continue
            lo, hi = boxes[b]
            near = np.all(tris.max(axis=1) >= lo, axis=1) & np.all(tris.min(axis=1) <= hi,
                                                                     axis=1)
            # a triangle wholly ahead of one plane of b (and not lying on it) is clear
            s = np.einsum("tkj,mj->tkm", tris[near], pl[:, :3]) + pl[:, 3]
            clear = np.any(np.all(s >= -tol, axis=1) &
                           ~np.all(np.abs(s) <= ON_PLANE * tol, axis=1), axis=1)
            hit[np.flatnonzero(near)[~clear], b] = True
        cut = hit.any(axis=1)
        out.append(tris[~cut])
        for i in np.flatnonzero(cut):
            polys = [tris[i]]
            for b in np.flatnonzero(hit[i]):
                polys = [q for poly in polys
                         for q in _outside(poly, normals[i], planes[b], tol,
                                           flush_inside=b < a)]
                if not polys:
                    break
            out.extend(np.stack([np.repeat(poly[:1], len(poly) - 2, axis=0), poly[1:-1],
                                 poly[2:]], axis=1) for poly in polys)
    res = np.concatenate(out) if out else np.zeros((0, 3, 3))
    return res[[not _thin(t, tol) for t in res]]
