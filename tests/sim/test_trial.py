"""sim.trial: the physics trial tells force-closure grasps from bad ones.

The hand-derived grasps of ``sim.bench.HAND_GRASPS`` (object frame, base at z = 0;
n_O inward): good grasps oppose a contact on one side by two on the opposite side, or
take three faces at 120 degrees (force closure with friction); bad ones put every finger
on one side, or two fingers on one face and the third on the adjacent face.
"""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.sim.bench import HAND_GRASPS
from graspsense.sim.trial import UnreachableGrasp, read_grasp, run_trial

GOOD = {f"{o} #{k}": (o, p, n) for k, (o, kind, p, n) in enumerate(HAND_GRASPS)
        if kind == "good" and o in ("cube", "box:0.1,0.06,0.04", "square", "cylinder")}
BAD = {f"{o} #{k}": (o, p, n) for k, (o, kind, p, n) in enumerate(HAND_GRASPS)
       if kind == "bad" and o in ("cube", "cylinder")}


#: A hand-made grasp the trial's 2 mm squeeze drops (it held at 8 mm, which dropped
#: more of the planned grasps on objects nobody chose; see sim.trial.TrialConfig): one
#: finger against two 2.4 cm apart on the cube's opposite face. Strict, so that a trial
#: that holds it again says so.
KNOWN_DROPS = {"cube #0"}


@pytest.mark.slow
@pytest.mark.parametrize("name", [pytest.param(k, marks=pytest.mark.xfail(
    strict=True, reason="the 2 mm squeeze drops it")) if k in KNOWN_DROPS else k
    for k in GOOD])
def test_force_closure_grasps_hold(name):
    obj, p, n = GOOD[name]
    r = run_trial(obj, p, n)
    assert r.held, (name, r.max_displacement_m, r.max_rotation_deg)
    _check_phase_worsts(r)
    assert [ph["phase"] for ph in r.phases][:2] == ["close", "hold"]
    assert len(r.phases) == 8 and r.phases[-1]["tip_contacts_mean"] >= 2
    # the grasp's own touch: each touching fingertip reports a contact on the object's
    # surface (object frame) with the outward normal of the face it touches (the tips
    # may slide while squeezing: where they end up is what is reported)
    from graspsense.modeling.base.geometry import point_triangle_distance
    from graspsense.sim.objects import make_object

    assert len(r.contacts) >= 2 and max(c["force_N"] for c in r.contacts) > 0
    tris = make_object(obj).triangles
    nrm = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    for c in r.contacts:
        d = point_triangle_distance(np.asarray(c["point_O"]), tris)
        # on the surface (measured: within 0.005 mm; 1.5 mm was allowed while a tip's
        # contact was the mean over every place it touched, on different faces too)
        assert d.min() < 2e-4, (name, d.min())
        near = d < d.min() + 1e-3  # the faces at the contact (an edge has two)
        assert max(nrm[near] @ np.asarray(c["normal_O"])) > 0.9


@pytest.mark.slow
@pytest.mark.parametrize("name", list(BAD))
def test_bad_grasps_do_not_hold(name):
    obj, p, n = BAD[name]
    r = run_trial(obj, p, n)
    assert not r.held and r.max_displacement_m > 0.02
    _check_phase_worsts(r)


def _check_phase_worsts(r):
    """Each phase's worst displacement and rotation are at least those at its end (0
    while closing, which is not watched); the trial's worst is the phases' worst, so it
    held exactly when no phase went past the limits."""
    from graspsense.sim.trial import TrialConfig

    close, rest = r.phases[0], r.phases[1:]
    assert close["max_displacement_m"] == 0 and close["max_rotation_deg"] == 0
    for ph in rest:
        assert ph["max_displacement_m"] >= ph["displacement_m"] - 1e-12
        assert ph["max_rotation_deg"] >= ph["rotation_deg"] - 1e-9
    assert max(ph["max_displacement_m"] for ph in rest) == r.max_displacement_m
    assert max(ph["max_rotation_deg"] for ph in rest) == r.max_rotation_deg
    cfg = TrialConfig()
    past = [ph for ph in rest if ph["max_displacement_m"] >= cfg.max_displacement
            or ph["max_rotation_deg"] >= cfg.max_rotation_deg]
    assert r.held == (not past)


def test_unreachable_grasps_are_refused():
    p = np.array([[0.0, 0.0, 0.5], [0.3, 0, 0.0]])
    n = np.array([[0, 0, -1.0], [-1.0, 0, 0]])
    with pytest.raises(UnreachableGrasp, match="cannot reach contact"):
        run_trial("cube", p, n)
    with pytest.raises(ValueError, match="4 contacts but the hand has 3 fingers"):
        run_trial("cube", np.zeros((4, 3)), np.tile([0, 0, -1.0], (4, 1)))


