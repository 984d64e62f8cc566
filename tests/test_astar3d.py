"""planning.astar3d: A* over (u, v) cells."""

import numpy as np
import pytest

from planning.astar3d import astar_plan_3d
from planning.spatial import SpatialProblem


@pytest.fixture(scope="module")
def cube(side_cube):
    return side_cube


def test_from_one_face_it_walks_to_a_sufficient_grasp(cube):
    # every contact on the +x face: not sufficient; A* must move them apart
    start = [[-0.2, 0.5], [0.0, 0.5], [0.2, 0.5]]
    assert not cube.goal(start)
    a = astar_plan_3d(cube, start, bins=(24, 8), time_limit=60)
    assert a.found and a.reason == "goal" and a.expansions > 0 and a.cost > 0
    assert cube.goal(a.uv) and cube.accessible(a.uv).all()


def test_a_start_that_is_already_a_goal_needs_no_expansion(cube):
    a = np.radians([0, 120, 240])
    start = np.c_[a, np.full(3, 0.5)]
    assert cube.goal(start)
    r = astar_plan_3d(cube, start, bins=(24, 8))
    assert r.found and r.expansions == 0 and r.cost == 0.0


def test_validation(cube):
    with pytest.raises(ValueError, match="at least 4 x 2"):
        astar_plan_3d(cube, [[0, 0.5]] * 3, bins=(3, 8))
    P = SpatialProblem(cube.triangles, cube.contact, cube.task, v_range=(0.4, 0.6))
    # 24 cells along u are centred at (k + 1/2) 2 pi / 24: contact 2 may sit in
    # [2.70, 2.90], and its start at 2.89 lies in the cell centred at 3.01, outside
    P.ranges = [((0.0, 0.3), (0.4, 0.6)), ((0.0, 6.28), (0.4, 0.6)),
                ((2.70, 2.90), (0.4, 0.6))]
    r = astar_plan_3d(P, [[0.05, 0.5], [2.0, 0.5], [2.89, 0.5]], bins=(24, 8),
                      max_expansions=10)
    assert r.expansions <= 10  # started from the nearest accessible cell (centre 2.75)
    P.ranges[2] = ((2.87, 2.95), (0.4, 0.6))  # no cell centre in range: nothing to stand on
    with pytest.raises(ValueError, match="no accessible cell"):
        astar_plan_3d(P, [[0.05, 0.5], [2.0, 0.5], [2.89, 0.5]], bins=(24, 8))
