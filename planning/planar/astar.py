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

import time
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.search import best_first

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

    __repr__ = short_repr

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
    step = length / bins
    steps = np.full(2 * n, step)
    js = np.repeat(np.arange(n), 2)
    shift = np.tile([1, -1], n)

    def moves(s):  # all 2n neighbours at once
        nb = np.mod(s[js] + shift, bins)
        return js, nb, allowed[js, nb], steps

    out = best_first(start, gens, pos, neg, task, moves, max_expansions, time_limit, t0,
                     check_every=256, parents=True)
    return AStarResult(
        us=ub[list(out.end)], found=out.found, expansions=out.expansions,
        time_s=time.perf_counter() - t0, cost=out.cost, path=out.path(), reason=out.reason,
    )