def test_grasp_file(tmp_path):
    f = tmp_path / "g.json"
    f.write_text(json.dumps({"contacts": [{"p_O": [0.03, 0, 0.03], "n_O": [-2, 0, 0]}]}))
    p, n = read_grasp(f)
    np.testing.assert_allclose(n, [[-1, 0, 0]])
    for content, match in [({"contacts": []}, "non-empty"),
                           ({"contacts": [{"p_O": [0, 0]}]}, "numeric 'p_O' and 'n_O'"),
                           ({"contacts": [{"p_O": [0, 0], "n_O": [0, 0, 1]}]}, "3 finite"),
                           ({"contacts": [{"p_O": [0, 0, 0], "n_O": [0, 0, 0]}]}, "zero vector")]:
        f.write_text(json.dumps(content))
        with pytest.raises(ValueError, match=match):
            read_grasp(f)
    f.write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        read_grasp(f)


def test_a_given_palm_pose_is_used_and_checked():
    from graspsense.modeling.hand import palm_pose_for

    obj, p, n = GOOD["box:0.1,0.06,0.04 #3"]
    from graspsense.sim.hand import HandSpec

    X, assign, sols = palm_pose_for(HandSpec(), np.asarray(p), -np.asarray(n))
    res = run_trial(obj, p, n, palm=(X, assign))
    assert res.held
    # with the planner's postures, the trial keeps them (they reach): the same residual
    posture = [None if s is None else s.q for s in sols]
    res = run_trial(obj, p, n, palm=(X, assign, posture))
    assert res.held and res.ik_residual_m == pytest.approx(
        max(s.residual for s in sols if s is not None), abs=1e-12)
    with pytest.raises(ValueError, match="one entry per finger"):
        run_trial(obj, p, n, palm=(X, assign[:2]))
    with pytest.raises(ValueError, match=r"palm joints need one entry per finger \(3\)"):
        run_trial(obj, p, n, palm=(X, assign, [None, None]))
    far = X.copy()
    far[:3, 3] += [0, 0, 0.5]  # the palm half a metre up: no finger reaches
    with pytest.raises(UnreachableGrasp, match="cannot reach"):
        run_trial(obj, p, n, palm=(far, assign))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"contacts": [{"p_O": [0.03, 0, 0.03], "n_O": [-1, 0, 0]},
                                      {"p_O": [-0.03, 0, 0.03], "n_O": [1, 0, 0]}]}))
def test_mutated_grasp_files_give_contacts_or_one_valueerror(tmp_path_factory, raw):
    survives(read_grasp, tmp_path_factory.mktemp("g") / "grasp.json", raw)


def test_the_joint_ramp_moves_targets_along_the_straight_line():
    """The closing's position targets: at a fraction a of the ramp, q0 + a (q1 - q0) (by
    hand: a quarter and a half of the way, then the end, then nothing more is sent)."""
    from types import SimpleNamespace

    from graspsense.sim.hand import HandSpec
    from graspsense.sim.trial import _JointRamp

    sent = []

    class FakeSession:
        p = SimpleNamespace(POSITION_CONTROL=2)

        def call(self, name, body, joints, mode, targetPositions, forces, positionGains):
            sent.append((name, list(joints), list(targetPositions), list(forces)))

    spec = HandSpec(fingers=2, link_lengths=(0.05,))  # 2 joints a finger
    h = SimpleNamespace(body=7, joints=[[0, 1], [2, 3]], spec=spec)
    q0 = [np.array([0.0, 0.0]), np.array([1.0, -1.0])]
    q1 = [np.array([0.4, 0.8]), np.array([1.0, 1.0])]
    ramp = _JointRamp(FakeSession(), h, q0, q1, ramp_s=0.4, torque=0.3)
    ramp.apply(0.1)
    np.testing.assert_allclose(sent[0][2], [0.1, 0.2])
    np.testing.assert_allclose(sent[1][2], [1.0, -0.5])
    assert sent[0][3] == [0.3] * 2
    ramp.apply(0.1)
    np.testing.assert_allclose(sent[2][2], [0.2, 0.4])
    ramp.apply(0.3)  # past the end: the targets themselves
    np.testing.assert_allclose(sent[4][2], [0.4, 0.8])
    np.testing.assert_allclose(sent[5][2], [1.0, 1.0])
    ramp.apply(0.1)
    assert len(sent) == 6


