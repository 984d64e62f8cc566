"""planning.search: the A* baselines' best-first search, on the planar square's cells.

The square (side 2, perimeter 8) in 16 cells of length 1/2; three contacts with friction
and the hypercube task. Contacts in cells 0, 1 and 6 (u = 0 and 0.5 on the +x edge, u = 3
on the +y edge) already make a covered, sufficient grasp (asserted first), so a search from
there stops at once.
"""

import time

import numpy as np
import pytest

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.search import best_first
from graspsense.planning.tasks import hypercube

BINS = 16


@pytest.fixture(scope="module")
def cells():
    p = PlanarProblem(make_contour("square"), ContactModel("friction"), hypercube())
    ub = np.arange(BINS) * (p.length / BINS)
    gens = p.exact.wrench(ub)
    proj = gens @ p.task.directions.T
    return p, ub, gens, np.clip(proj, 0, None).sum(1), np.clip(proj, None, 0).sum(1)


def _moves(n, allowed=True):
    js = np.repeat(np.arange(n), 2)

    def moves(s):
        nb = np.mod(s[js] + np.tile([1, -1], n), BINS)
        return js, nb, np.full(len(js), allowed), np.full(len(js), 0.5)

    return moves


def test_a_goal_start_costs_nothing(cells):
    p, ub, gens, pos, neg = cells
    start = (0, 1, 6)
    assert p.goal(ub[list(start)])
    out = best_first(start, gens, pos, neg, p.task, _moves(3), 1000, 10.0,
                     time.perf_counter(), parents=True)
    assert (out.found, out.reason, out.expansions, out.cost) == (True, "goal", 0, 0.0)
    assert out.path() == [start]


def test_moves_of_one_cell_each_and_the_cost_is_their_length(cells):
    p, ub, gens, pos, neg = cells
    out = best_first((0, 1, 2), gens, pos, neg, p.task, _moves(3), 100_000, 30.0,
                     time.perf_counter(), parents=True)
    assert out.found and p.goal(ub[list(out.end)])
    path = out.path()
    for a, b in zip(path, path[1:], strict=False):
        d = np.abs(np.array(a) - np.array(b))
        assert sorted(np.minimum(d, BINS - d).tolist()) == [0, 0, 1]
    assert out.cost == pytest.approx(0.5 * (len(path) - 1))


def test_bounds_and_a_search_with_no_moves(cells):
    p, ub, gens, pos, neg = cells
    stuck = best_first((0, 1, 2), gens, pos, neg, p.task, _moves(3, allowed=False), 1000,
                       10.0, time.perf_counter())
    assert (stuck.found, stuck.reason, stuck.end, stuck.parent) == (False, "exhausted",
                                                                    (0, 1, 2), None)
    capped = best_first((0, 1, 2), gens, pos, neg, p.task, _moves(3), 1, 10.0,
                        time.perf_counter())
    assert capped.reason == "max_expansions" and capped.expansions == 1
    late = best_first((0, 1, 2), gens, pos, neg, p.task, _moves(3), 10_000, -1.0,
                      time.perf_counter(), check_every=1)
    assert late.reason == "time_limit" and late.expansions == 1
