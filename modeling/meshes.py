"""Triangle meshes of test objects, surface sampling, and reconstruction metrics.

Objects are built in metres, in their own frame with the centroid of the footprint at the
origin and the base at ``z = 0``:

- :func:`prism_mesh`: a planar contour of ``modeling.planar.contours`` scaled by ``size`` and
  extruded to ``height`` (caps triangulated by ear clipping, so concave outlines such as
  the L-shape work);
- :func:`box_mesh`: an axis-aligned box;
- :func:`sphere_mesh`: an icosphere (trimesh), centred at ``(0, 0, 0)``.

:func:`subdivide` splits every triangle into four, :func:`sample_surface` draws
area-weighted points, and :func:`chamfer` / :func:`fscore` measure a reconstruction
against the truth as others report it (DESIGN.md section 11).

Triangles are ``(n, 3, 3)`` float64 arrays (triangle, corner, xyz), counterclockwise
seen from outside, so ``cross(b - a, c - a)`` points outward.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "crease_edges",
    "triangulate_polygon",
    "prism_mesh",
    "box_mesh",
    "sphere_mesh",
    "subdivide",
    "triangle_normals",
    "triangle_areas",
    "sample_surface",
    "chamfer",
    "fscore",
    "write_obj",
]


def triangulate_polygon(v: np.ndarray) -> np.ndarray:
    """Ear-clipping triangulation of a simple counterclockwise polygon.

    Parameters
    ----------
    v : ndarray, shape (n, 2)

    Returns
    -------
    ndarray, shape (n - 2, 3), int
        Vertex indices of counterclockwise triangles.
    """
    v = np.asarray(v, dtype=np.float64)
    v = (v - v.min(0)) / max(float(np.max(np.ptp(v, axis=0))), 1e-300)  # scale-free tests
    idx = list(range(len(v)))
    tris = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    guard = 0
    while len(idx) > 3 and guard < 10 * len(v) ** 2:
        guard += 1
        m = len(idx)
        for k in range(m):
            i0, i1, i2 = idx[(k - 1) % m], idx[k], idx[(k + 1) % m]
            a, b, c = v[i0], v[i1], v[i2]
            if cross(a, b, c) <= 1e-12:
                continue  # reflex or flat corner: not an ear
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = v[j]
                if cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append((i0, i1, i2))
                idx.pop(k)
                break
    if len(idx) == 3:
        tris.append(tuple(idx))
    if len(tris) != len(v) - 2:
        raise ValueError("polygon could not be triangulated (is it simple?)")
    return np.array(tris, dtype=int)


def prism_mesh(contour, size: float = 0.05, height: float = 0.1) -> np.ndarray:
    """Extrude a planar polygon contour into a closed prism mesh.

    Parameters
    ----------
    contour : PolygonContour
        Its vertices are scaled by ``size`` (metres per contour unit) and centred on the
        contour's centroid.
    size : float
        Metres per contour unit (the square of side 2 becomes ``2 * size`` wide).
    height : float
        Extrusion height in metres.

    Returns
    -------
    ndarray, shape (n, 3, 3)
    """
    if not (size > 0 and height > 0):
        raise ValueError(f"size and height must be positive, got {size}, {height}")
    if not hasattr(contour, "vertices"):
        raise ValueError("prism_mesh needs a polygon contour (use a fine polygon for curves)")
    v = (contour.vertices - contour.centroid) * size
    n = len(v)
    tris = []
    for i in range(n):
        a, b = v[i], v[(i + 1) % n]
        a0, b0 = np.r_[a, 0.0], np.r_[b, 0.0]
        a1, b1 = np.r_[a, height], np.r_[b, height]
        tris += [[a0, b0, b1], [a0, b1, a1]]  # outward for a CCW outline
    for i0, i1, i2 in triangulate_polygon(v):
        tris.append([np.r_[v[i0], height], np.r_[v[i1], height], np.r_[v[i2], height]])
        tris.append([np.r_[v[i0], 0.0], np.r_[v[i2], 0.0], np.r_[v[i1], 0.0]])
    return np.array(tris, dtype=np.float64)


def box_mesh(dims=(0.1, 0.1, 0.1)) -> np.ndarray:
    """An axis-aligned box ``dims`` (m), footprint centred at the origin, base at z = 0."""
    dx, dy, dz = (float(d) for d in dims)
    if min(dx, dy, dz) <= 0:
        raise ValueError(f"box dimensions must be positive, got {dims}")
    from graspsense.modeling.planar.contours import PolygonContour

    sq = PolygonContour([[dx / 2, -dy / 2], [dx / 2, dy / 2], [-dx / 2, dy / 2],
                         [-dx / 2, -dy / 2]])
    return prism_mesh(sq, 1.0, dz)


def sphere_mesh(radius: float = 0.05, subdivisions: int = 4) -> np.ndarray:
    """An icosphere of ``radius`` (m) centred at the origin (trimesh's construction)."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(m.vertices)[np.asarray(m.faces)].astype(np.float64)


def subdivide(tris: np.ndarray, levels: int = 1) -> np.ndarray:
    """Split every triangle into 4 at its edge midpoints, ``levels`` times: (n 4^k, 3, 3)."""
    t = np.asarray(tris, dtype=np.float64)
    for _ in range(int(levels)):
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        t = np.concatenate([np.stack(x, 1) for x in
                            ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return t


def triangle_normals(tris: np.ndarray) -> np.ndarray:
    """Outward unit normals (n, 3)."""
    c = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def triangle_areas(tris: np.ndarray) -> np.ndarray:
    """Areas (n,) in m^2."""
    return 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]),
                                axis=1)


