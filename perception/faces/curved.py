"""Curved surfaces from envelope fits: strips of triangles between consecutive contour
generators, and a cap on the generators' coplanar free ends (the package doc, **Curved
surfaces** and **Caps**)."""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.geometry import tangent_basis as _basis
from graspsense.perception.faces.bounds import convex_hull, simplify
from graspsense.perception.faces.planes import Face, fit_plane

__all__ = ["strips", "sagitta", "cap_face"]


def _full_generators(line) -> np.ndarray:
    """Each view's generator (k, 2, 3) over the envelope's whole extent along its axis:
    a view sees only pieces of its contour, but on the locally cylindrical patch the
    envelope models, the generator runs the whole way."""
    a = line.direction
    g = line.generators
    t = g @ a  # (k, 2)
    foot = g[:, 0] - t[:, :1] * a
    return np.stack([foot + t.min() * a, foot + t.max() * a], axis=1)


def strips(line, support_plane) -> tuple[np.ndarray, np.ndarray]:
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


def sagitta(line) -> float:
    """Largest gap (m) between a strip's chord and the envelope circle."""
    if line.centre is None or len(line.generators) < 2:
        return 0.0
    a = line.direction
    g = line.generators[:, 0] - line.centre
    g = g - (g @ a)[:, None] * a
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    ang = np.arccos(np.clip(np.einsum("kd,kd->k", g[:-1], g[1:]), -1.0, 1.0))
    return float(line.radius * (1 - np.cos(np.max(ang) / 2)))


def cap_face(lines, support_plane) -> tuple[Face, float] | None:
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
    fit = fit_plane(pts)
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
    h2 = simplify(convex_hull(np.c_[q @ e1, q @ e2]))
    if len(h2) < 3:
        return None
    o = -plane[3] * n
    poly = o + h2[:, :1] * e1 + h2[:, 1:] * e2
    c = poly.mean(axis=0)
    if np.cross(poly - c, np.roll(poly, -1, axis=0) - c).sum(axis=0) @ n < 0:
        poly = poly[::-1].copy()
    spread = float(np.std(pts @ n))
    return Face(plane, poly, [], rms), tol.MIN_PRISM + 2 * rms + spread


