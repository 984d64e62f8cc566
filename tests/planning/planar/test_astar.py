"""planning.planar.astar: the discretised baseline."""

import numpy as np
import pytest

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.planning.planar.astar import astar_plan
from graspsense.planning.planar.problem import Constraints, PlanarProblem
from graspsense.planning.tasks import hypercube


def _p(kind="friction", constraints=None):
    return PlanarProblem(make_contour("square"), ContactModel(kind), hypercube(),
                         constraints=constraints)


def test_astar_finds_a_goal_by_single_bin_moves():
    p = _p()
    r = astar_plan(p, [0.3, 3.1, 5.9], bins=64)
    assert r.found and r.reason == "goal"
    assert p.goal(r.us)
    for a, b in zip(r.path, r.path[1:], strict=False):
        d = np.abs(np.array(a) - np.array(b))
        d = np.minimum(d, 64 - d)
        assert sorted(d) == [0, 0, 1]  # exactly one contact, one bin
    assert r.cost == pytest.approx((len(r.path) - 1) * 8 / 64)


def test_start_already_at_goal_costs_nothing():
    # friction contacts (mu 0.5) at the four edge midpoints: each axis gets 2/sqrt(1.25)
    # from the facing contact's two cone edges, so the hypercube is covered
    p = _p()
    start = [0.0, 2.0, 4.0, 6.0]
    assert p.goal(start)
    r = astar_plan(p, start, bins=64)
    assert r.found and r.cost == 0.0 and len(r.path) == 1


def test_budget_bounds_are_reported():
    p = _p("frictionless")
    r = astar_plan(p, [0.0, 2.0, 4.0, 6.0], bins=64, max_expansions=5)
    assert not r.found and r.reason == "max_expansions" and r.expansions == 5


def test_inaccessible_bins_are_never_entered():
    cons = Constraints(8.0, [(5.0, 7.0)])
    p = _p(constraints=cons)
    r = astar_plan(p, [0.3, 3.1, 7.5], bins=64)
    for state in r.path:
        for j, b in enumerate(state):
            assert cons.allowed(b * 8 / 64, j)[0]


def test_validation():
    with pytest.raises(ValueError, match="bins must be"):
        astar_plan(_p(), [0.0], bins=3)
    with pytest.raises(ValueError, match="inaccessible bin"):
        astar_plan(_p(constraints=Constraints(8.0, [(1.0, 2.0)])), [1.5], bins=64)