def sample_surface(tris: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniformly distributed over the surface by area, (n, 3)."""
    a = triangle_areas(tris)
    if a.sum() <= 0:
        raise ValueError("cannot sample a surface of zero area")
    k = rng.choice(len(tris), size=n, p=a / a.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], 1)
    return np.einsum("nk,nkd->nd", w, tris[k])


def chamfer(pred: np.ndarray, truth: np.ndarray) -> float:
    """Chamfer distance (m): mean nearest-neighbour distance each way, summed.

    Parameters
    ----------
    pred, truth : ndarray, shape (n, 3) and (m, 3)
        Points sampled from the two surfaces.
    """
    from scipy.spatial import cKDTree

    d1, _ = cKDTree(truth).query(pred)
    d2, _ = cKDTree(pred).query(truth)
    return float(d1.mean() + d2.mean())


def fscore(pred: np.ndarray, truth: np.ndarray, tau: float) -> float:
    """F-score at threshold ``tau`` (m): harmonic mean of precision and recall."""
    from scipy.spatial import cKDTree

    d1, _ = cKDTree(truth).query(pred)
    d2, _ = cKDTree(pred).query(truth)
    p, r = float(np.mean(d1 < tau)), float(np.mean(d2 < tau))
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def write_obj(path, tris: np.ndarray) -> None:
    """Write triangles as a Wavefront OBJ (shared vertices not merged), atomically."""
    import os
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    v = tris.reshape(-1, 3)
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in v]
    lines += [f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}" for i in range(len(tris))]
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


def crease_edges(tris: np.ndarray, min_deg: float = 30.0) -> np.ndarray:
    """Edges (k, 2, 3) shared by two triangles whose normals differ by more than
    ``min_deg`` degrees (vertices merged to 1e-7 m)."""
    t = np.asarray(tris, dtype=np.float64)
    n = triangle_normals(t)
    v, inv = np.unique(np.round(t.reshape(-1, 3), 7), axis=0, return_inverse=True)
    f = inv.reshape(-1, 3)
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(t)), 3)
    key, first, counts = np.unique(e, axis=0, return_index=True, return_counts=True)
    order = np.lexsort((owner, e[:, 1], e[:, 0]))
    es, os_ = e[order], owner[order]
    same = np.all(es[1:] == es[:-1], axis=1)
    a, b = os_[:-1][same], os_[1:][same]
    sharp = np.einsum("ij,ij->i", n[a], n[b]) < np.cos(np.radians(min_deg))
    pairs = es[:-1][same][sharp]
    return v[pairs]
