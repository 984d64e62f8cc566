"""planning.planar.problem: constraints on the surface and the planar problem bundle."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.planning.planar.problem import Constraints, Judgement, PlanarProblem, parse_arcs
from graspsense.planning.tasks import hypercube, parse_task


def test_parse_arcs():
    assert parse_arcs("1:2, 7.5:0.5", 8.0) == [(1.0, 2.0), (7.5, 0.5)]
    with pytest.raises(ValueError, match="must be written A:B"):
        parse_arcs("1-2", 8.0)
    with pytest.raises(ValueError, match="two numbers"):
        parse_arcs("a:b", 8.0)
    with pytest.raises(ValueError, match="empty or covers"):
        parse_arcs("1:9", 8.0)
    with pytest.raises(ValueError, match="finite"):
        parse_arcs("nan:1", 8.0)


def test_allowed_and_wrapping_arcs():
    c = Constraints(8.0, [(7.5, 0.5)])
    np.testing.assert_array_equal(c.allowed([7.4, 7.6, 0.0, 0.4, 0.6], 0),
                                  [True, False, False, False, True])
    # the boundary itself is allowed (open arcs)
    assert c.allowed(7.5, 0)[0] and c.allowed(0.5, 0)[0]


def test_move_stops_at_the_first_forbidden_arc():
    c = Constraints(8.0, [(2.0, 3.0)])
    assert c.move(1.0, 0.5, 0) == (1.5, False)
    assert c.move(1.0, 5.0, 0) == (2.0, True)
    assert c.move(4.0, -2.0, 0) == (3.0, True)
    u, hit = c.move(7.0, 2.0, 0)  # wraps past L = 8 to 1
    assert (u, hit) == (pytest.approx(1.0), False)


@given(st.floats(-20, 20, allow_nan=False), st.floats(-9, 9, allow_nan=False))
def test_an_unconstrained_surface_moves_and_allows_everywhere(u, du):
    # nothing forbidden: a move goes the whole way round (wrapped) and every u is allowed,
    # as the general rule would say with no arc to stop at
    c = Constraints(8.0)
    moved, hit = c.move(u, du, 0)
    assert moved == pytest.approx((u + du) % 8.0, abs=1e-12) and not hit
    assert 0.0 <= moved < 8.0 or moved == pytest.approx(8.0)
    assert c.allows(u, 0) and c.allowed(u, 0)[0]


def test_contact_ranges():
    c = Constraints(8.0, [], ranges=[(1.0, 2.0), (0.0, 8.0 - 1e-9)])
    assert c.allowed(1.5, 0)[0] and not c.allowed(2.5, 0)[0]
    assert c.move(1.5, 3.0, 0) == (2.0, True)
    assert c.project(3.0, 0) == 2.0
    assert c.project(7.5, 0) == 1.0


@given(st.floats(0, 8, exclude_max=True), st.floats(-3, 3), st.integers(0, 100))
def test_moves_never_enter_an_inaccessible_arc(u0, du, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 8)
    c = Constraints(8.0, [(a, (a + rng.uniform(0.2, 3)) % 8)])
    u0 = c.project(u0, 0)
    u, _ = c.move(u0, du, 0)
    assert c.allowed(u, 0)[0]


@given(st.floats(-20, 20, allow_nan=False), st.integers(0, 100))
def test_one_coordinate_check_equals_the_vectorised_one(u, seed):
    # allows() is the planners' per-step form of allowed(): the same open arcs, wrapping
    # arcs and contact ranges, boundaries included (arcs start and end on the samples)
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0, 8, 2)
    c = Constraints(8.0, [(a, b)], ranges=[(b, (b + 4.0) % 8)])
    for x in (u, a, b, (b + 4.0) % 8):
        assert c.allows(x, 0) == c.allowed(x, 0)[0]


def test_sample_fails_when_nothing_is_accessible():
    c = Constraints(8.0, [(0.0, 7.999999)])
    with pytest.raises(ValueError, match="no accessible surface"):
        c.sample(np.random.default_rng(0), 0, tries=50)


def test_problem_validation_and_schedule():
    sq = make_contour("square")
    with pytest.raises(ValueError, match="planar task"):
        PlanarProblem(sq, ContactModel(), hypercube(6))
    with pytest.raises(ValueError, match="between 1 and 31"):
        PlanarProblem(sq, ContactModel(), hypercube(), harmonics=32)
    p = PlanarProblem(sq, ContactModel(), hypercube())
    assert p.schedule() == [1, 2, 4, 8, "exact"]
    p8 = PlanarProblem(sq, ContactModel(), hypercube(), harmonics=8)
    assert p8.schedule() == [1, 2, 4, 8]
    p3 = PlanarProblem(sq, ContactModel(), hypercube(), harmonics=3)
    assert p3.schedule() == [1, 2, 3]
    assert p.moment_scale == pytest.approx(np.sqrt(2))


def test_task_origin_moves_the_moment_reference():
    sq = make_contour("square")
    t = parse_task("hypercube")
    shifted = type(t)(t.directions, t.alpha_plus, t.alpha_minus, origin=[1.0, 0.0])
    p = PlanarProblem(sq, ContactModel(), shifted)
    # contact at (1, 0) with normal (-1, 0): about the origin (1, 0) its moment is zero;
    # the contact at (0, 1) (u = 2), normal (0, -1), r = (-1, 1): mz = (-1)(-1) - 0 = 1
    np.testing.assert_allclose(p.generators([0.0, 2.0])[:, 2], [0.0, 1.0], atol=1e-15)


def test_cached_true_generators_equal_the_exact_model():
    p = PlanarProblem(make_contour("lshape"), ContactModel("friction"), hypercube())
    rng = np.random.default_rng(0)
    for _ in range(20):
        us = rng.uniform(-3, 12, 3)
        np.testing.assert_allclose(p.generators(us), p.exact.wrench(us).reshape(-1, 3),
                                   atol=1e-12)
    assert 0 < len(p._exact_cache) <= p.CACHE_SIZE
    # the planners' goal test (cached extents added in floats) agrees with the full one
    seen = set()
    for _ in range(200):
        us = rng.uniform(0, p.length, 3)
        q = p.evaluate(us, with_efficiency=False)
        assert p.covered(us) == q.covered and p.goal(us) == q.goal
        j = p.judge(us)  # the planners' judgement: the same four quantities
        assert (j.covered, j.sufficient, j.goal) == (q.covered, q.sufficient, q.goal)
        assert j.error2 == pytest.approx(q.error2, abs=1e-12)
        assert j.residual2 == pytest.approx(q.residual2, abs=1e-12)
        seen.add((q.covered, q.goal))
    assert seen == {(False, False), (True, True)}  # both outcomes were tested
    p.CACHE_SIZE = 4  # a full cache is emptied, not grown
    p.generators(rng.uniform(0, 5, 3))
    assert len(p._exact_cache) <= 4


def test_surface_extents_of_the_square_by_hand():
    # frictionless unit normals on the square (side 2, u = 0 at the +x edge's midpoint,
    # edges of length 2 counterclockwise), task fx, fy: a contact on the +x edge pushes
    # -x (beta- = -1 on fx), on the +y edge -y, on the -x edge +x, on the -y edge +y.
    p = PlanarProblem(make_contour("square"), ContactModel("frictionless"), parse_task("fx,fy"))
    u, bp, bm = p.surface_extents(8)
    np.testing.assert_allclose(u, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5])
    edge = [0, 1, 1, 2, 2, 3, 3, 0]  # +x, +y, -x, -y by u
    want_p = np.array([[0, 0], [0, 0], [1, 0], [0, 1]])[edge]
    want_m = np.array([[-1, 0], [0, -1], [0, 0], [0, 0]])[edge]
    np.testing.assert_allclose(bp, want_p, atol=1e-12)
    np.testing.assert_allclose(bm, want_m, atol=1e-12)
    assert p.surface_extents(8) is p.surface_extents(8)  # cached
    one_p, one_m = p.extents([4.5])  # any coordinates: the -x edge pushes +x
    np.testing.assert_allclose(one_p, [[1, 0]], atol=1e-12)
    np.testing.assert_allclose(one_m, [[0, 0]], atol=1e-12)


def test_a_judgement_tests_sufficiency_once_and_only_when_asked():
    # the planners rank grasps that missed the goal only at the end of a run: the
    # sufficiency test runs on first use, once, on the generators it was given
    p = PlanarProblem(make_contour("square"), ContactModel("frictionless"), hypercube(3))
    calls = []

    def gens():
        calls.append(1)
        return p.generators([0.0, 2.0, 4.0, 6.0])

    j = Judgement(1.0, 0.5, False, gens=gens, task=p.task)
    assert calls == [] and "untested" in repr(j)
    # the balanced midpoints of the square's four edges: four normals, no moment about
    # the centre, so the moment axis has no extent: rank 2 of 3, not sufficient
    assert j.sufficient is False and not j.goal
    assert j.sufficient is False and calls == [1]
    assert Judgement(0.0, 0.0, True, True).goal
    with pytest.raises(ValueError, match="needs its sufficiency, or the generators"):
        Judgement(0.0, 0.0, True)
    with pytest.raises(ValueError, match="needs its sufficiency, or the generators"):
        Judgement(0.0, 0.0, True, gens=np.zeros((4, 3)), task=p.task)
