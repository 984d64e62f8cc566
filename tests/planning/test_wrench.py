"""planning.wrench: grip transform, extents, errors, sufficiency, efficiency, epsilon."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.modeling.planar.force_model import ExactForceModel
from graspsense.planning.tasks import Task, hypercube, parse_task, trial_task
from graspsense.planning.wrench import (
    error_sum,
    error_vectors,
    evaluate_grasp,
    extents,
    ferrari_canny,
    grip_transform_2d,
    min_normal_force,
    required_grip,
    sufficiency,
    task_errors,
)

SQ = ExactForceModel(make_contour("square"), ContactModel())
SQF = ExactForceModel(make_contour("square"), ContactModel("friction", mu=0.5))


def pinwheel(a):
    """Square contacts: +x edge at y = a, +y at x = a, -x at y = -a, -y at x = -a.

    Moments: +x edge mz = y = a, -x edge mz = -y = a, +y edge mz = -x = -a, -y edge
    mz = x = -a; forces cancel pairwise and the pairs are not collinear.
    """
    return np.array([a, 2 - a, 4 + a, 6 - a])


def test_grip_transform():
    w = grip_transform_2d(np.array([[1.0, 2.0]]), np.array([[3.0, 4.0]]))
    np.testing.assert_allclose(w, [[3, 4, 1 * 4 - 2 * 3]])
    with pytest.raises(ValueError, match=r"shape \(m, 2\)"):
        grip_transform_2d(np.zeros((1, 3)), np.zeros((1, 3)))


def test_extents_errors_and_error_sum_on_a_hand_built_grasp():
    g = SQ.wrench(pinwheel(0.5)).reshape(-1, 3)
    np.testing.assert_allclose(g[:, 2], [0.5, -0.5, 0.5, -0.5], atol=1e-15)
    t = hypercube()
    bp, bm = extents(g, t)
    np.testing.assert_allclose(bp, [1, 1, 1])
    np.testing.assert_allclose(bm, [-1, -1, -1])
    ep, em = task_errors(g, t)
    np.testing.assert_allclose(ep, 0, atol=1e-15)
    np.testing.assert_allclose(em, 0, atol=1e-15)
    assert error_vectors(ep, em, t).shape == (6, 3)
    # symmetric task: sum of error vectors = -(sum of generators)
    np.testing.assert_allclose(error_sum(g, t), -g.sum(0), atol=1e-15)


def test_balanced_midpoint_grasp_has_null_space_but_deficient_rank():
    # docs/design.md's blind spot: four frictionless contacts at the edge midpoints cancel but
    # none resists mz, so the grasp is not sufficient for the hypercube.
    g = SQ.wrench([0, 2, 4, 6]).reshape(-1, 3)
    s = sufficiency(g, hypercube())
    assert s.null_space and s.rank == 2 and not s.sufficient
    # ... yet it is sufficient for a task that only asks for translation
    assert sufficiency(g, parse_task("fx,fy")).sufficient


def test_pinwheel_is_sufficient_and_collinear_pairs_are_not():
    assert sufficiency(SQ.wrench(pinwheel(0.3)).reshape(-1, 3), hypercube()).sufficient
    # +x at y = 0.3 and -x at y = 0.3 (u = 3.7) share a line, as do +y at x = -0.3
    # (u = 2.3) and -y at x = -0.3 (u = 5.7): opposite wrenches in pairs, rank 2
    g = SQ.wrench([0.3, 2.3, 3.7, 5.7]).reshape(-1, 3)
    assert np.linalg.matrix_rank(g) == 2
    assert not sufficiency(g, hypercube()).sufficient


def test_antipodal_pairs():
    # two frictionless contacts face to face: rank 1, never sufficient in the plane
    assert not sufficiency(SQ.wrench([0, 4]).reshape(-1, 3), hypercube()).sufficient
    # with friction the same pair is force closure: the line between them lies in both cones
    assert sufficiency(SQF.wrench([0, 4]).reshape(-1, 3), hypercube()).sufficient
    # two friction contacts on one face cannot pull: no positive null space
    assert not sufficiency(SQF.wrench([-0.5, 0.5]).reshape(-1, 3), hypercube()).sufficient


def test_circle_three_frictionless_is_sufficient_for_translation_only():
    c = ExactForceModel(make_contour("circle"), ContactModel())
    g = c.wrench(2 * np.pi * np.arange(3) / 3).reshape(-1, 3)
    assert sufficiency(g, parse_task("fx,fy")).sufficient
    assert not sufficiency(g, hypercube()).sufficient  # mz is zero on a circle


@given(st.integers(0, 10_000), st.integers(2, 8))
def test_nnls_and_lp_sufficiency_agree(seed, m):
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(m, 3))
    t = hypercube()
    a, b = sufficiency(g, t, "nnls"), sufficiency(g, t, "lp")
    assert a.null_space == b.null_space and a.sufficient == b.sufficient


def test_epsilon_of_textbook_generator_sets():
    # octahedron +-e_i: the nearest facet x + y + z = 1 lies at 1/sqrt(3)
    octa = np.vstack([np.eye(3), -np.eye(3)])
    assert ferrari_canny(octa, 1.0) == pytest.approx(1 / np.sqrt(3))
    # cube of corners (+-1, +-1, +-1): facets at distance 1
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    assert ferrari_canny(cube, 1.0) == pytest.approx(1.0)
    # moment scaling: the same cube with moments twice as large, scale 2, is the cube
    assert ferrari_canny(cube * [1, 1, 2], 2.0) == pytest.approx(1.0)


def test_epsilon_of_the_pinwheel():
    # Generators (-1,0,b), (1,0,b), (0,-1,-b), (0,1,-b), b = a / rho (rho = sqrt 2, the
    # square's largest radius): a tetrahedron whose facet through the first two and the
    # fourth point has normal (0, 4b, 2) up to sign, at distance b / sqrt(4 b^2 + 1).
    a = 0.5
    b = a / np.sqrt(2)
    g = SQ.wrench(pinwheel(a)).reshape(-1, 3)
    assert ferrari_canny(g, np.sqrt(2)) == pytest.approx(b / np.sqrt(4 * b * b + 1))


def test_epsilon_zero_when_origin_outside_or_degenerate():
    assert ferrari_canny(SQ.wrench([0, 2, 4, 6]).reshape(-1, 3), 1.0) == 0.0  # rank 2
    one_side = np.array([[1, 0, 0], [1, 1, 0], [1, 0, 1], [1, 1, 1]], float)
    assert ferrari_canny(one_side, 1.0) == 0.0


def test_min_normal_force():
    # +mz on the pinwheel: c(+x) = c(-x) = c to keep fx = 0, the other two pushing only
    # against; the cheapest is 2 c a = 1 with the others zero: total 2c = 1 / a.
    a = 0.5
    g = SQ.wrench(pinwheel(a)).reshape(-1, 3)
    eff = min_normal_force(g, np.ones(4), parse_task("+mz"))
    assert eff[0] == pytest.approx(1 / a)
    assert eff[1] == 0.0  # alpha- = 0: nothing to resist
    # judged in the task subspace: the +x contact alone makes +mz (c = 1 / a) ...
    assert min_normal_force(g[:1], np.ones(1), parse_task("+mz"))[0] == pytest.approx(1 / a)
    # ... but never +fx (it only pushes along -x): infeasible
    assert np.isinf(min_normal_force(g[:1], np.ones(1), parse_task("+fx"))[0])


def test_evaluate_grasp_bundles_everything():
    q = evaluate_grasp(SQ.wrench(pinwheel(0.5)).reshape(-1, 3), np.ones(4), hypercube(),
                       np.sqrt(2))
    assert q.covered and q.sufficient and q.goal and q.residual2 == pytest.approx(0)
    # +fx: the -x contact pushes with c = 1 and adds mz = a, which the +y and -y contacts
    # (mz = -a each) cancel with c = 1/2 each: total normal force 2
    assert q.to_dict()["efficiency"][0] == pytest.approx(2.0)


def test_validation():
    t = hypercube()
    with pytest.raises(ValueError, match=r"shape \(M, 3\)"):
        extents(np.zeros((2, 6)), t)
    with pytest.raises(ValueError, match="normal_weights must have shape"):
        min_normal_force(np.zeros((2, 3)), np.ones(3), t)
    with pytest.raises(ValueError, match="moment_scale must be positive"):
        ferrari_canny(np.zeros((4, 3)), 0.0)
    with pytest.raises(ValueError, match=r"shape \(M, 3\) or \(M, 6\)"):
        ferrari_canny(np.zeros((4, 2)), 1.0)
    with pytest.raises(ValueError, match="unknown sufficiency method"):
        sufficiency(np.eye(3), t, "magic")


def test_required_grip_of_an_antipodal_pinch_by_hand():
    """Two friction contacts (mu 0.5, four cone edges along +-y, +-z) at x = +-a on a
    200 g object, pressing along -+x.

    Each edge is ``s (n + mu t)`` with ``s = 1 / sqrt(1 + mu^2)``: unit normal force
    ``s``. Holding the weight W along +z takes the +z edge of both contacts, ``c`` each:
    ``2 c s mu = W``, so the total normal force is ``2 c s = W / mu``. A moment about y
    (trial units: ``W r / rho``) takes the +z edge at +a and the -z edge at -a, each
    giving ``-a s mu c`` (scaled by 1 / rho): ``2 c s = W r / (mu a)``. The grip must
    meet the larger.
    """
    from graspsense.modeling.spatial.contacts import ContactModel3D

    mu, a, rho, lever, mass = 0.5, 0.03, 0.05, 0.05, 0.2
    cm = ContactModel3D("friction", mu=mu, edges=4)
    r = np.array([[a, 0, 0], [-a, 0, 0]])
    n = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    t1, t2 = np.tile([0.0, 1, 0], (2, 1)), np.tile([0.0, 0, 1], (2, 1))
    g = cm.wrenches(r, n, t1, t2).reshape(-1, 6)
    g[:, 3:] /= rho
    w = np.tile(cm.normal_weights, 2)
    full = trial_task(mass, rho, lever_m=lever)
    weight = mass * 9.81
    sub = Task(full.directions[[2, 4]], full.alpha_plus[[2, 4]], full.alpha_minus[[2, 4]])
    assert required_grip(g, w, sub) == pytest.approx(
        max(weight / mu, weight * lever / (mu * a)), rel=1e-6)
    # fz alone: W / mu
    fz = Task(full.directions[[2]], full.alpha_plus[[2]], full.alpha_minus[[2]])
    assert required_grip(g, w, fz) == pytest.approx(weight / mu, rel=1e-6)
    # two point contacts cannot resist a twist about the line through them: no grip will
    assert np.isinf(required_grip(g, w, full))
