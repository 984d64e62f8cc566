"""Triangle meshes of test objects and their creases.

Objects are built in metres, in their own frame with the centroid of the footprint at the
origin and the base at ``z = 0``:

- :func:`prism_mesh`: a planar contour of ``modeling.planar.contours`` scaled by ``size`` and
  extruded to ``height`` (caps triangulated by ear clipping, so concave outlines such as
  the L-shape work);
- :func:`box_mesh`: an axis-aligned box;
- :func:`sphere_mesh`: an icosphere (trimesh), centred at ``(0, 0, 0)``.

:func:`subdivide` splits every triangle into four and :func:`crease_edges` finds the
edges where two faces meet at an angle. Sampling, normals and areas are the floor's
(:mod:`graspsense.modeling.base.geometry`), and so are the reconstruction metrics
(:mod:`graspsense.modeling.base.metrics`).

Triangles are ``(n, 3, 3)`` float64 arrays (triangle, corner, xyz), counterclockwise
seen from outside, so ``cross(b - a, c - a)`` points outward.
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import edge_pairs, triangle_normals, triangulate_polygon

__all__ = [
    "crease_edges",
    "prism_mesh",
    "box_mesh",
    "sphere_mesh",
    "subdivide",
]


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


def crease_edges(tris: np.ndarray, min_deg: float = 30.0, kind: str = "any") -> np.ndarray:
    """Edges (k, 2, 3) shared by two triangles whose normals differ by more than
    ``min_deg`` degrees (vertices merged to 1e-7 m;
    :func:`graspsense.modeling.base.geometry.edge_pairs`): all of them
    (``kind="any"``), or only the ``convex`` ones (a ridge: each triangle lies behind the
    other's plane) or the ``concave`` ones (a valley)."""
    if kind not in ("any", "convex", "concave"):
        raise ValueError(f"kind must be any, convex or concave, got '{kind}'")
    t = np.asarray(tris, dtype=np.float64)
    n = triangle_normals(t)
    v, edges, a, b, _ = edge_pairs(t)
    sharp = np.einsum("ij,ij->i", n[a], n[b]) < np.cos(np.radians(min_deg))
    if kind != "any":
        # b's centroid behind a's plane (through the shared edge): a ridge
        ridge = np.einsum("ij,ij->i", t[b].mean(axis=1) - v[edges[:, 0]], n[a]) < 0
        sharp &= ridge if kind == "convex" else ~ridge
    return v[edges[sharp]]
