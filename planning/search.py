"""The A* baselines' shared search: best-first over contact cells (docs/design.md section 7).

A state is the tuple of every contact's cell. Each cell carries the positive and negative
parts of its generators' projections on the task directions (``pos``, ``neg``: (cells,
N)), so a state's extents are sums over its cells and a move's change is one cell out,
one in. The heuristic is the total squared task error
``E^2 = sum_i (alpha_i+ - beta_i+)^2 + (alpha_i- - beta_i-)^2``, the path cost the
surface displacement, and the goal a covered and sufficient grasp. The planar and the
spatial A* (:mod:`graspsense.planning.planar.astar`, :mod:`graspsense.planning.spatial.astar`)
differ only in their cells and in which moves a cell has; both give those here.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.tolerances import COVER_TOL
from graspsense.planning.wrench import sufficiency

__all__ = ["SearchOutcome", "best_first"]


@dataclass
class SearchOutcome:
    """Where the search ended.

    Attributes
    ----------
    end : tuple of int
        The goal state, or the state of least heuristic seen when none was found.
    found : bool
    expansions : int
    reason : str
        ``goal``, ``max_expansions``, ``time_limit`` or ``exhausted``.
    cost : float
        Path cost from the start to ``end``.
    parent : dict or None
        Each reached state's predecessor (when asked for).
    """

    end: tuple
    found: bool
    expansions: int
    reason: str
    cost: float
    parent: dict | None

    def path(self) -> list:
        """States from the start to ``end`` (needs ``parent``)."""
        out, node = [], self.end
        while node is not None:
            out.append(node)
            node = self.parent[node]
        return out[::-1]


def best_first(start: tuple, gens: np.ndarray, pos: np.ndarray, neg: np.ndarray, task,
               moves, max_expansions: int, time_limit: float, t0: float,
               check_every: int = 128, parents: bool = False) -> SearchOutcome:
    """A* from ``start`` with the heuristic ``E^2``.

    Parameters
    ----------
    start : tuple of int
        Each contact's cell.
    gens : ndarray, shape (cells, G, D)
        Each cell's generators (for the sufficiency test at the goal).
    pos, neg : ndarray, shape (cells, N)
        The positive and negative parts of each cell's generator projections, summed.
    task : Task
    moves : callable(state (n,) int array) -> (contacts (m,), cells (m,), ok (m,), cost (m,))
        The candidate moves of a state: which contact goes to which cell, whether it may,
        and the move's path cost.
    max_expansions, time_limit : int, float
        Bounds; the time is checked every ``check_every`` expansions, from ``t0``.
    parents : bool
        Keep each state's predecessor (for the path).
    """
    ap, am = task.alpha_plus, task.alpha_minus
    D = gens.shape[2]

    def goal(state, bp, bm):
        if np.any(ap - bp > COVER_TOL) or np.any(am - bm < -COVER_TOL):
            return False
        return sufficiency(gens[list(state)].reshape(-1, D), task).sufficient

    sb = np.array(start)
    bp0, bm0 = pos[sb].sum(0), neg[sb].sum(0)
    h0 = float(np.sum((ap - bp0) ** 2) + np.sum((am - bm0) ** 2))
    frontier = [(h0, 0.0, start)]
    best_g = {start: 0.0}
    parent: dict | None = {start: None} if parents else None
    best_state, best_h = start, h0
    expansions, reason, found = 0, "exhausted", None
    while frontier:
        f, g, state = heapq.heappop(frontier)
        if g > best_g.get(state, np.inf):
            continue
        s = np.array(state)
        bp, bm = pos[s].sum(0), neg[s].sum(0)
        if goal(state, bp, bm):
            found, reason = state, "goal"
            break
        if f - g < best_h:
            best_state, best_h = state, f - g
        expansions += 1
        if expansions >= max_expansions:
            reason = "max_expansions"
            break
        if expansions % check_every == 0 and time.perf_counter() - t0 > time_limit:
            reason = "time_limit"
            break
        js, nb, ok, step = moves(s)
        cur = s[js]
        nbp = bp - pos[cur] + pos[nb]
        nbm = bm - neg[cur] + neg[nb]
        hs = ((ap - nbp) ** 2).sum(1) + ((am - nbm) ** 2).sum(1)
        for k in np.flatnonzero(ok):
            succ = list(state)
            succ[js[k]] = int(nb[k])
            succ = tuple(succ)
            g2 = g + float(step[k])
            if g2 < best_g.get(succ, np.inf):
                best_g[succ] = g2
                if parent is not None:
                    parent[succ] = state
                heapq.heappush(frontier, (g2 + float(hs[k]), g2, succ))
    end = found if found is not None else best_state
    return SearchOutcome(end, found is not None, expansions, reason, best_g[end], parent)
