"""A* over discretised contact positions: the baseline the behaviours are measured against.

docs/design.md section 7. The surface is cut into ``bins`` equal arcs; bin ``b`` stands for
``u_b = b L / bins``. A state is the tuple of every contact's bin; a successor moves exactly
one contact to an adjacent accessible bin (branching factor 2 x contacts). The path cost is
the total surface displacement from the start (``L / bins`` per move), the heuristic the
total squared task error ``E^2 = sum_i e_i+^2 + e_i-^2`` exactly as docs/design.md defines it
(it is neither admissible nor zero on the goal: A* is the baseline as specified, not a
tuned search), and the goal is a covered and sufficient grasp.

It needs the complete model and its run time is hard to predict; expansions and wall time
are bounded and a run that hits either bound says so.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.tolerances import COVER_TOL
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.wrench import sufficiency

__all__ = ["AStarResult", "astar_plan"]


@dataclass
class AStarResult:
    """Outcome of A*.

    Attributes
    ----------
    us : ndarray, shape (n,)
        Surface coordinates of the goal (or of the best state seen when none was found).
    found : bool
    expansions : int
    time_s : float
    cost : float
        Surface displacement from the start to ``us``.
    path : list of tuple
        Bin states from the start to the end state.
    reason : str
        ``goal``, ``max_expansions``, ``time_limit`` or ``exhausted``.
    """

    us: np.ndarray
    found: bool
    expansions: int
    time_s: float
    cost: float
    path: list
    reason: str


def astar_plan(problem: PlanarProblem, init, bins: int = 64, max_expansions: int = 500_000,
               time_limit: float = 120.0) -> AStarResult:
    """Search contact bins for the nearest covered and sufficient grasp.

    Parameters
    ----------
    problem : PlanarProblem
        Uses the exact diagram (A* needs the complete model) and the constraints.
    init : array_like, shape (n,)
        Starting surface coordinates (snapped to the nearest bins).
    bins : int
        Number of bins over the contour.

    Raises
    ------
    ValueError
        ``bins < 4``, or a starting contact in an inaccessible bin.
    """
    if int(bins) != bins or bins < 4:
        raise ValueError(f"bins must be a whole number >= 4, got {bins}")
    t0 = time.perf_counter()
    length = problem.length
    task = problem.task
    n = len(init)
    ub = np.arange(bins) * (length / bins)
    gens = problem.exact.wrench(ub)  # (bins, G, D)
    proj = gens @ task.directions.T  # (bins, G, N)
    pos = np.clip(proj, 0, None).sum(1)  # (bins, N)
    neg = np.clip(proj, None, 0).sum(1)
    allowed = np.stack([problem.constraints.allowed(ub, j) for j in range(n)])  # (n, bins)
    start = tuple(int(b) for b in np.mod(np.rint(np.asarray(init) / (length / bins)), bins))
    for j, b in enumerate(start):
        if not allowed[j, b]:
            raise ValueError(f"starting contact {j} lies in an inaccessible bin")
    ap, am = task.alpha_plus, task.alpha_minus
    step = length / bins

    def h_of(bp, bm):
        return float(np.sum((ap - bp) ** 2) + np.sum((am - bm) ** 2))

    def goal(state, bp, bm):
        if np.any(ap - bp > COVER_TOL) or np.any(am - bm < -COVER_TOL):
            return False
        return sufficiency(gens[list(state)].reshape(-1, gens.shape[2]), task).sufficient

    sb = np.array(start)
    bp0, bm0 = pos[sb].sum(0), neg[sb].sum(0)
    h0 = h_of(bp0, bm0)
    frontier = [(h0, 0.0, start)]
    best_g = {start: 0.0}
    parent: dict = {start: None}
    best_state, best_h = start, h0
    expansions = 0
    reason = "exhausted"
    found_state = None
    while frontier:
        f, g, state = heapq.heappop(frontier)
        if g > best_g.get(state, np.inf):
            continue
        s = np.array(state)
        bp, bm = pos[s].sum(0), neg[s].sum(0)
        h = f - g
        if goal(state, bp, bm):
            found_state, reason = state, "goal"
            break
        if h < best_h:
            best_state, best_h = state, h
        expansions += 1
        if expansions >= max_expansions:
            reason = "max_expansions"
            break
        if expansions % 256 == 0 and time.perf_counter() - t0 > time_limit:
            reason = "time_limit"
            break
        # all 2n successors at once
        js = np.repeat(np.arange(n), 2)
        nb = np.mod(s[js] + np.tile([1, -1], n), bins)
        ok = allowed[js, nb]
        nbp = bp - pos[s[js]] + pos[nb]
        nbm = bm - neg[s[js]] + neg[nb]
        hs = ((ap - nbp) ** 2).sum(1) + ((am - nbm) ** 2).sum(1)
        g2 = g + step
        for k in np.flatnonzero(ok):
            succ = list(state)
            succ[js[k]] = int(nb[k])
            succ = tuple(succ)
            if g2 < best_g.get(succ, np.inf):
                best_g[succ] = g2
                parent[succ] = state
                heapq.heappush(frontier, (g2 + float(hs[k]), g2, succ))
    end = found_state if found_state is not None else best_state
    path = []
    node = end
    while node is not None:
        path.append(node)
        node = parent[node]
    path.reverse()
    return AStarResult(
        us=ub[list(end)], found=found_state is not None, expansions=expansions,
        time_s=time.perf_counter() - t0, cost=best_g[end], path=path, reason=reason,
    )
