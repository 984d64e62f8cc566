"""A* over discretised ``(u, v)`` contact positions: the baseline in 3-D (docs/design.md
section 7).

The coordinates are cut into ``bins = (U, V)`` cells; cell ``(a, b)`` stands for the
coordinates of its centre, cast onto the true surface. A state is the tuple of every
contact's cell; a successor moves exactly one contact to the adjacent cell along ``u``
or ``v`` that it may sit in, passing over the cells it may not (a crease's margin is
about a cell wide on the catalogue's prisms: without passing over them, a contact could
never leave its face); ``u`` wraps, ``v`` does not: up to 4 x contacts successors. The
path cost is the total surface displacement from the start (the distance between the
cells' surface points), the heuristic the total squared task error ``E^2`` exactly as in
the plane, and the goal a covered and sufficient grasp. Every cell's generators and
accessibility (per contact, including a hand reach when the problem has one) are
computed first: A* needs the complete model, and that is part of its time. Expansions
and wall time are bounded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.search import best_first
from graspsense.planning.spatial.problem import SpatialProblem

__all__ = ["AStar3DResult", "astar_plan_3d"]


@dataclass
class AStar3DResult:
    """Outcome of 3-D A*.

    Attributes
    ----------
    uv : ndarray, shape (n, 2)
        Coordinates of the goal (or of the best state seen when none was found).
    found : bool
    expansions : int
    time_s : float
    setup_s : float
        Of ``time_s``, the part spent building the complete model (every cell's hit,
        generators, extents and accessibility, and the successor tables) before the search.
    cost : float
        Surface displacement from the start (m).
    reason : str
        ``goal``, ``max_expansions``, ``time_limit`` or ``exhausted``.
    """

    __repr__ = short_repr

    uv: np.ndarray
    found: bool
    expansions: int
    time_s: float
    setup_s: float
    cost: float
    reason: str


def _next_allowed(allowed: np.ndarray, nu: int, nv: int) -> np.ndarray:
    """Per contact and cell, the nearest cell the contact may sit in along u+, u-, v+ and
    v- (u wraps, v does not): ``(n, nu * nv, 4)`` cell indices, ``-1`` where there is
    none. Cells a contact may not sit in (a crease's margin, say) are passed over, so a
    contact can go from one face to the next as the behaviours' steps do."""
    n = len(allowed)
    ok = allowed.reshape(n, nu, nv)
    a, b = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    out = np.full((n, nu, nv, 4), -1, dtype=np.int64)
    for d, (da, db, reach) in enumerate(((1, 0, nu - 1), (-1, 0, nu - 1),
                                        (0, 1, nv - 1), (0, -1, nv - 1))):
        for k in range(reach, 0, -1):  # nearest last, so it wins
            aa, bb = (a + k * da) % nu, b + k * db
            inside = (bb >= 0) & (bb < nv)
            bb = np.clip(bb, 0, nv - 1)
            hit = inside[None] & ok[:, aa, bb]
            out[..., d] = np.where(hit, (aa * nv + bb)[None], out[..., d])
    return out.reshape(n, nu * nv, 4)


def astar_plan_3d(problem: SpatialProblem, init, bins=(32, 16), max_expansions: int = 200_000,
                  time_limit: float = 60.0) -> AStar3DResult:
    """Search contact cells for the nearest covered and sufficient grasp.

    Parameters
    ----------
    init : array_like, shape (n, 2)
        Starting coordinates (snapped to their cells, or to the nearest accessible cell
        when their own cell's centre is not accessible).
    bins : (int, int)
        Cells along ``u`` and ``v``.

    Raises
    ------
    ValueError
        Fewer than 4 x 2 cells, or a starting contact with no accessible cell.
    """
    nu, nv = int(bins[0]), int(bins[1])
    if nu < 4 or nv < 2 or nu != bins[0] or nv != bins[1]:
        raise ValueError(f"bins must be whole numbers, at least 4 x 2, got {bins}")
    t0 = time.perf_counter()
    task = problem.task
    init = problem.wrap(init)
    n = len(init)
    pu, pv = problem.periods
    iu, iv = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    cells_uv = np.c_[(iu.ravel() + 0.5) * pu / nu, (iv.ravel() + 0.5) * pv / nv]
    hits = problem.surface(cells_uv)
    gens = np.zeros((len(cells_uv), problem.contact.n_generators, 6))
    ok_hit = hits.valid
    gens[ok_hit] = problem.contact_wrenches(hits.points[ok_hit], hits.normals[ok_hit])
    proj = gens @ task.directions.T
    pos, neg = np.clip(proj, 0, None).sum(1), np.clip(proj, None, 0).sum(1)
    allowed = np.stack([problem.accessible(cells_uv, np.full(len(cells_uv), j))
                        for j in range(n)])
    pts = np.nan_to_num(hits.points, nan=1e9)

    def cell_of(uv):
        a = int(np.clip(np.floor(uv[0] / pu * nu), 0, nu - 1))
        b = int(np.clip(np.floor(uv[1] / pv * nv), 0, nv - 1))
        return a * nv + b

    start = []
    h0 = problem.surface(init)
    for j, x in enumerate(init):
        c = cell_of(x)
        if not allowed[j, c]:
            # the cell's centre is off limits though the contact is not: the nearest
            # accessible cell on the surface stands for it
            ok = np.flatnonzero(allowed[j])
            if len(ok) == 0 or not h0.valid[j]:
                raise ValueError(f"starting contact {j} has no accessible cell")
            c = int(ok[np.argmin(np.linalg.norm(pts[ok] - h0.points[j], axis=1))])
        start.append(c)
    start = tuple(start)
    nbr = _next_allowed(allowed, nu, nv)  # (n, cells, 4)
    setup_s = time.perf_counter() - t0  # the complete model is built: the search starts
    js = np.repeat(np.arange(n), 4)
    side = np.tile(np.arange(4), n)

    def moves(s):  # to the next allowed cell along u+, u-, v+, v- of each contact
        cur = s[js]
        nb = nbr[js, cur, side]
        return js, nb, nb >= 0, np.linalg.norm(pts[nb] - pts[cur], axis=1)

    out = best_first(start, gens, pos, neg, task, moves, max_expansions, time_limit, t0,
                     check_every=128)
    return AStar3DResult(cells_uv[list(out.end)], out.found, out.expansions,
                         time.perf_counter() - t0, setup_s, out.cost, out.reason)
