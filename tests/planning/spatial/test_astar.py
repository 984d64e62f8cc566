"""planning.spatial.astar: A* over (u, v) cells."""

import numpy as np
import pytest

from graspsense.planning.spatial.astar import _next_allowed, astar_plan_3d
from graspsense.planning.spatial.problem import SpatialProblem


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
    assert 0 < a.setup_s < a.time_s  # building the model, then searching it


def test_successors_pass_over_cells_a_contact_may_not_sit_in():
    # 4 x 3 cells (cell = 3 a + b); contact 0 may not sit in cells (1, b) nor (2, 0); by
    # hand from (0, 0): u+ passes over (1, 0) and (2, 0) to (3, 0) = 9, u- wraps to
    # (3, 0) = 9 too, v+ is (0, 1) = 1, and v- has nothing (v does not wrap)
    allowed = np.ones((2, 12), dtype=bool)
    allowed[0, [3, 4, 5, 6]] = False
    nb = _next_allowed(allowed, 4, 3)
    assert nb.shape == (2, 12, 4)
    assert nb[0, 0].tolist() == [9, 9, 1, -1]
    # from (2, 1) = 7: u+ (3, 1) = 10, u- passes over (1, 1) to (0, 1) = 1, v+ (2, 2) = 8,
    # v- refused at (2, 0) and nothing beyond
    assert nb[0, 7].tolist() == [10, 1, 8, -1]
    # contact 1 may sit anywhere: plain adjacency
    assert nb[1, 7].tolist() == [10, 4, 8, 6]
    # a contact with a single allowed cell has no successor
    one = np.zeros((1, 12), dtype=bool)
    one[0, 5] = True
    assert (_next_allowed(one, 4, 3)[0, 5] == -1).all()


def test_contacts_cross_a_creases_margin_to_the_next_face():
    # an 8 mm margin on a 6 cm cube takes a 32 x 16 grid's cells next to the vertical
    # edges away: without passing over them every contact would stay on its face and
    # a start with all three on the +x face could never become sufficient
    from graspsense.modeling.meshes import box_mesh
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.planning.tasks import hypercube

    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.5),
                       hypercube(6), edge_margin=0.008)
    P.v_range = P.side_band()
    start = [[-0.2, 0.5], [0.0, 0.5], [0.2, 0.5]]
    assert P.accessible(start).all() and not P.goal(start)
    a = astar_plan_3d(P, start, time_limit=60)
    assert a.found and P.goal(a.uv) and P.accessible(a.uv).all()
    faces = np.round(a.uv[:, 0] / (np.pi / 2)) % 4  # which side each contact is on
    assert len(set(faces.tolist())) > 1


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
