"""Rays and segments against triangles: one implementation for every stage.

Per triangle with corner ``a``, edges ``e1 = b - a``, ``e2 = c - a`` and ``N = e1 x e2``,
the dual edge basis ``U = (e2 x N) / |N|^2``, ``V = (N x e1) / |N|^2`` satisfies
``U.e1 = V.e2 = 1`` and ``U.e2 = V.e1 = 0``, so a point ``p`` of the triangle's plane has
barycentric coordinates ``(U.(p - a), V.(p - a))``. A ray ``o + t d`` meets the plane at
``t = -N.(o - a) / N.d``; it hits the triangle when ``t > 0`` and both coordinates and
their sum lie in ``[0, 1]`` (to ``1e-12`` for a ray's first hit, so that a ray through a
shared edge hits one of the two triangles; exactly for a segment's crossings). The
three projections of every ray on every triangle are two matrix products
(:class:`TrianglePlanes`), so hundreds of rays cost little more than one. A ray
parallel to a plane (``|N.d| <= 1e-14``) misses it; a degenerate triangle (no area) is
never hit.

Used for the planners' surface coordinates (the first hit of a ray,
:meth:`TrianglePlanes.first_hits`), for carving a probe's free path through the patch
model and for the hull's hole filling (whether segments cross triangles,
:meth:`TrianglePlanes.crossings`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TrianglePlanes", "EDGE_EPS", "PARALLEL_EPS", "open3d_scene"]

#: Barycentric slack of a hit (a ray through a shared edge hits one of the two).
EDGE_EPS = 1e-12
#: ``|N.d|`` at or below which a ray counts as parallel to a triangle's plane.
PARALLEL_EPS = 1e-14


class TrianglePlanes:
    """The planes and dual edge bases of triangles, stacked for casting.

    Parameters
    ----------
    triangles : ndarray, shape (n, 3, 3)
        Corners, m.

    Attributes
    ----------
    Q : ndarray, shape (3n, 3)
        ``N``, ``U`` and ``V`` of every triangle, stacked.
    q0 : ndarray, shape (3n, 1)
        ``N.a``, ``U.a`` and ``V.a``.
    """

    def __init__(self, triangles: np.ndarray):
        t = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
        self.n = len(t)
        a, e1, e2 = t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        N = np.cross(e1, e2)
        nn = (N * N).sum(axis=1)
        inv = np.divide(1.0, nn, out=np.zeros_like(nn), where=nn > 0)[:, None]
        U, V = np.cross(e2, N) * inv, np.cross(N, e1) * inv  # zero for a degenerate one
        self.Q = np.concatenate([N, U, V])
        self.q0 = np.concatenate([(x * a).sum(axis=1) for x in (N, U, V)])[:, None]

    def _project(self, origins: np.ndarray, directions: np.ndarray, eps: float = EDGE_EPS):
        """Ray parameter ``t`` (n, k) and whether each ray hits each triangle (n, k),
        with barycentric slack ``eps``."""
        nt = self.n
        qo = self.Q @ origins.T - self.q0  # (3n, k): N.(o-a), U.(o-a), V.(o-a)
        qd = self.Q @ directions.T  # (3n, k): N.d, U.d, V.d
        # a plane parallel to the ray never hits: dividing by 1 there keeps every number
        # finite (no floating-point state to set per call)
        front = np.abs(qd[:nt]) > PARALLEL_EPS
        t = -qo[:nt] / np.where(front, qd[:nt], 1.0)
        bu = qo[nt:2 * nt] + t * qd[nt:2 * nt]
        bv = qo[2 * nt:] + t * qd[2 * nt:]
        inside = (bu >= -eps) & (bv >= -eps) & (bu + bv <= 1 + eps)
        return t, front & inside

    def first_hits(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit of each ray.

        Parameters
        ----------
        rays : ndarray, shape (k, 6)
            Origin and direction (not necessarily unit) of each ray.

        Returns
        -------
        t : ndarray, shape (k,)
            Ray parameter of the first hit (``inf`` on a miss): the hit is ``o + t d``.
        triangle : ndarray, shape (k,), int64
            Index of the triangle hit, ``-1`` on a miss.
        """
        rays = np.asarray(rays, dtype=np.float64).reshape(-1, 6)
        th = np.full(len(rays), np.inf)
        tri = np.full(len(rays), -1, dtype=np.int64)
        if self.n == 0:
            return th, tri
        chunk = max(1, 2_000_000 // (3 * self.n))
        for c0 in range(0, len(rays), chunk):
            r = rays[c0:c0 + chunk]
            t, hit = self._project(r[:, :3], r[:, 3:])
            t = np.where(hit & (t > 0), t, np.inf)
            k = t.argmin(axis=0)
            tk = t[k, np.arange(len(r))]
            th[c0:c0 + chunk] = tk
            tri[c0:c0 + chunk] = np.where(np.isfinite(tk), k, -1)
        return th, tri

    def crossings(self, starts: np.ndarray, ends: np.ndarray, s_min: float = 0.0,
                  s_max: float = 1.0, closed: bool = True,
                  eps: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Where segments ``starts -> ends`` cross the triangles.

        Parameters
        ----------
        starts, ends : ndarray, shape (k, 3) or (3,)
            Segment ends, m; a single start is shared by every end.
        s_min, s_max : float
            The part of each segment that counts, as fractions of its length: a crossing
            at ``s`` counts when ``s_min <= s <= s_max`` (``closed``), or when
            ``s_min < s < s_max``.
        eps : float
            Barycentric slack. The default 0 counts a crossing only inside a triangle or
            on its edges as computed, so that a segment through a shared edge may pass
            between its two triangles (carving and hole filling were tuned so).

        Returns
        -------
        crosses : ndarray, shape (k, n), bool
        s : ndarray, shape (k, n)
            Fraction of the segment where it meets each triangle's plane.
        """
        ends = np.asarray(ends, dtype=np.float64).reshape(-1, 3)
        starts = np.broadcast_to(np.asarray(starts, dtype=np.float64).reshape(-1, 3),
                                 ends.shape)
        if self.n == 0:
            return np.zeros((len(ends), 0), bool), np.zeros((len(ends), 0))
        t, hit = self._project(starts, ends - starts, eps)
        within = (t >= s_min) & (t <= s_max) if closed else (t > s_min) & (t < s_max)
        return (hit & within).T, t.T


def open3d_scene(triangles):
    """An open3d raycasting scene (``o3d.t.geometry.RaycastingScene``) of triangles
    (n, 3, 3) (m, float32 inside), for distances and ray casts against many points at
    once; None when there are none."""
    if triangles is None or not len(triangles):
        return None
    import open3d as o3d

    v = np.asarray(triangles, dtype=np.float32).reshape(-1, 3)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v),
                        o3d.core.Tensor(np.arange(len(v), dtype=np.uint32).reshape(-1, 3)))
    return scene
