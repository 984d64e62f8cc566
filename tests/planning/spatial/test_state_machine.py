"""planning.spatial.state_machine: graduated Contact Geometry, the check, restarts."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec
from graspsense.modeling.meshes import box_mesh, prism_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.reach import reach
from graspsense.planning.spatial.state_machine import (
    STATES_3D,
    Planner3DConfig,
    plan_grasp_3d,
    stage_step,
)
from graspsense.planning.tasks import hypercube


def _cylinder():
    from graspsense.modeling.planar.contours import make_contour

    return prism_mesh(make_contour("ngon:48"), size=0.04, height=0.08)  # the catalogue's


@pytest.fixture(scope="module")
def cyl():
    return SpatialProblem(_cylinder(), ContactModel3D("friction", mu=0.8), hypercube(6))


def test_plans_a_sufficient_grasp_on_a_cylinder(cyl):
    r = plan_grasp_3d(cyl, Planner3DConfig(seed=0))
    assert r.goal and r.quality.sufficient and r.quality.covered
    assert r.time_to_goal_s is not None and r.time_to_goal_s <= r.time_s
    assert all(t["state"] in STATES_3D and t["next"] in STATES_3D for t in r.trace)
    assert r.trace[0]["event"] == "START" and r.trace[-1]["next"] == "DONE"
    assert cyl.accessible(r.uv).all() and cyl.reach is None


def test_with_the_hand_the_plan_is_reachable_from_its_palm(cyl):
    cyl.v_range = cyl.side_band()
    try:
        r = plan_grasp_3d(cyl, Planner3DConfig(seed=1, hand=HandSpec()))
    finally:
        cyl.v_range = None
    assert r.goal and r.reach is not None and r.reach.reachable
    again = reach(r.points, r.normals)  # a fresh palm search agrees it is reachable
    assert again.reachable
    # the Manipulability behaviour ran last, never lowering the hand index
    assert [t["state"] for t in r.trace][-1] == "MANIPULABILITY"
    assert r.hand_index is not None and r.hand_index > 0
    ht = r.hand_index_trace
    assert ht[-1] == r.hand_index and np.all(np.diff(ht) >= 0)


def test_the_pka_refinement_runs_last_when_asked(cyl):
    cyl.v_range = cyl.side_band()
    try:
        r = plan_grasp_3d(cyl, Planner3DConfig(seed=1, hand=HandSpec(), refine="pka"))
    finally:
        cyl.v_range = None
    assert r.goal and r.trace[-1]["state"] == "PKA" and r.reach.reachable
    with pytest.raises(ValueError, match="refine must be"):
        plan_grasp_3d(cyl, Planner3DConfig(refine="both"))


def test_an_impossible_task_fails_but_returns_the_best_grasp():
    # three frictionless contacts can never be sufficient in 6-D (rank 3 at most)
    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("frictionless"),
                       hypercube(6))
    r = plan_grasp_3d(P, Planner3DConfig(seed=0, max_restarts=1))
    assert not r.goal and r.restarts == 1
    assert r.trace[-1]["event"] == "BUDGET_SPENT" and r.trace[-1]["next"] == "FAILED"
    assert np.isfinite(r.quality.residual2)


def test_a_failed_run_returns_a_palm_solved_for_its_own_contacts():
    # The run ends short of its goal (three frictionless contacts, 6-D task) with the best
    # contacts Contact Geometry moved to; the palm it returns must have each finger's tip
    # on its contact (the tip centre one tip radius out along the normal, within the IK
    # tolerance) and close clear. The palm of the start it kept them reachable from had, on
    # seed 1, a fingertip 2.4 mm off its moved contact.
    from graspsense.modeling.hand import IK_TOL, finger_base, finger_points
    from graspsense.planning.spatial.reach import closes_clear

    hand = HandSpec()
    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("frictionless"),
                       hypercube(6))
    r = plan_grasp_3d(P, Planner3DConfig(seed=1, max_restarts=1, hand=hand))
    assert not r.goal and r.reach is not None and r.reach.reachable
    for f, c in enumerate(r.reach.assignment):
        if c < 0:
            continue
        X = r.reach.X_OH @ finger_base(hand, f)
        tip = finger_points(hand, r.reach.joints[f])[-1] @ X[:3, :3].T + X[:3, 3]
        want = r.points[c] - hand.tip_radius * r.normals[c]
        assert np.linalg.norm(tip - want) <= IK_TOL
    assert closes_clear(hand, r.reach.X_OH, r.reach.assignment, r.points, r.normals,
                        r.reach.joints, P.triangles)


def test_a_failed_run_falls_back_to_the_next_contacts_the_hand_closes_on(monkeypatch):
    # The fallback's order by hand: the candidates are tried best first; the first whose
    # closing clears is returned with its own quality; when none clears, the best contacts
    # come back unreachable.
    import graspsense.planning.spatial.state_machine as sm
    from graspsense.planning.spatial.reach import Reach

    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("frictionless"),
                       hypercube(6))
    real = sm._Machine._closing_reach
    tried = []

    def refuse_first(self, uv, r, clearance=0.0):
        tried.append(uv.copy())
        got = real(self, uv, r, clearance)
        if len(tried) == 1:
            return Reach(False, got.X_OH, got.assignment, got.residuals, got.joints)
        return got

    monkeypatch.setattr(sm._Machine, "_closing_reach", refuse_first)
    cfg = Planner3DConfig(seed=0, max_restarts=1, hand=HandSpec())
    r = plan_grasp_3d(P, cfg)
    assert len(tried) == 2 and r.reach.reachable
    refuse_order = [x.copy() for x in tried]
    assert np.array_equal(r.uv, tried[1]) and not np.array_equal(tried[0], tried[1])
    assert r.quality.residual2 == pytest.approx(P.evaluate(tried[1]).residual2)
    def key(q):  # the machine's order: goal, then sufficient, then the smaller residual
        return (q.goal, q.sufficient, -q.residual2)

    assert key(P.evaluate(tried[0])) >= key(r.quality)  # the better went first

    def refuse_all(self, uv, r, clearance=0.0):
        got = real(self, uv, r, clearance)
        return Reach(False, got.X_OH, got.assignment, got.residuals, got.joints)

    monkeypatch.setattr(sm._Machine, "_closing_reach", refuse_all)
    r = plan_grasp_3d(P, cfg)
    assert not r.reach.reachable and np.array_equal(r.uv, tried[0])
    # without the fallback: the best contacts and the start's palm, nothing re-solved
    monkeypatch.setattr(sm._Machine, "_closing_reach", refuse_first)
    tried.clear()
    r = plan_grasp_3d(P, Planner3DConfig(seed=0, max_restarts=1, hand=HandSpec(),
                                         fallback=False))
    assert not tried and r.reach.reachable and np.array_equal(r.uv, refuse_order[0])
    with pytest.raises(ValueError, match="fallback must be true or false"):
        plan_grasp_3d(P, Planner3DConfig(fallback="no"))


def test_a_failed_run_falls_back_to_force_closure_before_contacts_without_it(monkeypatch):
    # Fifty times the unit hypercube is never covered, so the run ends short of its goal;
    # force closure does not depend on the magnitudes, so sufficient sets exist. With the
    # palms' own contacts all refused, the fallback must return a sufficient set drawn at
    # random (tried at a fresh palm search: no palm given), and must have tried every
    # sufficient palm candidate before any sample, and every sample before the palms'
    # insufficient contacts, each step closing clear and then grazing before the next.
    import graspsense.planning.spatial.state_machine as sm
    from graspsense.planning.spatial.reach import Reach
    from graspsense.planning.tasks import hypercube
    from graspsense.planning.wrench import ferrari_canny, sufficiency

    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.5),
                       hypercube(6, magnitude=50.0))
    P.v_range = P.side_band()
    real = sm._Machine._closing_reach
    tried = []  # (sufficient, from a palm)

    def palms_refused(self, uv, r, clearance=0.0):
        tried.append((bool(sufficiency(P.generators(uv), P.task).sufficient), r is not None))
        got = real(self, uv, r, clearance)
        if r is not None and got is not None:
            return Reach(False, got.X_OH, got.assignment, got.residuals, got.joints)
        return got

    monkeypatch.setattr(sm._Machine, "FALLBACK_SAMPLES", 40)  # fewer draws and tries:
    monkeypatch.setattr(sm._Machine, "FALLBACK_SAMPLE_TRIES", 3)  # the order is the same
    monkeypatch.setattr(sm._Machine, "_closing_reach", palms_refused)
    r = plan_grasp_3d(P, Planner3DConfig(seed=0, max_restarts=1, hand=HandSpec()))
    assert not r.goal and r.quality.sufficient and r.reach.reachable
    assert tried[-1] == (True, False)  # the last tried was a sample, and it closed
    first_sample = [palm for _, palm in tried].index(False)
    assert all(suff for suff, _ in tried[:first_sample])
    assert all(suff for suff, palm in tried if not palm)  # samples are all sufficient
    assert ferrari_canny(P.generators(r.uv), 1.0) > 0

    steps = []  # (step, round, pass): step 0 the palms' sufficient, 1 the samples (in
    # rounds of fresh draws), 2 the palms' others; pass 0 closing clear, 1 grazing
    rounds = []  # the sets each round of samples drew
    real_samples = sm._Machine._sufficient_samples

    def counted(self, rng):
        rounds.append(real_samples(self, rng))
        return rounds[-1]

    def all_refused(self, uv, r, clearance=0.0):
        suff = bool(sufficiency(P.generators(uv), P.task).sufficient)
        step = 0 if r is not None and suff else 1 if r is None else 2
        steps.append((step, len(rounds) if step == 1 else 0, int(clearance < 0)))
        got = real(self, uv, r, clearance)
        return None if got is None else Reach(False, got.X_OH, got.assignment,
                                              got.residuals, got.joints)

    monkeypatch.setattr(sm._Machine, "_closing_reach", all_refused)
    monkeypatch.setattr(sm._Machine, "_sufficient_samples", counted)
    r = plan_grasp_3d(P, Planner3DConfig(seed=0, max_restarts=1, hand=HandSpec()))
    assert not r.reach.reachable
    # each step closing clear and then grazing before the next: a palm's sufficient set
    # that closes only grazing is taken before any random set (here every palm's kept
    # contacts are sufficient, so there is no third step); every round of samples is
    # tried, each with sets of its own
    assert steps == sorted(steps)
    assert {(0, 0, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1)} <= set(steps)
    assert len(rounds) == sm._Machine.FALLBACK_ROUNDS
    assert {(1, k, p) for k in range(1, len(rounds) + 1) for p in (0, 1)} <= set(steps)
    drawn = [uv.tobytes() for sets in rounds for uv in sets]
    assert len(set(drawn)) == len(drawn)
    # the first round draws what the fallback drew before there were rounds: the
    # fallback's own generator, seeded [seed, 1]
    first = real_samples(sm._Machine(P, Planner3DConfig(seed=0, hand=HandSpec()), None),
                         np.random.default_rng([0, 1]))
    assert [uv.tobytes() for uv in first] == [uv.tobytes() for uv in rounds[0]]


def test_stage_steps_are_a_quarter_wavelength_but_never_below_the_final_sixteenth():
    # by hand: 1 / (4 min(M, N)), floored at 1/16
    assert stage_step((1, 1)) == 0.25
    assert stage_step((2, 2)) == 0.125
    assert stage_step((4, 4)) == 1 / 16
    assert stage_step((8, 8)) == 1 / 16
    assert stage_step((1, 8)) == 0.25


def test_the_first_stage_takes_steps_longer_than_the_final_stages(cyl):
    # from a one-sided start, the 1-harmonic stage may move a contact by up to a quarter
    # period per step, the final stage by at most 1/16: some step of the paths is longer
    # than 1/16 and none longer than 1/4 (in periods, u wrapping)
    start = np.array([[0.0, 0.5], [0.3, 0.5], [0.6, 0.5]])
    res = plan_grasp_3d(cyl, Planner3DConfig(use_pregrasp=False, stop_at_goal=False),
                        init=start)
    pu, pv = cyl.periods
    sizes = []
    for path in res.paths:
        d = np.diff(np.array(path), axis=0)
        du = (d[:, 0] + pu / 2) % pu - pu / 2
        sizes += np.maximum(np.abs(du) / pu, np.abs(d[:, 1]) / pv).tolist()
    assert 1 / 16 + 1e-9 < max(sizes) <= 0.25 + 1e-9
    assert res.goal


def test_a_start_already_sufficient_is_returned_as_it_is(cyl):
    # three contacts 120 degrees apart at mid-height on a cylinder with friction 0.8 are
    # force closure already: the machine stops at once, without moving a contact
    start = np.c_[np.radians([0.0, 120.0, 240.0]), np.full(3, 0.5)]
    assert cyl.goal(start)
    res = plan_grasp_3d(cyl, Planner3DConfig(use_pregrasp=False), init=start)
    assert res.goal and res.steps == 0
    np.testing.assert_allclose(res.uv, cyl.wrap(start))
    assert [t["event"] for t in res.trace] == ["START", "GOAL_REACHED"]


def test_validation(cyl):
    with pytest.raises(ValueError, match="stage_tol must be > 0"):
        plan_grasp_3d(cyl, Planner3DConfig(stage_tol=0.0))
    with pytest.raises(ValueError, match="at least 2 contacts"):
        plan_grasp_3d(cyl, Planner3DConfig(n_contacts=1))
    with pytest.raises(ValueError, match="expected 3"):
        plan_grasp_3d(cyl, Planner3DConfig(), init=[[0, 0.5]])
