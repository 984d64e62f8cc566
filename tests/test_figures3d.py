"""planning.figures3d: the spatial grasp figures are real PNGs."""

from modeling.contacts3d import ContactModel3D
from modeling.hand_model import HandSpec
from modeling.meshes import box_mesh
from planning.figures3d import contacts_figure, hand_figure, hand_index_figure, wrench_figure
from planning.reach import reach
from planning.spatial import SpatialProblem
from planning.state_machine3d import Planner3DConfig, plan_grasp_3d
from planning.tasks import hypercube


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
