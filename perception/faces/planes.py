"""Planar faces from the 3-D lines: plane proposals from pairs of coplanar fixed
lines, judged against the visual hull, taken greedily by supported length, refitted and
merged (the package doc, **Faces**)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base import tolerances as tol

__all__ = ["Face", "SOURCES", "find_faces", "in_plane", "same_face", "fit_plane"]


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
    shared : int
        The most faces any of its lines is a member of (set by
        :func:`graspsense.perception.faces.build_patches`): at most 2 on a polyhedron, where
        a line is the crease between two faces; more where planes were proposed through
        the same lines (a curved surface).
    """

    plane: np.ndarray
    polygon: np.ndarray
    members: list = field(default_factory=list)
    rms: float = 0.0
    seen: bool = True
    edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    shared: int = 0


# -- small geometry -------------------------------------------------------------------

def _probes(L) -> np.ndarray:
    e = L.endpoints
    return np.r_[e, e.mean(axis=0, keepdims=True)]


def in_plane(lines, plane: np.ndarray) -> np.ndarray:
    """Which lines (bool per line) lie in the plane (4,)."""
    if not lines:
        return np.zeros(0, bool)
    P = np.array([_probes(L) for L in lines])  # (m, 3, 3)
    d = np.abs(P @ plane[:3] + plane[3])
    dirs = np.array([L.direction for L in lines])
    return (d.max(axis=1) <= tol.COPLANAR_TOL) & (
        np.abs(dirs @ plane[:3]) <= np.sin(np.radians(tol.IN_PLANE_DEG)))


def fit_plane(points: np.ndarray) -> tuple[np.ndarray, float] | None:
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


def same_face(p: np.ndarray, q: np.ndarray) -> bool:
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
        m = in_plane(fl, plane)
        scored.append((sum(fl[k].length for k in np.flatnonzero(m)), plane))
    scored.sort(key=lambda x: -x[0])
    faces: list = []
    for _, plane in scored:
        if any(same_face(plane, f.plane) for f in faces):
            continue
        for _ in range(2):  # refit on the members, then re-collect them
            m = np.flatnonzero(in_plane(fl, plane))
            if len(m) < 2:
                break
            fit = fit_plane(np.concatenate([fl[k].endpoints for k in m]))
            if fit is None:
                break
            plane, rms = fit
        else:
            if any(same_face(plane, f.plane) for f in faces):
                continue
            m = np.flatnonzero(in_plane(fl, plane))
            if len(m) >= 2:
                faces.append(Face(plane, np.zeros((0, 3)), [fixed[k] for k in m], rms))
    return faces


