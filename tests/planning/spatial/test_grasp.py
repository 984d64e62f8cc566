"""planning.spatial.grasp: a grasp planned on a model by either method, and its figures."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec
from graspsense.modeling.meshes import box_mesh
from graspsense.planning.spatial.grasp import grasp_figures, plan_spatial_grasp
from graspsense.planning.spatial.scenario import SpatialScenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def box_problem():
    hand = HandSpec()
    P = SpatialScenario(edge_margin=hand.tip_radius).problem(box_mesh((0.1, 0.06, 0.04)))
    return P, hand


def test_behaviours_find_a_sufficient_reachable_grasp_and_draw_it(box_problem, tmp_path):
    P, hand = box_problem
    g = plan_spatial_grasp(P, hand, "behaviours", seed=0)
    assert g.quality.sufficient and g.reach is not None and g.reach.reachable
    assert g.points.shape == (3, 3) and np.allclose(np.linalg.norm(g.normals, axis=1), 1)
    assert len(g.paths) == 3 and g.plan_s > 0
    made = grasp_figures(P, g, hand, tmp_path, "box")
    assert {p.name for p in made} >= {"contacts.png", "wrench.png", "hand.png"}
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in made)


def test_astar_reports_one_trace_entry_and_solves_the_reach(box_problem):
    P, hand = box_problem
    g = plan_spatial_grasp(P, hand, "astar", seed=1, time_limit=20.0)
    assert len(g.trace) == 1 and g.trace[0]["method"] == "astar"
    assert g.hand_index is None and g.hand_index_trace == []
    assert g.reach is not None or not g.hits.valid.all()


def test_an_unknown_method_is_refused(box_problem):
    P, hand = box_problem
    with pytest.raises(ValueError, match="unknown method 'random'"):
        plan_spatial_grasp(P, hand, "random")
