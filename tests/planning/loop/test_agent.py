"""planning.loop.agent: the exploration loop and its touch policies, against a fake world
(the true box as the surface a probe meets, a trial that records the grasp)."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.perception.dataset.touches import Touch
from graspsense.planning.loop.agent import AgentConfig, Observation, explore_loop
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.tasks import parse_task

BOX = box_mesh((0.1, 0.06, 0.04))  # base at z = 0


class FakeWorld:
    """The true box; probes cast exactly onto it; every trial holds."""

    def __init__(self, uncertainty=5e-3, model=None):
        self.model = model if model is not None else PatchModel(BOX, uncertainty)
        self.truth = SpatialProblem(BOX, ContactModel3D(), parse_task("hypercube", dim=6),
                                    grid=(8, 4), harmonics=(1, 1))
        self.probes, self.grasps = [], []

    def sense(self):
        return Observation(self.model.copy() if self.model is not None else None)

    def probe(self, k, origin, toward, reason):
        d = (toward - origin) / np.linalg.norm(toward - origin)
        th, tri = self.truth.cast_rays(np.r_[origin, d][None])
        self.probes.append((origin, toward, reason))
        if tri[0] < 0:
            return Touch(float(k), origin, d, False, None, None, 0.0, reason)
        return Touch(float(k), origin, d, True, origin + th[0] * d,
                     self.truth.outward[tri[0]], 1.0, reason)

    def execute(self, k, points, normals_in, X_WH, assignment, next_touch=0, joints=None):
        self.grasps.append(points)
        return {"held": True, "sent": True}, []


class ListRecorder:
    def __init__(self):
        self.models, self.touches, self.plans, self.trials, self.steps = [], [], [], [], []

    def model(self, k, patches, force):
        self.models.append((k, patches.uncertainty.copy(), force.F.copy()))

    def touch(self, k, touch, update):
        self.touches.append((k, touch, update))

    def plan(self, r, plan, summary):
        self.plans.append(summary)

    def trial(self, k, trial):
        self.trials.append(trial)

    def step(self, entry):
        self.steps.append(entry)


@pytest.mark.parametrize("kw, match", [
    ({"policy": "nearest"}, "unknown policy"),
    ({"touches": -1}, r"touches: expected a whole number in \[0, 1000\], got -1"),
    ({"trials": 0}, r"trials: expected a whole number in \[1, 20\]"),
    ({"trust": 0.0}, r"trust \(m\): expected a number in \[1e-06, 1\], got 0"),
    ({"fingers": 1}, r"fingers: expected a whole number in \[2, 5\], got 1"),
    ({"param": "cylindrical"}, "param must be prism or spherical"),
    # what a replayed run.json may hold: the fuzzing issue's cases
    ({"fingers": 100}, r"fingers: expected a whole number in \[2, 5\], got 100"),
    ({"touches": "8"}, "touches: expected a whole number, got str"),
    ({"touches": True}, "touches: expected a whole number, got bool"),
    ({"mu": float("nan")}, "mu: expected a finite number"),
    ({"task": ["hypercube"]}, "task: expected a string, got list"),
    ({"contact": None}, "contact must be frictionless, friction or soft"),
    ({"policy": {"a": 1}}, "unknown policy"),
    ({"touch_all": "yes"}, "touch_all must be true or false, got 'yes'"),
    ({"contours": 1}, "contours must be true or false, got '1'"),
    ({"fallback": "no"}, "fallback must be true or false, got 'no'"),
    ({"trusted_first": 0}, "trusted_first must be true or false, got '0'"),
    ({"known_surface": -0.001}, r"known_surface \(m\): expected a number in \[0, 10\]"),
    ({"touch_floor": -0.001}, r"touch_floor \(m\): expected a number in \[0, 1\]"),
    ({"touch_floor": "1"}, r"touch_floor \(m\): expected a number, got str"),
])
def test_config_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        AgentConfig(**kw).check()


def test_a_certain_model_is_trusted_without_touch():
    w = FakeWorld(uncertainty=5e-4)
    rec = ListRecorder()
    r = explore_loop(w, AgentConfig(touches=5), rec)
    assert r.trusted and r.held and r.probes_used == 0 and r.touches_to_hold == 0
    assert [s["kind"] for s in r.steps] == ["sense", "plan", "trial"]
    assert len(w.grasps) == 1 and rec.models[0][0] == 0
    assert r.plan.goal


def test_touch_all_spends_the_whole_budget_on_a_model_it_already_trusts():
    # the model the plain loop trusts without a touch (the test above): with touch_all
    # every probe of the budget goes, and the loop says why it stopped
    r = explore_loop(FakeWorld(uncertainty=5e-4), AgentConfig(touches=3, touch_all=True))
    assert r.trusted and r.probes_used == 3 and r.stop_reason == "budget_spent"
    plain = explore_loop(FakeWorld(uncertainty=5e-4), AgentConfig(touches=3))
    assert plain.probes_used == 0 and plain.stop_reason == "trusted"
    short = explore_loop(FakeWorld(uncertainty=5e-3), AgentConfig(touches=0))
    assert short.stop_reason == "budget" and not short.trusted


def test_a_plan_is_trusted_below_the_trust_level_and_touched_above_it():
    # every patch of the box 2 mm uncertain: under the default trust (2.5 mm, the prism
    # of a face vision saw well) the first plan goes to its trial untouched; with the
    # trust at 1 mm the task policy touches its contacts, which are above its 1 mm floor
    assert AgentConfig().trust == 2.5e-3 and AgentConfig().touch_floor == 1e-3
    r = explore_loop(FakeWorld(uncertainty=2e-3), AgentConfig(touches=4))
    assert r.trusted and r.probes_used == 0 and r.touches_to_hold == 0
    w = FakeWorld(uncertainty=2e-3)
    strict = explore_loop(w, AgentConfig(touches=4, trust=1e-3))
    assert strict.probes_used >= 1 and w.probes[0][2].startswith("task: contact")
    assert strict.trusted and strict.touches_to_hold == strict.probes_used


def test_task_policy_touches_the_planned_contacts_until_trusted():
    w = FakeWorld(uncertainty=5e-3)
    rec = ListRecorder()
    cfg = AgentConfig(touches=8, policy="task")
    r = explore_loop(w, cfg, rec)
    assert r.trusted and r.held
    assert 1 <= r.probes_used <= 8
    first_plan = rec.plans[0]
    # the first touch goes to a planned contact of the first plan, along its normal
    origin, target, reason = w.probes[0]
    assert reason.startswith("task: contact")
    assert min(np.linalg.norm(np.asarray(first_plan["points"]) - target, axis=1)) < 1e-12
    # the model after each touch: one more step each, and the touched patches shrank to
    # the probe's noise; the trusted contacts sit on them
    assert [k for k, _, _ in rec.models] == list(range(r.probes_used + 1))
    assert all(u <= cfg.trust for u in rec.plans[-1]["uncertainty_m"])
    # the local estimate took every touch (modeling.spatial.surface_estimate)
    assert all(t[2].kind == "local" for t in rec.touches)


def test_the_literal_rules_reposition_the_touched_patches():
    w = FakeWorld(uncertainty=5e-3)
    rec = ListRecorder()
    r = explore_loop(w, AgentConfig(touches=8, policy="task", touch_rules="literal"), rec)
    assert r.trusted and r.held
    assert all(t[2].kind == "reposition" for t in rec.touches)
    with pytest.raises(ValueError, match="unknown touch rules 'exact'; expected one of "
                                         "local, literal"):
        AgentConfig(touch_rules="exact").check()


def test_no_budget_executes_the_untrusted_best_plan():
    w = FakeWorld(uncertainty=5e-3)
    r = explore_loop(w, AgentConfig(touches=0))
    assert not r.trusted and r.probes_used == 0 and r.held
    assert len(w.grasps) == 1


def test_a_plan_short_of_its_goal_is_sent_as_the_fallback_or_not_at_all():
    # two frictionless fingertips can press only along their two normals: no such grasp
    # resists a torque about the line through both contacts, so the hypercube task is out
    # of reach on any model (no plan is a goal). With the fallback the loop plans once
    # more and sends the best contacts the hand closes on; without it nothing is sent.
    cfg = {"touches": 0, "contact": "frictionless", "fingers": 2, "trusted_first": False}
    w = FakeWorld(uncertainty=5e-4)
    rec = ListRecorder()
    r = explore_loop(w, AgentConfig(**cfg), rec)
    assert not r.plan.goal and len(w.grasps) == 1 and r.held
    assert rec.trials[0]["goal"] is False
    plans = [s for s in r.steps if s["kind"] == "plan"]
    assert [s.get("fallback", False) for s in plans] == [False, True]
    assert plans[-1]["why"] == "fallback for trial 0" and plans[-1]["reachable"]
    # no goal to stop at: each round spends its restarts, the fallback's four times as many
    assert [s["restarts"] for s in plans] == [4, 16]
    w = FakeWorld(uncertainty=5e-4)
    r = explore_loop(w, AgentConfig(**cfg, fallback=False))
    assert not r.held and w.grasps == []
    assert r.trials == [{"held": False, "sent": False,
                         "reason": "no reachable sufficient grasp on the model"}]
    assert [s["kind"] for s in r.steps] == ["sense", "plan", "trial"]


def test_a_world_with_no_surface_is_an_error():
    w = FakeWorld()
    w.model = None
    with pytest.raises(ValueError, match="no surface to plan on"):
        explore_loop(w, AgentConfig())


class MissWorld(FakeWorld):
    """Every probe reports a miss after ``travel`` m of free space."""

    def __init__(self, travel):
        super().__init__(uncertainty=5e-3)
        self.travel = travel

    def probe(self, k, origin, toward, reason):
        d = (toward - origin) / np.linalg.norm(toward - origin)
        self.probes.append((origin, toward, reason))
        return Touch(float(k), origin, d, False, None, None, 0.0, reason, self.travel)


@pytest.mark.parametrize("travel, carved", [(0.06, True), (0.03, False), (None, False)])
def test_a_miss_carves_what_the_probe_passed_through(travel, carved):
    # the probe starts 5 cm out along the normal: 6 cm of free travel passes the target
    # patch (carve it), 3 cm stops short of it, an unknown travel carves nothing
    w = MissWorld(travel)
    rec = ListRecorder()
    explore_loop(w, AgentConfig(touches=1), rec)
    _, touch, upd = rec.touches[0]
    assert upd.kind == "carve" and not touch.hit
    first_plan = rec.plans[0]
    target = w.probes[0][1]
    j = int(np.argmin(np.linalg.norm(np.asarray(first_plan["points"]) - target, axis=1)))
    pid = first_plan["patch_ids"][j]
    assert (pid in upd.removed) == carved
    assert (len(upd.removed) > 0) == carved


def _faces_uncertain(axis: int, mm: float = 20.0) -> PatchModel:
    """The box with its two faces across ``axis`` uncertain by ``mm``, the rest 0.5 mm."""
    from graspsense.modeling.base.geometry import triangle_normals

    n = triangle_normals(BOX)
    return PatchModel(BOX, np.where(np.abs(n[:, axis]) > 0.9, mm * 1e-3, 5e-4))


def test_a_trial_is_planned_again_on_the_surface_the_model_knows():
    # the end faces (across x) uncertain by 20 mm: the first plan puts a contact there
    # (the box's best grasp squeezes its length), so before the trial the loop plans once
    # more with every contact where the model is known within the fingertip's 8 mm, finds
    # a reachable goal off the end faces, and sends that plan
    # (the trusted surface not tried first, which would find that plan before any touch:
    # the test below)
    w = FakeWorld(model=_faces_uncertain(0))
    rec = ListRecorder()
    r = explore_loop(w, AgentConfig(touches=0, trusted_first=False), rec)
    plans = [s for s in r.steps if s["kind"] == "plan"]
    assert max(plans[0]["uncertainty_m"]) == pytest.approx(0.02)
    assert plans[-1]["why"] == "trial 0 on the surface known within 8 mm"
    assert plans[-1]["goal"] and plans[-1]["reachable"] and not plans[-1]["resumed"]
    assert max(plans[-1]["uncertainty_m"]) <= 0.008
    np.testing.assert_allclose(w.grasps[0], plans[-1]["points"])  # the plan sent
    assert rec.plans[-1] == {k: v for k, v in plans[-1].items()
                             if k not in ("kind", "round", "why", "resumed", "step")}
    # off (0), the first plan is sent as it was
    w0 = FakeWorld(model=_faces_uncertain(0))
    r0 = explore_loop(w0, AgentConfig(touches=0, known_surface=0.0, trusted_first=False))
    assert [s["why"] for s in r0.steps if s["kind"] == "plan"] == ["start"]
    np.testing.assert_allclose(w0.grasps[0], plans[0]["points"])


def test_a_plan_stays_when_the_known_surface_has_no_reachable_goal():
    # the long faces (across y) uncertain: on the ends and the top alone there is no
    # reachable goal, so the plan stays and the search is logged, not recorded as a plan;
    # all of it uncertain: no start at all on the known surface
    for model, detail in ((_faces_uncertain(1), {"goal"}), (PatchModel(BOX, 0.02), {"start"})):
        w = FakeWorld(model=model)
        rec = ListRecorder()
        r = explore_loop(w, AgentConfig(touches=0, trusted_first=False), rec)
        kinds = [s["kind"] for s in r.steps]
        assert kinds == ["sense", "plan", "known_surface", "trial"]
        ks = r.steps[2]
        assert ks["taken"] is False and detail <= set(ks)
        assert len(rec.plans) == 1 and r.held
        np.testing.assert_allclose(w.grasps[0], rec.plans[0]["points"])
    assert ks["start"] is False


def test_the_surface_the_model_trusts_is_tried_before_any_touch():
    # the end faces 20 mm uncertain, the rest 0.5 mm: the first plan squeezes the box's
    # length, on the end faces; before touching, the loop plans once more with every
    # contact where the model is within the trust level (2.5 mm), finds a reachable goal
    # on the long faces, trusts it and sends it with no probe. Not tried first (off), the
    # task policy touches the end faces' contact
    w = FakeWorld(model=_faces_uncertain(0))
    r = explore_loop(w, AgentConfig(touches=4))
    plans = [s for s in r.steps if s["kind"] == "plan"]
    assert max(plans[0]["uncertainty_m"]) == pytest.approx(0.02)
    assert [p["why"] for p in plans] == ["start", "on the surface trusted within 2.5 mm"]
    assert r.trusted and r.stop_reason == "trusted" and r.probes_used == 0 and r.held
    assert max(plans[-1]["uncertainty_m"]) <= 2.5e-3 and w.probes == []
    np.testing.assert_allclose(w.grasps[0], plans[-1]["points"])
    w = FakeWorld(model=_faces_uncertain(0))
    r = explore_loop(w, AgentConfig(touches=4, trusted_first=False))
    assert r.probes_used >= 1 and w.probes[0][2].startswith("task: contact")
    # a run that spends its whole budget (touch_all) touches first as well
    w = FakeWorld(model=_faces_uncertain(0))
    r = explore_loop(w, AgentConfig(touches=1, touch_all=True))
    assert r.probes_used == 1 and r.steps[2]["kind"] == "touch"
    assert not any(s.get("why", "").startswith("on the surface trusted") for s in r.steps)


class SlipWorld(FakeWorld):
    """The true box with a certain model; the first trial slips (its fingertips' contacts
    are not reported), every later one holds."""

    def execute(self, k, points, normals_in, X_WH, assignment, next_touch=0, joints=None):
        self.grasps.append(np.array(points))
        return {"held": len(self.grasps) > 1, "sent": True}, []


def test_a_grasp_that_slipped_is_not_sent_again():
    # On a certain model (0.5 mm everywhere) the first plan is trusted and sent, and
    # slips. Re-planned from its contacts on a model nothing changed, the planner comes
    # back to them (planned from fresh starts it comes back within 3 mm too: the box's
    # best grasp); so before the second trial it plans with every contact more than a
    # fingertip's 8 mm from each of the first grasp's, and sends that grasp.
    from graspsense.planning.loop.agent import same_contacts

    w = SlipWorld(uncertainty=5e-4)
    r = explore_loop(w, AgentConfig(touches=0, trials=2))
    plans = [s for s in r.steps if s["kind"] == "plan"]
    assert [s["why"] for s in plans] == [
        "start", "after trial 0",
        "trial 1 elsewhere: the grasp of a trial that did not hold came back"]
    assert same_contacts(plans[1]["points"], w.grasps[0], 1e-3)  # came back
    assert len(w.grasps) == 2 and r.held and plans[2]["reachable"]
    np.testing.assert_allclose(w.grasps[1], plans[2]["points"])
    gap = np.linalg.norm(w.grasps[1][:, None] - w.grasps[0][None], axis=2).min(axis=1)
    assert gap.min() > 0.008  # every contact away from every contact that slipped
    # with one trial there is no second grasp to move
    w = SlipWorld(uncertainty=5e-4)
    r = explore_loop(w, AgentConfig(touches=0, trials=1))
    assert len(w.grasps) == 1 and not r.held
    assert not any("elsewhere" in s.get("why", "") for s in r.steps)


def test_same_contacts_by_hand():
    from graspsense.planning.loop.agent import same_contacts

    a = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0]])
    # the same points in another order, each moved 7 mm: one grasp within 8 mm
    b = a[[2, 0, 1]] + np.array([0.007, 0.0, 0.0])
    assert same_contacts(a, b, 0.008) and not same_contacts(a, b, 0.006)
    # two of b on one of a's: a's third point (0, 5 cm) is 5 cm from every point of c
    c = np.array([[0.0, 0.0, 0.0], [0.001, 0.0, 0.0], [0.05, 0.0, 0.0]])
    assert not same_contacts(a, c, 0.008)
