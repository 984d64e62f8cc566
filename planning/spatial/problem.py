"""The spatial grasp problem: a surface with ``(u, v)`` coordinates, its force model and
the true grasp geometry (docs/design.md sections 5 to 7, in 3-D).

A contact is a surface coordinate pair ``(u, v)`` of a parameterisation
(:mod:`modeling.spatial.surface_coords`). Where it lies is found by casting the coordinate's ray
onto the object's triangles and keeping the outermost hit (the first from outside):

- spherical ``(azimuth, polar angle)`` about the centre: a ray from far outside along
  the direction, toward the centre;
- prism ``(azimuth, v)``: on the sides (``cap <= v <= 1 - cap``) a horizontal ray from
  outside at the height ``v`` stands for, toward the axis; on the caps a vertical ray
  from below (bottom) or above (top) at the radius ``v`` stands for.

The behaviours descend the truncated 2-D Fourier series of the force model
(:class:`modeling.spatial.force_model.ForceModel3D`, built from the same triangles); the goal
(task covered, grasp sufficient) is judged on the true geometry: the hit point, its
inward normal, the contact model's generators there. Wrenches are made commensurate
before any comparison with a task: moment channels are divided by the object's largest
radius ``rho`` (as the Ferrari-Canny metric does), so the hypercube task asks for unit
force and unit ``moment / rho`` along every axis.

A contact is *accessible* when its ray hits the surface at least ``min_height`` above the
support (the table makes the base and everything just above it unreachable for a
fingertip) and so is the start of its approach (``approach`` out along the normal), at
least ``edge_margin`` from any valley (a concave crease, where a fingertip
of that radius would press on the other face too) and ``ridge_margin`` from any ridge (a
convex one: a fingertip touches a face however near its ridge, so the margin only
absorbs the error of its placing), when contact ranges are given
inside its ``(u, v)`` box, and when a hand reach is set
(:class:`planning.spatial.reach.FingerReach`) where its finger reaches, and when a
surface judge is set (``surface_ok``) where it allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.geometry import nearest_segment_distance, segment_columns
from graspsense.modeling.base.rays import TrianglePlanes
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.surface_coords import make_param, tangent_frame
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import (
    evaluate_grasp,
    is_covered,
    moment_mask,
    sufficiency,
    task_errors,
)

__all__ = ["NoAccessibleSurface", "SpatialProblem", "SurfaceHits", "axis_rotation",
           "pose_moves"]


class NoAccessibleSurface(ValueError):
    """No coordinate a contact may take was found (:meth:`SpatialProblem.sample`)."""

def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` (rad) about coordinate axis 0 (x), 1 (y) or 2 (z)."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.eye(3)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def pose_moves(X: np.ndarray, step_m: float, step_rad: float):
    """The twelve one-DOF moves of a frame X (4, 4): a step of ``step_m`` along and of
    ``step_rad`` about each of its own axes, both ways; yields the moved frames."""
    for dof in range(6):
        for sign in (1.0, -1.0):
            Y = X.copy()
            if dof < 3:
                Y[:3, 3] += sign * step_m * X[:3, dof]
            else:
                Y[:3, :3] = X[:3, :3] @ axis_rotation(dof - 3, sign * step_rad)
            yield Y


@dataclass
class SurfaceHits:
    """Where contacts at ``(u, v)`` lie.

    Attributes
    ----------
    points : ndarray, shape (n, 3)
        Object frame (m); NaN where the ray missed.
    normals : ndarray, shape (n, 3)
        Inward unit normals.
    valid : ndarray, shape (n,), bool
        The ray hit the surface.
    triangle : ndarray, shape (n,), int
        Index of the hit triangle (-1 on a miss).
    """

    points: np.ndarray
    normals: np.ndarray
    valid: np.ndarray
    triangle: np.ndarray


class SpatialProblem:
    """A spatial grasp problem on a triangle surface.

    Parameters
    ----------
    triangles : ndarray, shape (n, 3, 3)
        The object's surface in its frame (m), counterclockwise seen from outside: ground
        truth or a patch model.
    contact : ContactModel3D
    task : Task
        Six-dimensional; its moment magnitudes are read in units of ``moment / rho``.
    param : {"prism", "spherical"}
        Surface coordinates (``prism`` for extrusions along z, the default).
    grid, harmonics : (int, int)
        The force model's ``U x V`` cells and the final ``M x N`` harmonics.
    min_height : float
        Lowest accessible contact height above the base (m): the default is the
        default fingertip's radius (8 mm) and 2 mm of clearance over the table.
    ranges : sequence of ((u0, u1), (v0, v1)) or None
        Per-contact boxes in ``(u, v)`` (u wraps: ``u0 > u1`` spans the seam).
    v_range : (float, float) or None
        Accessible ``v`` for every contact (for instance the sides of a prism, between
        the caps, for a hand that closes from around).
    edge_margin : float
        Least distance (m) of a contact from a concave crease of the surface (a valley
        whose faces meet at more than 30 degrees): a fingertip of radius r on a face
        closer than r to a valley presses on the other face too.
    ridge_margin : float or None
        Least distance (m) from a convex crease (default a quarter of ``edge_margin``):
        a fingertip on a face near its ridge still touches that face alone.
    approach : float
        Distance (m) along the outward normal from a contact to where the fingertip's
        centre starts closing on it; that point must be ``min_height`` above the base
        too (a contact on a face turned down is reached from below).
    ids : ndarray, shape (n,), int, optional
        Stable ids of the triangles (a patch model's), so that :meth:`update_surface`
        can apply a touch's change incrementally; default ``0..n-1``.
    """

    def __init__(self, triangles, contact: ContactModel3D, task: Task, param: str = "prism",
                 grid=(64, 32), harmonics=(8, 8), min_height: float = 0.010, ranges=None,
                 v_range=None, edge_margin: float = 0.0, ids=None,
                 ridge_margin: float | None = None, approach: float = 0.0):
        from graspsense.modeling.base.geometry import triangle_normals
        from graspsense.modeling.spatial.force_model import ForceModel3D

        t = np.asarray(triangles, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (3, 3) or len(t) == 0:
            raise ValueError(f"triangles must have shape (n, 3, 3) with n > 0, got {t.shape}")
        if task.dim != 6:
            raise ValueError(f"a spatial problem needs a 6-D task, got dimension {task.dim}")
        self.triangles = t
        self.outward = triangle_normals(t)
        self.contact = contact
        self.task = task
        self.param = make_param(param, t)
        self.origin = np.asarray(self.param.center, dtype=np.float64)
        self._origin_list = self.origin.tolist()
        v = t.reshape(-1, 3)
        self.base_z = float(v[:, 2].min())
        self.rho = float(np.max(np.linalg.norm(v - self.origin, axis=1)))
        self.min_height = float(min_height)
        self.ranges = None if ranges is None else [tuple(map(tuple, r)) for r in ranges]
        self.v_range = None if v_range is None else (float(v_range[0]), float(v_range[1]))
        self.edge_margin = float(edge_margin)
        self.ridge_margin = self.edge_margin / 4 if ridge_margin is None else float(ridge_margin)
        self.approach = float(approach)
        self._set_creases()
        self._scale = np.where(moment_mask(6), 1.0 / self.rho, 1.0)
        self.harmonics = (int(harmonics[0]), int(harmonics[1]))
        self.ids = np.arange(len(t)) if ids is None else np.asarray(ids, np.int64).reshape(-1)
        if self.ids.shape != (len(t),) or len(np.unique(self.ids)) != len(t):
            raise ValueError(f"ids must be {len(t)} distinct integers, got shape "
                             f"{self.ids.shape}")
        self.force_model = ForceModel3D(self.param, grid, self.harmonics, contact, self.origin)
        self.force_model.build(self.ids, t, self.outward)
        self._set_edges()
        self._hit_cache: dict = {}
        self._gen_cache: dict = {}
        self._ext_cache: dict = {}  # per coordinate pair: its generators' extents ...
        self._ext_task = None  # ... for this task
        #: Optional hand reach ``(j, points, normals) -> bool``: see planning.spatial.reach.
        self.reach = None
        #: Optional ``(point (3,), triangle row) -> bool``: a contact is accessible only
        #: where it says yes (planning.loop.agent keeps a trial's on the known surface).
        self.surface_ok = None

    def update_surface(self, removed=(), added_ids=(), added_triangles=None) -> dict:
        """Apply a change of the surface (a touch's): triangles ``removed`` (ids) leave,
        ``added_triangles`` (k, 3, 3) with ``added_ids`` (k,) join (a repositioned patch
        is removed and added again). The force model is updated from the changed cells
        only (:meth:`modeling.spatial.force_model.ForceModel3D.update`); the coordinates, the
        moment origin and ``rho`` stay those of the first surface, so ``(u, v)`` keeps its
        meaning and a plan can resume where it was.

        Returns
        -------
        dict
            The force model's ``cells`` and ``delta``.
        """
        from graspsense.modeling.base.geometry import triangle_normals

        removed = [int(x) for x in removed]
        added_ids = np.asarray(list(added_ids), dtype=np.int64)
        add = np.zeros((0, 3, 3)) if added_triangles is None else np.asarray(
            added_triangles, dtype=np.float64).reshape(-1, 3, 3)
        if len(add) != len(added_ids):
            raise ValueError(f"{len(added_ids)} added ids for {len(add)} added triangles")
        missing = set(removed) - set(self.ids.tolist())
        if missing:
            raise ValueError(f"no triangles with ids {sorted(missing)} to remove")
        keep = ~np.isin(self.ids, removed)
        if np.isin(added_ids, self.ids[keep]).any():
            raise ValueError("an added id is already in the surface")
        add_out = triangle_normals(add) if len(add) else np.zeros((0, 3))
        t = np.concatenate([self.triangles[keep], add])
        if len(t) == 0:
            raise ValueError("the update would leave no surface")
        self.triangles = t
        self.outward = np.concatenate([self.outward[keep], add_out])
        self.ids = np.concatenate([self.ids[keep], added_ids])
        self._set_creases()
        self._set_edges()
        self.clear_caches()
        return self.force_model.update(removed=removed, added_ids=added_ids,
                                       added_tris=add if len(add) else None,
                                       added_normals=add_out if len(add) else None)

    def clear_caches(self) -> None:
        """Forget the cached surface hits and generators (a benchmark clears them before
        each timed method, so that no method runs on another's ray casts)."""
        self._hit_cache.clear()
        self._gen_cache.clear()
        self._ext_cache.clear()

    def _set_creases(self):
        """The surface's creases, and apart its valleys (concave) and ridges (convex)."""
        from graspsense.modeling.meshes import crease_edges

        self.creases = crease_edges(self.triangles)
        self._valleys = crease_edges(self.triangles, kind="concave")
        self._ridges = crease_edges(self.triangles, kind="convex")

    def _set_edges(self):
        """The triangles' planes for casting (:class:`TrianglePlanes`) and the valleys'
        and ridges' columns for the margins."""
        self._planes = TrianglePlanes(self.triangles)
        self._valley_cols = segment_columns(self._valleys)
        self._ridge_cols = segment_columns(self._ridges)

    # -- geometry -------------------------------------------------------------------------
    @property
    def periods(self) -> tuple[float, float]:
        return self.param.period_u, self.param.period_v

    def wrap(self, uv) -> np.ndarray:
        """Coordinates (n, 2) with ``u`` wrapped into ``[0, P_u)`` and ``v`` clamped to
        ``[0, P_v]`` (v is not periodic on the surface: it runs pole to pole)."""
        uv = np.array(uv, dtype=np.float64).reshape(-1, 2)
        uv[:, 0] = np.mod(uv[:, 0], self.param.period_u)
        uv[:, 1] = np.minimum(np.maximum(uv[:, 1], 0.0), self.param.period_v)
        return uv

    def _rays(self, uv: np.ndarray) -> np.ndarray:
        """Rays (n, 6): origin and unit direction standing for each coordinate pair."""
        u, v = uv[:, 0], uv[:, 1]
        far = 4.0 * self.rho + 1.0
        c = self.origin
        rays = np.empty((len(uv), 6))
        if self.param.name == "spherical":
            sv = np.sin(v)
            rays[:, 3], rays[:, 4], rays[:, 5] = -sv * np.cos(u), -sv * np.sin(u), -np.cos(v)
            rays[:, :3] = c - far * rays[:, 3:]
            return rays
        p = self.param
        cap = p.cap
        cu, su = np.cos(u), np.sin(u)
        h = p.z1 - p.z0
        rays[:, 0] = c[0] + far * cu
        rays[:, 1] = c[1] + far * su
        rays[:, 2] = p.z0 + np.minimum(np.maximum((v - cap) / (1 - 2 * cap), 0.0), 1.0) * h
        rays[:, 3], rays[:, 4], rays[:, 5] = -cu, -su, 0.0
        bottom, top = v < cap, v > 1 - cap
        if bottom.any() or top.any():
            rho = np.where(bottom, v / cap, (1 - v) / cap) * p.rim
            x, y = c[0] + rho * cu, c[1] + rho * su
            for sel, z, dz in ((bottom, p.z0 - far, 1.0), (top, p.z1 + far, -1.0)):
                rays[sel, 0], rays[sel, 1], rays[sel, 2] = x[sel], y[sel], z
                rays[sel, 3], rays[sel, 4], rays[sel, 5] = 0.0, 0.0, dz
        return rays

    def _one_ray(self, u: float, v: float) -> list:
        """:meth:`_rays` of one coordinate pair, in plain floats (6,): a planner's trial
        casts one ray, where numpy's per-call cost outweighed the arithmetic."""
        far = 4.0 * self.rho + 1.0
        cx, cy, cz = self._origin_list
        cu, su = math.cos(u), math.sin(u)
        if self.param.name == "spherical":
            sv = math.sin(v)
            dx, dy, dz = -sv * cu, -sv * su, -math.cos(v)
            return [cx - far * dx, cy - far * dy, cz - far * dz, dx, dy, dz]
        p = self.param
        cap = p.cap
        if v < cap or v > 1 - cap:
            rho = (v / cap if v < cap else (1 - v) / cap) * p.rim
            z, dz = (p.z0 - far, 1.0) if v < cap else (p.z1 + far, -1.0)
            return [cx + rho * cu, cy + rho * su, z, 0.0, 0.0, dz]
        z = p.z0 + min(max((v - cap) / (1 - 2 * cap), 0.0), 1.0) * (p.z1 - p.z0)
        return [cx + far * cu, cy + far * su, z, -cu, -su, 0.0]

    def cast_rays(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit distance (k,) (inf on a miss) and triangle (k,) of rays (k, 6)
        (origin and unit direction): every ray against every triangle at once
        (:meth:`TrianglePlanes.first_hits`; the planners cast one ray at a time, A*
        hundreds)."""
        return self._planes.first_hits(rays)

    def _hits(self, uv: np.ndarray) -> list:
        """The cached hit of each wrapped coordinate pair (rows of ``uv`` (n, 2)): ``None``
        on a miss, else ``(point (3,), inward normal (3,), triangle, clearance)``, the
        clearance (m) the least of the distance to the nearest valley less
        ``edge_margin`` and to the nearest ridge less ``ridge_margin`` (negative: too
        close to a crease); misses of the cache are cast together."""
        cache = self._hit_cache
        keys = [tuple(r) for r in uv.tolist()]
        miss = [i for i, k in enumerate(keys) if k not in cache]
        if miss:
            rays = self._rays(uv[miss]) if len(miss) > 1 else np.array(
                [self._one_ray(*uv[miss[0]].tolist())])
            th, tri = self.cast_rays(rays)
            hit = tri >= 0
            pts = rays[:, :3] + np.where(hit, th, 0.0)[:, None] * rays[:, 3:]
            dist = np.minimum(nearest_segment_distance(pts, self._valley_cols) - self.edge_margin,
                              nearest_segment_distance(pts, self._ridge_cols)
                              - self.ridge_margin).tolist()
            if len(cache) > 200_000:
                cache.clear()
            for k, i in enumerate(miss):
                cache[keys[i]] = (pts[k], -self.outward[tri[k]], int(tri[k]), dist[k]) \
                    if hit[k] else None
        return [cache[k] for k in keys]

    def surface(self, uv) -> SurfaceHits:
        """Cast the coordinates onto the surface (see the module doc); cached per pair."""
        uv = self.wrap(uv)
        pts = np.full((len(uv), 3), np.nan)
        nrm = np.full((len(uv), 3), np.nan)
        tri = np.full(len(uv), -1, dtype=np.int64)
        for i, h in enumerate(self._hits(uv)):
            if h is not None:
                pts[i], nrm[i], tri[i] = h[0], h[1], h[2]
        return SurfaceHits(pts, nrm, tri >= 0, tri)

    def accessible(self, uv, contacts=None) -> np.ndarray:
        """Whether each contact (n,) may sit at its coordinates (module doc); ``contacts``
        names the contact each row belongs to, for the ranges (default 0, 1, ...)."""
        uv = self.wrap(uv)
        idx = range(len(uv)) if contacts is None else [int(j) for j in contacts]
        z_min = self.base_z + self.min_height
        vr, ranges, reach = self.v_range, self.ranges, self.reach
        out = np.zeros(len(uv), dtype=bool)
        for i, (h, (u, v), j) in enumerate(zip(self._hits(uv), uv.tolist(), idx,
                                               strict=True)):
            if h is None or min(h[0][2], h[0][2] - self.approach * h[1][2]) < z_min \
                    or h[3] < 0:
                continue
            if vr is not None and not vr[0] <= v <= vr[1]:
                continue
            if ranges is not None:
                (u0, u1), (v0, v1) = ranges[j]
                in_u = (u0 <= u <= u1) if u0 <= u1 else (u >= u0 or u <= u1)
                if not (in_u and v0 <= v <= v1):
                    continue
            if reach is not None and not reach(j, h[0][None], h[1][None])[0]:
                continue
            if self.surface_ok is not None and not self.surface_ok(h[0], h[2]):
                continue
            out[i] = True
        return out

    def v_bounds(self, j: int = 0) -> tuple[float, float]:
        """An interval of ``v`` outside which contact ``j`` is never accessible: the
        common part of ``[0, P_v]``, ``v_range`` and its contact range, and, on prism
        coordinates the heights below ``min_height`` and, with a ridge margin, the sides
        shrunk by that margin where they meet the caps (the rims are ridges on every
        prism: a side point within the margin of its rim's height is within the margin of
        the rim). A necessary condition only:
        :meth:`accessible` stays the judge; the behaviours cut steps to it instead of
        casting rays they would refuse."""
        lo, hi = 0.0, self.periods[1]
        if self.v_range is not None:
            lo, hi = max(lo, self.v_range[0]), min(hi, self.v_range[1])
        if self.ranges is not None:
            (_, _), (v0, v1) = self.ranges[j]
            lo, hi = max(lo, v0), min(hi, v1)
        p = self.param
        if p.name == "prism":
            per_m = (1 - 2 * p.cap) / (p.z1 - p.z0)  # v per metre of height on the sides
            if self.min_height > 0:  # the bottom cap and the sides below that height
                lo = max(lo, p.cap + max(self.base_z + self.min_height - p.z0, 0.0) * per_m)
            if self.ridge_margin > 0:
                if lo >= p.cap:
                    lo = max(lo, p.cap + self.ridge_margin * per_m)
                if hi <= 1 - p.cap:
                    hi = min(hi, 1 - p.cap - self.ridge_margin * per_m)
        return lo, hi

    def side_band(self) -> tuple[float, float]:
        """The ``v`` of the sides: between the caps of a prism, within 50 degrees of the
        equator for spherical coordinates."""
        if self.param.name == "prism":
            return (self.param.cap, 1.0 - self.param.cap)
        return (np.pi / 2 - np.radians(50), np.pi / 2 + np.radians(50))

    def sample(self, rng: np.random.Generator, j: int = 0, tries: int = 2000,
               u=None, v=None, jitter: float = 0.1) -> np.ndarray:
        """A random accessible coordinate pair (2,) for contact ``j``: uniform, or near the
        given azimuth ``u`` (within ``jitter`` rad) and height-like ``v`` (within 2% of
        its period)."""
        pu, pv = self.periods
        v0, v1 = self.v_range if self.v_range is not None else (0.0, pv)
        for _ in range(tries):
            uv = np.array([rng.uniform(0, pu) if u is None else u + rng.uniform(-jitter, jitter),
                           rng.uniform(v0, v1) if v is None
                           else v + rng.uniform(-0.02, 0.02) * pv])
            if self.ranges is not None:
                (u0, u1), (v0, v1) = self.ranges[j]
                span = (u1 - u0) % pu or pu
                uv = np.array([(u0 + rng.uniform(0, span)) % pu, rng.uniform(v0, v1)])
            if self.accessible(uv[None], [j])[0]:
                return uv
        raise NoAccessibleSurface(f"contact {j} has no accessible surface{self._too_low()}")

    def _too_low(self) -> str:
        """Why no contact can sit on an object lower than a fingertip can close on
        (the rest of the sentence; empty when it is not that low)."""
        top = float(self.triangles[..., 2].max()) - self.base_z
        lowest = self.min_height + self.ridge_margin
        if top >= lowest:
            return ""
        return (f": the object stands {top * 1e3:.1f} mm tall, and a contact must be "
                f"{self.min_height * 1e3:g} mm above the table (where a fingertip closing on "
                f"a side clears it) and {self.ridge_margin * 1e3:g} mm below the top rim")

    # -- wrenches -------------------------------------------------------------------------
    def contact_wrenches(self, points, normals_in) -> np.ndarray:
        """Scaled generator wrenches (n, G, 6) of contacts at points with inward normals."""
        if len(points) == 1:
            w = self._one_contact_wrenches(points[0].tolist(), normals_in[0].tolist())
            if w is not None:
                return w[None]
        t1, t2 = tangent_frame(points, normals_in, self.origin)
        return self.contact.wrenches(points - self.origin, normals_in, t1, t2) * self._scale

    def _one_contact_wrenches(self, p, n):
        """:meth:`contact_wrenches` of one contact (point and inward normal as 3 floats):
        the tangent frame and the four basis wrenches in plain floats, then one matrix
        product (the planners add one contact per step; numpy's per-call cost dominated
        the vectorised path there). None where the azimuthal direction degenerates (on
        the axis, or a normal along z): the vectorised path's fallback handles it."""
        cx, cy, cz = self._origin_list
        rx, ry, rz = p[0] - cx, p[1] - cy, p[2] - cz
        nx, ny, nz = n
        ax, ay = -ry, rx  # the azimuthal direction about z through the centre
        dot = ax * nx + ay * ny
        ux, uy, uz = ax - dot * nx, ay - dot * ny, -dot * nz
        norm = (ux * ux + uy * uy + uz * uz) ** 0.5
        if norm < 1e-9 * max(1.0, abs(rx), abs(ry), abs(rz)):
            return None
        ux, uy, uz = ux / norm, uy / norm, uz / norm
        vx, vy, vz = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux  # t2 = n x t1
        basis = np.array([
            [x, y, z, ry * z - rz * y, rz * x - rx * z, rx * y - ry * x]
            for x, y, z in ((nx, ny, nz), (ux, uy, uz), (vx, vy, vz))] +
            [[0.0, 0.0, 0.0, nx, ny, nz]])
        return (self.contact.combination @ basis) * self._scale

    def generators(self, uv) -> np.ndarray:
        """True scaled generators of contacts at ``uv`` (n, 2), flattened (n*G, 6); a
        contact whose ray misses contributes nothing.

        Cached per coordinate pair beside the surface hits: the planners judge the grasp
        after every step, and a step moves one contact.
        """
        uv = self.wrap(uv)
        out = [w for w in self._generators_of(uv, [tuple(r) for r in uv.tolist()])
               if w is not None]
        return np.concatenate(out) if out else np.zeros((0, 6))

    def _generators_of(self, uv: np.ndarray, keys: list) -> list:
        """Each wrapped coordinate pair's cached generators (G, 6), None on a miss."""
        cache = self._gen_cache
        miss = [i for i, k in enumerate(keys) if k not in cache]
        if miss:
            hits = self._hits(uv[miss])
            got = [h for h in hits if h is not None]
            w = iter(self.contact_wrenches(np.array([h[0] for h in got]),
                                           np.array([h[1] for h in got]))) if got else None
            if len(cache) > 200_000:
                cache.clear()
            for h, i in zip(hits, miss, strict=True):
                cache[keys[i]] = None if h is None else next(w)
        return [cache[k] for k in keys]

    def goal(self, uv) -> bool:
        """Covered and sufficient on the true geometry. Coverage adds up each contact's
        extents (``beta+`` and ``beta-`` are sums over generators), kept per coordinate
        pair for the task at hand, so a step that moves one contact costs one contact's
        projections; the sufficiency test runs only when covered."""
        uv = self.wrap(uv)
        keys = [tuple(r) for r in uv.tolist()]
        gens = self._generators_of(uv, keys)
        if all(w is None for w in gens):
            return False
        task = self.task
        if self._ext_task is not task:
            self._ext_cache.clear()
            self._ext_task = task
        ext = self._ext_cache
        if len(ext) > 200_000:
            ext.clear()
        bp = bm = 0.0
        for k, w in zip(keys, gens, strict=True):
            if w is None:
                continue
            e = ext.get(k)
            if e is None:
                p = w @ task.directions.T  # (G, N)
                e = ext[k] = (np.maximum(p, 0.0).sum(axis=0), np.minimum(p, 0.0).sum(axis=0))
            bp, bm = bp + e[0], bm + e[1]
        if not is_covered(task.alpha_plus - bp, task.alpha_minus - bm):
            return False
        return sufficiency(np.concatenate([w for w in gens if w is not None]),
                           task).sufficient

    def goal_of(self, g: np.ndarray) -> bool:
        """:meth:`goal` of generators (M, 6) already at hand."""
        if len(g) == 0:
            return False
        ep, em = task_errors(g, self.task)
        return is_covered(ep, em) and sufficiency(g, self.task).sufficient

    def normal_weights(self, gens: np.ndarray) -> np.ndarray:
        """Normal-force component (M,) of each generator (M, 6) :meth:`generators` gives."""
        return np.tile(self.contact.normal_weights, len(gens) // max(self.contact.n_generators, 1))

    def evaluate(self, uv, with_efficiency: bool = True):
        """Every quality measure of the grasp on the true geometry (GraspQuality); epsilon
        on the scaled generators (so its moment scale is 1)."""
        g = self.generators(uv)
        # the normal weights serve only the efficiency LPs
        w = self.normal_weights(g) if with_efficiency else None
        return evaluate_grasp(g if len(g) else np.zeros((0, 6)), w, self.task, 1.0,
                              with_efficiency)

    # -- the behaviours' view -------------------------------------------------------------
    def schedule(self) -> list:
        """Graduated harmonics: (1, 1), (2, 2), (4, 4) below the final, then the final."""
        mm, nn = self.harmonics
        out = [(k, k) for k in (1, 2, 4) if k < min(mm, nn)]
        out.append((mm, nn))
        return out

    def model(self, harmonics=None):
        """The force model's series truncated to ``harmonics`` (M, N)."""
        from graspsense.modeling.spatial.force_model import Series2D

        s = self.force_model.series
        if harmonics is None or tuple(harmonics) == self.harmonics:
            return s
        mm, nn = self.harmonics
        m, n = min(int(harmonics[0]), mm), min(int(harmonics[1]), nn)
        return Series2D(s.F[mm - m:mm + m + 1, nn - n:nn + n + 1], s.period_u, s.period_v)

    def summed_model(self, series):
        """The 6-channel series of a contact's summed scaled model generators
        (``sum_g w_g`` at every ``(u, v)``; the transform is linear, so it is the series
        of the summed diagram)."""
        from graspsense.modeling.spatial.force_model import Series2D

        s = series.summed(self.contact.n_generators)
        return Series2D(s.F * self._scale, s.period_u, s.period_v)

    def model_wrench(self, series, uv) -> np.ndarray:
        """Scaled model wrenches (n, G, 6) at ``uv`` (n, 2)."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        w = series.evaluate(uv[:, 0], uv[:, 1]).reshape(len(uv), -1, 6)
        return w * self._scale

    def model_gradient(self, series, uv) -> tuple[np.ndarray, np.ndarray]:
        """Scaled ``dw/du`` and ``dw/dv`` (n, G, 6) of the model at ``uv`` (n, 2)."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        du, dv = series.gradient(uv[:, 0], uv[:, 1])
        return (du.reshape(len(uv), -1, 6) * self._scale,
                dv.reshape(len(uv), -1, 6) * self._scale)
