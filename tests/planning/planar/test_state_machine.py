"""planning.planar.state_machine: composition, events, trace, restarts, anytime results."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import PolygonContour, make_contour
from graspsense.planning.planar.problem import Constraints, PlanarProblem
from graspsense.planning.planar.state_machine import EVENTS, STATES, PlannerConfig, plan_grasp
from graspsense.planning.tasks import hypercube, parse_task
from graspsense.planning.wrench import sufficiency


def _problem(shape="square", kind="frictionless", task="hypercube", constraints=None):
    return PlanarProblem(make_contour(shape), ContactModel(kind), parse_task(task),
                         constraints=constraints)


def _check_trace(trace):
    for a, b in zip(trace, trace[1:], strict=False):
        assert a["next"] == b["state"]
    for t in trace:
        assert t["state"] in STATES and t["next"] in STATES and t["event"] in EVENTS


def test_blind_spot_is_caught_and_resolved_by_subtasks():
    p = _problem()
    r = plan_grasp(p, PlannerConfig(n_contacts=4), init=[0.0, 2.0, 4.0, 6.0])
    events = [t["event"] for t in r.trace]
    assert "DEFICIENT" in events and r.trace[-1]["next"] == "DONE"
    assert r.goal and r.restarts == 0
    # checked independently of the planner's own flags
    assert sufficiency(p.generators(r.us), p.task).sufficient and p.covered(r.us)
    _check_trace(r.trace)


def test_a_plans_repr_is_one_short_line_not_its_trace():
    r = plan_grasp(_problem(), PlannerConfig(n_contacts=4), init=[0.0, 2.0, 4.0, 6.0])
    s = repr(r)
    assert s.startswith("PlanResult(us=[") and f"trace=[{len(r.trace)} items]" in s
    assert "\n" not in s and len(s) < 300


def test_a_deficient_grasp_is_never_reported_sufficient():
    # on the exact model alone, with neither subtasks, slides nor restarts, nothing moves
    # the balanced midpoint grasp: the machine must end FAILED, not DONE
    p = _problem()
    cfg = PlannerConfig(n_contacts=4, max_restarts=0, max_relocations=0, max_subtask_rounds=0,
                        max_slides=0, graduated=False)
    r = plan_grasp(p, cfg, init=[0.0, 2.0, 4.0, 6.0])
    assert not r.goal
    assert r.trace[-1]["next"] == "FAILED"
    assert not p.sufficient(r.us)
    # and every sufficiency flag in the trace agrees with the LP run independently
    for t in plan_grasp(p, PlannerConfig(n_contacts=4, seed=3)).trace:
        s = sufficiency(p.generators(t["contacts"]), p.task, method="lp").sufficient
        assert t["sufficient"] == s


@pytest.mark.parametrize(
    "shape, kind, n",
    [("square", "friction", 3), ("square", "frictionless", 4), ("lshape", "frictionless", 4),
     ("ngon:6", "friction", 3), ("triangle", "friction", 3), ("ellipse:2,1", "soft", 3)],
)
@pytest.mark.parametrize("rule", ["steepest", "least"])
def test_planner_reaches_the_goal_from_seeded_random_starts(shape, kind, n, rule):
    p = _problem(shape, kind)
    for seed in range(3):
        r = plan_grasp(p, PlannerConfig(n_contacts=n, seed=seed, rule=rule))
        assert r.goal, (shape, kind, seed)
        q = p.evaluate(r.us)
        assert q.covered and q.sufficient
        assert r.time_to_goal_s is not None and r.time_to_goal_s <= r.time_s
        _check_trace(r.trace)


def test_circle_three_frictionless_for_translation_is_sufficient():
    # fx,fy with unit magnitudes cannot be covered by three unit normals at 120 degrees
    # (the best is sqrt(3)/2 on one axis), but the grasp is sufficient: anytime result.
    p = _problem("circle", "frictionless", "fx,fy")
    r = plan_grasp(p, PlannerConfig(n_contacts=3, max_restarts=2))
    assert p.sufficient(r.us)


def test_same_seed_same_plan():
    p = _problem("lshape")
    a = plan_grasp(p, PlannerConfig(n_contacts=4, seed=7))
    b = plan_grasp(p, PlannerConfig(n_contacts=4, seed=7))
    np.testing.assert_array_equal(a.us, b.us)
    assert [t["event"] for t in a.trace] == [t["event"] for t in b.trace]


def test_graduated_schedule_is_climbed_in_order():
    p = _problem("square", "friction")
    r = plan_grasp(p, PlannerConfig(n_contacts=3, stop_at_goal=False), init=[0.3, 3.1, 5.9])
    stages = [t["harmonics"] for t in r.trace if t["event"] == "HARMONICS_RAISED"]
    assert stages[:4] == [1, 2, 4, 8]
    assert r.trace[5]["harmonics"] == "exact"  # the last stage: the exact diagram
    assert r.goal


def test_inaccessible_surface_is_respected():
    cons = Constraints(8.0, [(5.0, 7.0)])  # the -y edge, as a support table would make it
    p = _problem("square", "friction", constraints=cons)
    r = plan_grasp(p, PlannerConfig(n_contacts=3, seed=1))
    assert all(cons.allowed(u, j)[0] for j, u in enumerate(r.us))
    for path in r.paths:
        assert all(np.isnan(u) or cons.allowed(u, 0)[0] for u in path)
    assert r.goal


def test_init_validation():
    p = _problem(constraints=Constraints(8.0, [(1.0, 2.0)]))
    with pytest.raises(ValueError, match="--init gives 2 contacts, expected 4"):
        plan_grasp(p, PlannerConfig(n_contacts=4), init=[0.0, 1.0])
    with pytest.raises(ValueError, match="is inaccessible"):
        plan_grasp(p, PlannerConfig(n_contacts=2), init=[0.0, 1.5])
    with pytest.raises(ValueError, match="at least one contact"):
        plan_grasp(p, PlannerConfig(n_contacts=0))
    with pytest.raises(ValueError, match="relocation_samples must be >= 1 and "
                                         "max_relocations >= 0, got 0 and 8"):
        plan_grasp(p, PlannerConfig(n_contacts=2, relocation_samples=0))
    with pytest.raises(ValueError, match="got 256 and -1"):
        plan_grasp(p, PlannerConfig(n_contacts=2, max_relocations=-1))
    ranged = _problem(constraints=Constraints(8.0, [], ranges=[(0, 1)]))
    with pytest.raises(ValueError, match="1 contact ranges given for 2 contacts"):
        plan_grasp(ranged, PlannerConfig(n_contacts=2))


@given(st.integers(0, 1000), st.floats(0, 2 * np.pi), st.floats(-5, 5), st.floats(-5, 5))
def test_rigid_motion_leaves_sufficiency_and_epsilon_unchanged(seed, angle, tx, ty):
    # a random convex polygon, random contacts, and the same polygon rotated and moved:
    # u is intrinsic (arc length from the first vertex) and moments are about the
    # centroid, so the generators turn with the object. Sufficiency for the full space and
    # the epsilon ball are invariant; coverage is not (the task axes stay in the world).
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, 7))
    if np.min(np.diff(np.r_[ang, ang[0] + 2 * np.pi])) < 0.05:
        return
    v = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.5, 2.0)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    a = PolygonContour(v)
    b = PolygonContour(v @ rot.T + [tx, ty])
    kind = ["frictionless", "friction"][seed % 2]
    us = rng.uniform(0, a.length, 4)
    qa = PlanarProblem(a, ContactModel(kind), hypercube()).evaluate(us)
    qb = PlanarProblem(b, ContactModel(kind), hypercube()).evaluate(us)
    assert qa.sufficient == qb.sufficient and qa.rank == qb.rank
    assert qa.epsilon == pytest.approx(qb.epsilon, abs=1e-9)


def test_a_stalled_grasp_is_slid_else_relocated_not_redrawn():
    # randpoly:11 from the bench's start (seed 1000): Contact Geometry and the subtasks
    # cycle between two grasps short of coverage (uncovered error 0.03). With neither
    # slides nor relocations the machine draws fresh starts (3 of them before a goal);
    # with relocations alone one contact at a time is lifted and put where the true grasp
    # is least uncovered, and it gets there with no drawn start; with slides (the
    # default) contacts slide along the surface to the goal and none is lifted.
    p = _problem("randpoly:11", "friction")
    rng = np.random.default_rng(1000)
    init = [p.constraints.sample(rng, j) for j in range(3)]
    drawn = plan_grasp(p, PlannerConfig(n_contacts=3, max_relocations=0, max_slides=0),
                       init=init)
    assert drawn.restarts > 0 and drawn.relocations == 0 and drawn.slides == 0
    slid = plan_grasp(_problem("randpoly:11", "friction"), PlannerConfig(n_contacts=3),
                      init=init)
    assert slid.goal and slid.slides > 0 and slid.relocations == slid.restarts == 0
    _check_trace(slid.trace)
    moves = [t for t in slid.trace if t["event"] == "SLID"]
    assert len(moves) == slid.slides
    assert all(t["state"] == "SLIDE" and t["next"] == "CHECK" for t in moves)
    # each slide is judged on the true geometry at once and lowers the uncovered error
    for before, after in zip(slid.trace[:-1], slid.trace[1:], strict=True):
        if after["event"] == "SLID":
            assert before["event"] == "STALLED" and before["next"] == "SLIDE"
            assert after["residual2"] < before["residual2"]
    assert not any(np.isnan(path).any() for path in slid.paths)  # no contact lifted
    r = plan_grasp(_problem("randpoly:11", "friction"), PlannerConfig(n_contacts=3,
                   max_slides=0), init=init)
    assert r.goal and r.restarts == 0 and r.relocations > 0
    _check_trace(r.trace)
    moved = [t for t in r.trace if t["event"] == "RELOCATED"]
    assert len(moved) == r.relocations
    assert all(t["state"] == "RELOCATE" and t["next"] == "CONTACT_GEOMETRY" for t in moved)
    # each relocation breaks its contact's drawn path (NaN), as a restart breaks them all
    assert sum(int(np.isnan(path).sum()) for path in r.paths) == r.relocations
    q = p.evaluate(r.us)
    assert q.covered and q.sufficient


def test_with_nothing_left_to_lift_the_machine_draws_its_restarts():
    # one frictionless contact can never cover the hypercube: the first stall relocates
    # it; the next may not lift it again (the contact lifted last stays), so every later
    # stall in that start draws a restart, and the machine ends FAILED, anytime
    p = _problem("square", "frictionless")
    r = plan_grasp(p, PlannerConfig(n_contacts=1, max_restarts=2, seed=0), init=[0.3])
    assert not r.goal and r.trace[-1]["next"] == "FAILED"
    assert r.restarts == 2 and r.relocations == 3  # one in each of the three starts
    _check_trace(r.trace)
    events = [(t["state"], t["event"], t["next"]) for t in r.trace]
    assert ("RELOCATE", "STALLED", "RESTART") in events


def test_the_anytime_grasp_is_the_goal_else_the_best_sufficient_miss():
    # the ranking (goal, sufficient, -residual2), the first of equals: the misses are
    # ranked only when no goal was found; once one is, later misses are not kept
    from graspsense.planning.planar.problem import Judgement
    from graspsense.planning.planar.state_machine import _Machine

    m = _Machine(_problem(), PlannerConfig(n_contacts=4), [0.0, 2.0, 4.0, 6.0])
    table = {1.0: Judgement(1.0, 0.3, False, False), 2.0: Judgement(1.0, 0.2, False, True),
             3.0: Judgement(1.0, 0.2, False, True), 4.0: Judgement(1.0, 0.1, False, False),
             5.0: Judgement(0.5, 1e-9, True, True), 6.0: Judgement(0.4, 0.0, True, True),
             7.0: Judgement(0.3, 0.0, True, True), 8.0: Judgement(1.0, 0.0, False, True)}
    m._quality = lambda us: table[float(us[0])]
    m._missed.clear()
    for u in (1.0, 2.0, 3.0, 4.0):
        m._consider([u, 2.0, 4.0, 6.0])
    us, q = m.best
    assert us[0] == 2.0 and q is table[2.0]  # sufficient beats less residual; first of equals
    assert m.time_to_goal is None
    for u in (5.0, 6.0, 7.0, 8.0):
        m._consider([u, 2.0, 4.0, 6.0])
    us, q = m.best
    assert us[0] == 6.0 and m.time_to_goal is not None  # the goal with least residual, first
    assert len(m._missed) == 4  # the miss after the goal was not kept


def test_a_goal_found_mid_step_runs_its_sufficiency_test_once(monkeypatch):
    # Contact Geometry stops at the goal as soon as a step makes it; the goal's linear
    # programme (the dearest part of the stop test) must run once for that grasp, not
    # once in the stop test and again when the grasp is remembered. Counted on the
    # square with three contacts with friction, from a start from which Contact Geometry
    # reaches the goal without a restart.
    import graspsense.planning.planar.problem as problem_module

    p = _problem("square", "friction")
    calls: list = []
    real = problem_module.sufficiency

    def counted(gens, task, *a, **k):
        calls.append(np.array(gens).tobytes())
        return real(gens, task, *a, **k)

    monkeypatch.setattr(problem_module, "sufficiency", counted)
    r = plan_grasp(p, PlannerConfig(n_contacts=3, seed=0), init=[0.3, 3.1, 5.9])
    assert r.goal and r.trace[-1]["event"] == "GOAL_REACHED" and r.restarts == 0
    goal_gens = p.generators(r.us).tobytes()
    # after the run, the trace's sufficiency flags are filled in from cached judgements:
    # the goal grasp's test ran exactly once in all
    assert calls.count(goal_gens) == 1
