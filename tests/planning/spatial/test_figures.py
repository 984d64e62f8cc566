"""planning.spatial.figures: the spatial grasp figures are real PNGs."""

from graspsense.modeling.hand import HandSpec
from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.figures import (
    contacts_figure,
    hand_figure,
    hand_index_figure,
    wrench_figure,
)
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.reach import reach
from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d
from graspsense.planning.tasks import hypercube


def test_figures(tmp_path):
    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.5),
                       hypercube(6))
    plan = plan_grasp_3d(P, Planner3DConfig(seed=0))
    r = reach(plan.points, plan.normals)
    for p in (contacts_figure(P, plan, tmp_path / "a.png"),
              hand_figure(P, plan.points, plan.normals, r.X_OH, HandSpec(), r.joints,
                          tmp_path / "b.png"),
              wrench_figure(plan.quality, P.task, tmp_path / "c.png"),
              hand_index_figure([1e-6, 2e-6, 2.5e-6], tmp_path / "d.png")):
        assert p.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*"))
