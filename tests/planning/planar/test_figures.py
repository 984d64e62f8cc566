"""planning.planar.figures: every figure is a real PNG, written atomically."""

import numpy as np

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.modeling.planar.force_model import ExactForceModel, build_force_model
from graspsense.planning.planar.bench import bench_planar
from graspsense.planning.planar.figures import (
    bench_figure,
    force_model_figure,
    plan_figure,
    policy_figure,
    regrasp_figure,
)
from graspsense.planning.planar.policy import migration_policy
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.planar.regrasp import regrasp
from graspsense.planning.planar.state_machine import PlannerConfig, plan_grasp
from graspsense.planning.tasks import hypercube, parse_task

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    data = path.read_bytes()
    return data[:8] == PNG and len(data) > 2000


def test_all_figures_are_pngs_and_leave_no_temporaries(tmp_path):
    sq = make_contour("square")
    exact = ExactForceModel(sq, ContactModel("friction"))
    force_model_figure(exact, build_force_model(exact, 64, 4), 64, tmp_path / "fm.png")
    p = PlanarProblem(sq, ContactModel(), hypercube())
    pol = migration_policy(p, 0.0)
    policy_figure(pol.u, pol.du, pol.zeros, tmp_path / "policy.png", fixed=0.0)
    r = plan_grasp(p, PlannerConfig(n_contacts=4))
    plan_figure(p, r.us, p.evaluate(r.us), tmp_path / "plan.png", r.paths)

    def make(task):
        return PlanarProblem(sq, ContactModel("friction"), task)

    stages = regrasp(make, [hypercube(), parse_task("+mz")], PlannerConfig(n_contacts=4))
    regrasp_figure(make, stages, tmp_path / "sub" / "regrasp.png")
    for name in ("fm.png", "policy.png", "plan.png", "sub/regrasp.png"):
        assert _is_png(tmp_path / name), name
    assert not [f for f in tmp_path.rglob("*") if ".tmp-" in f.name]


def test_paths_with_restart_breaks_draw(tmp_path):
    sq = make_contour("lshape")
    p = PlanarProblem(sq, ContactModel(), hypercube())
    us = np.array([0.5, 2.5, 4.5, 6.5])
    plan_figure(p, us, p.evaluate(us), tmp_path / "a.png",
                [[0.1, 0.3, np.nan, 0.4, 0.5], [2.5], [4.5], [6.5]])
    assert _is_png(tmp_path / "a.png")


def test_bench_figure(tmp_path):
    res = bench_planar(seeds=1, time_limit=10.0, configs=(("square", "friction", 3, "hypercube"),))
    bench_figure(res, tmp_path / "bench.png")
    assert _is_png(tmp_path / "bench.png")


def test_a_migration_path_is_drawn_along_the_contour_not_as_a_chord():
    # The square (side 2, u = 0 at (1, 0), the corner (1, 1) at u = 1): a contact that
    # moved from u = 0.5 to 1.5 and then to 7.5 (across u = 0, the shorter way: -2) is
    # drawn on the outline, |x| = 1 or |y| = 1 at every point, past the corner (1, 1)
    # within a drawing step (L / 256), and never inside the square the way the chord from
    # (1, 0.5) to (0.5, 1) would be.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from graspsense.planning.planar.figures import _path_along_contour

    p = PlanarProblem(make_contour("square"), ContactModel(), hypercube())
    fig, ax = plt.subplots()
    _path_along_contour(ax, p, [0.5, 1.5, 7.5], 0)
    band, dots = (np.asarray(line.get_xydata()) for line in ax.lines)
    plt.close(fig)
    assert np.allclose(np.max(np.abs(band), axis=1), 1.0)
    assert np.min(np.linalg.norm(band - [1.0, 1.0], axis=1)) < 8 / 256  # a drawing step
    assert band[:, 0].min() > 0.49  # 1.5 to 7.5 went back through u = 0, not round -x
    np.testing.assert_allclose(dots, [[1.0, 0.5], [0.5, 1.0], [1.0, -0.5]], atol=1e-12)
