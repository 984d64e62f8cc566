"""planning.planar.behaviours: Contact Geometry, its migration field and subtasks."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support import square_problem

from graspsense.modeling.base.tolerances import GAIN_TOL, STEP_TOL
from graspsense.planning.planar.behaviours import (
    Subtask,
    _cg_floats,
    _cg_general,
    assign_subtasks,
    contact_geometry,
    migration_field,
)
from graspsense.planning.planar.problem import Constraints


def test_one_harmonic_field_is_a_sine():
    # With one harmonic, fx, fy of the moving contact are a cos(theta), a sin(theta) plus
    # constants and mz is constant; with the fixed contact at theta = 0, W = (a + a cos,
    # a sin, const) and the rule is <dw, -W> / |dw|^2 = (L / 2 pi) sin(theta): the same
    # for any a. Zero at theta = pi with negative slope: one attractor, opposite.
    p = square_problem(1)
    u = np.linspace(0, 8, 33)
    np.testing.assert_allclose(migration_field(p, 0.0, u), 8 / (2 * np.pi) * np.sin(
        2 * np.pi * u / 8), atol=1e-12)


def test_exact_field_points_at_the_edge_midpoints():
    # Exact square, fixed contact at (1, 0): on the +y edge W = (-1, -1, -x) with
    # x = 2 - u and dw/du = (0, 0, 1), so du = x = 2 - u: the edge midpoint u = 2 attracts.
    p = square_problem()
    u = np.array([1.25, 1.75, 2.5, 3.6, 4.4, 5.2, 6.8])
    np.testing.assert_allclose(migration_field(p, 0.0, u),
                               [0.75, 0.25, -0.5, 0.4, -0.4, 0.8, -0.8], atol=1e-12)


def test_balanced_midpoints_have_no_drive():
    # docs/design.md's blind spot: frictionless contacts at every edge midpoint sum to zero,
    # so the rule sees nothing to do although the grasp cannot resist mz.
    p = square_problem()
    r = contact_geometry(p, [0.0, 2.0, 4.0, 6.0])
    assert r.converged and r.steps == 0
    assert not p.sufficient(r.us)


@pytest.mark.parametrize("k", [1, 2, 4, 8, 16, 31, "exact"])
def test_contact_geometry_converges_on_every_model_without_raising_its_objective(k):
    p = square_problem(k, "friction")
    model = p.model()
    start = np.array([0.7, 2.9, 5.3])
    r = contact_geometry(p, start, model=model, max_steps=5000)
    assert r.converged
    assert p.objective(model, r.us) <= p.objective(model, start) + 1e-12


def test_one_harmonic_second_contact_goes_opposite_the_fixed_one():
    # the fixed contact is pinned with a zero-length range [0, 0]
    cons = Constraints(8.0, [], ranges=[(0.0, 0.0), (0.0, 8.0 - 1e-12)])
    p = square_problem(1, constraints=cons)
    for u0 in (1.0, 2.5, 6.9):
        r = contact_geometry(p, [0.0, u0])
        assert r.us[0] == 0.0
        assert r.us[1] == pytest.approx(4.0, abs=1e-3)


def test_exact_model_second_contact_settles_on_an_edge_midpoint():
    cons = Constraints(8.0, [], ranges=[(0.0, 0.0), (0.0, 8.0 - 1e-12)])
    p = square_problem(constraints=cons)
    for u0, mid in ((2.7, 2.0), (5.5, 6.0), (3.2, 4.0)):
        r = contact_geometry(p, [0.0, u0])
        assert r.us[1] == pytest.approx(mid, abs=1e-6)


@given(st.lists(st.floats(0, 8, exclude_max=True), min_size=3, max_size=3),
       st.sampled_from(["steepest", "least"]))
def test_contacts_never_enter_inaccessible_surface(start, rule):
    cons = Constraints(8.0, [(5.2, 6.8)])
    p = square_problem(constraints=cons)
    start = [cons.project(u, j) for j, u in enumerate(start)]
    r = contact_geometry(p, start, rule=rule, max_steps=300)
    assert all(cons.allowed(u, j)[0] for j, u in enumerate(r.us))
    for j, u in r.path:
        assert cons.allowed(u, j)[0]


def test_subtasks_turn_the_blind_spot_into_a_pinwheel():
    p = square_problem()
    us = np.array([0.0, 2.0, 4.0, 6.0])
    sub = assign_subtasks(p, us)
    assert len(sub) == 1  # only mz is deficient
    np.testing.assert_allclose(sub[0].direction, [0, 0, 1])
    np.testing.assert_allclose(sub[0].signs, [1, -1, 1, -1])  # alternate around the square
    np.testing.assert_allclose(sub[0].targets, [0.55, -0.55, 0.55, -0.55])
    r = contact_geometry(p, us, subtasks=sub)
    assert p.goal(r.us)


def test_covered_but_aligned_grasp_gets_a_subtask_along_the_missing_direction():
    # +x at y = 0.6 and -x at y = 0.6 share a line, as do +y and -y at x = -0.6: every axis
    # is covered (|mz| = 0.6 + 0.6 each way) but the rank is 2
    p = square_problem()
    us = np.array([0.6, 2.6, 3.4, 5.4])
    assert p.covered(us) and not p.sufficient(us)
    sub = assign_subtasks(p, us)
    assert len(sub) == 1
    g = p.generators(us)
    np.testing.assert_allclose(g @ sub[0].direction, 0, atol=1e-12)  # what none can push
    r = contact_geometry(p, us, subtasks=sub)
    assert p.sufficient(r.us)


def test_unknown_rule():
    with pytest.raises(ValueError, match="unknown contact-selection rule"):
        contact_geometry(square_problem(), [0.0, 1.0], rule="random")


@pytest.mark.parametrize("kind", ["frictionless", "friction"])
def test_float_contact_geometry_equals_the_general_update(kind):
    # the steepest rule runs in plain floats, S kept linear in the summed generators and
    # updated from the moved contact alone (subtasks as per-contact corrections); the
    # general numpy loop recomputes every error from all generators: both must walk the
    # same way, with and without subtasks, on series and exact models
    prob = square_problem(kind=kind)
    rng = np.random.default_rng(4)
    sub = Subtask(np.array([0.0, 0.0, 1.0]), np.array([1.0, -1.0, 1.0]),
                  np.array([0.5, -0.5, 0.5]))
    walked = 0
    for _ in range(5):
        us = rng.uniform(0, prob.length, 3)
        for k in (2, "exact"):
            for subtasks in (None, [sub]):
                args = (prob, prob.model(k), us, prob.task, subtasks, 2000, prob.length / 16,
                        None, STEP_TOL * prob.length, GAIN_TOL)
                a = _cg_floats(*args)
                b = _cg_general(*args[:4], "steepest", *args[4:])
                np.testing.assert_allclose(a.us, b.us, atol=1e-12)
                assert a.steps == b.steps and [j for j, _ in a.path] == [j for j, _ in b.path]
                np.testing.assert_allclose([u for _, u in a.path], [u for _, u in b.path],
                                           atol=1e-12)
                walked += a.steps
    assert walked > 50  # the runs moved: the comparison had something to compare