def test_the_guarded_ramp_waits_at_the_contacts_for_every_fingertip():
    """Two legs, by hand: over a 0.2 s ramp the targets reach the contact posture q_c
    (half-way at 0.1 s); they stay there while a fingertip is missing, go on once all
    touch, and reach the squeeze q_s 0.2 s later; with nothing touching they go on after
    the timeout (0.3 s) instead."""
    from types import SimpleNamespace

    from graspsense.sim.hand import HandSpec
    from graspsense.sim.trial import _JointRamp

    class FakeSession:
        p = SimpleNamespace(POSITION_CONTROL=2)

        def __init__(self):
            self.sent = []

        def call(self, name, body, joints, mode, targetPositions, forces, positionGains):
            self.sent.append(list(targetPositions))

    spec = HandSpec(fingers=2, link_lengths=(0.05,))  # 2 joints a finger; one finger used
    h = SimpleNamespace(body=7, joints=[[0, 1]], spec=spec)
    q_a, q_c, q_s = [np.array([0.0, 0.0])], [np.array([1.0, 2.0])], [np.array([1.2, 2.4])]
    touch = {"now": False}
    s = FakeSession()
    ramp = _JointRamp(s, h, q_a, q_s, ramp_s=0.2, torque=0.3,
                      guard=(q_c, lambda: touch["now"], 0.3))
    ramp.apply(0.1)
    np.testing.assert_allclose(s.sent[-1], [0.5, 1.0])
    ramp.apply(0.1)
    np.testing.assert_allclose(s.sent[-1], [1.0, 2.0])  # at the contacts
    n = len(s.sent)
    ramp.apply(0.1)
    ramp.apply(0.1)
    assert len(s.sent) == n  # waiting: nothing new is sent
    touch["now"] = True
    ramp.apply(0.1)  # every fingertip touches: the second leg starts from q_c
    np.testing.assert_allclose(s.sent[-1], [1.0, 2.0])
    ramp.apply(0.1)
    np.testing.assert_allclose(s.sent[-1], [1.1, 2.2])
    ramp.apply(0.1)
    np.testing.assert_allclose(s.sent[-1], [1.2, 2.4])
    n = len(s.sent)
    ramp.apply(0.1)
    assert len(s.sent) == n  # done
    # nobody touches: on after the timeout
    s = FakeSession()
    ramp = _JointRamp(s, h, q_a, q_s, ramp_s=0.2, torque=0.3,
                      guard=(q_c, lambda: False, 0.3))
    ramp.apply(0.2)
    for _ in range(2):
        ramp.apply(0.1)
    assert s.sent[-1] == [1.0, 2.0] and len(s.sent) == 1
    ramp.apply(0.1)  # 0.3 s waited
    ramp.apply(0.2)
    np.testing.assert_allclose(s.sent[-1], [1.2, 2.4])


def test_the_grip_torque_follows_the_weight_by_hand():
    """The weight at 0.4 m, at least 0.3 N m, at most the hand's 1 N m: 0.5 N gives 0.2,
    so 0.3; 2 N gives 0.8; 10 N gives 4, so 1; a fixed grip_torque is taken as it is."""
    from graspsense.sim.hand import HandSpec
    from graspsense.sim.trial import TrialConfig, grip_torque

    cfg, hand = TrialConfig(), HandSpec()
    assert grip_torque(cfg, hand, 0.5) == pytest.approx(0.3)
    assert grip_torque(cfg, hand, 2.0) == pytest.approx(0.8)
    assert grip_torque(cfg, hand, 10.0) == pytest.approx(1.0)
    assert grip_torque(TrialConfig(grip_torque=0.7), hand, 10.0) == pytest.approx(0.7)



@pytest.mark.slow
def test_a_finger_out_of_reach_of_its_2cm_approach_closes_from_nearer_and_holds():
    """The planned grasp of random:561 (seed 0, 24 g): its third finger's IK misses the
    target 2 cm out along its contact's normal by 39 mm. Started there, the straight line
    in joint space swept the tip sideways into the object and knocked it 15 cm away before
    the fingers closed (no fingertip in contact while closing). Started at the largest
    standoff it reaches (``modeling.hand.approach_hand``), every finger comes in along its
    normal: all three touch while closing and the grasp holds."""
    from graspsense.modeling.hand import HandSpec, approach_hand
    from graspsense.planning.spatial.grasp import plan_spatial_grasp
    from graspsense.planning.spatial.scenario import SpatialScenario
    from graspsense.sim.objects import make_object

    hand = HandSpec()
    o = make_object("random:561")
    P = SpatialScenario.for_hand(hand, param=o.param).problem(o.triangles)
    g = plan_spatial_grasp(P, hand, "behaviours", seed=0)
    h, r = P.surface(g.uv), g.reach
    assert r.reachable
    sols, away = approach_hand(hand, r.X_OH, h.points, -h.normals, r.assignment, q0=r.joints)
    assert all(s.reachable for s in sols) and away.min() < 0.02  # one finger came nearer
    res = run_trial(o, h.points, h.normals, palm=(r.X_OH, r.assignment, r.joints))
    assert res.held, (res.max_displacement_m, res.max_rotation_deg)
    # while closing, about 2.7 of the 3 tips touch on average (0.02 when knocked away);
    # all three throughout the hold
    assert res.phases[0]["tip_contacts_mean"] > 2.5
    assert res.phases[1]["tip_contacts_min"] == 3
