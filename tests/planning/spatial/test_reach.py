"""planning.spatial.reach: the hand's reach as contact ranges."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec
from graspsense.planning.spatial.reach import FingerReach, reach


def _ring(z, degrees, r=0.04):
    a = np.radians(degrees)
    return np.c_[r * np.cos(a), r * np.sin(a), np.full(len(a), z)], \
        -np.c_[np.cos(a), np.sin(a), np.zeros(len(a))]


def test_contacts_under_the_fingers_are_reachable_and_far_off_ones_are_not():
    # a 4 cm radius ring under a palm of radius 5 cm: each finger reaches almost straight
    # down, so it barely swings sideways: 120 degrees apart reaches, 10 degrees off not
    p, n = _ring(0.03, [17, 137, 257])
    r = reach(p, n)
    assert r.reachable and r.worst_residual < 1e-6
    assert sorted(r.assignment.tolist()) == [0, 1, 2]
    p2, n2 = _ring(0.03, [17, 147, 247])
    bad = reach(p2, n2)
    assert not bad.reachable and bad.worst_residual > 1e-3


def test_finger_reach_keeps_contacts_where_their_finger_reaches():
    hand = HandSpec()
    p, n = _ring(0.03, [0, 120, 240])
    r = reach(p, n, hand)
    fr = FingerReach(hand, r)
    for j in range(3):
        assert fr(j, p[j:j + 1], n[j:j + 1])[0]
    # a small move along the surface stays reachable; the far side of the object does not
    q, m = _ring(0.032, [2])
    assert fr(0, q, m)[0]
    far, fm = _ring(0.03, [180])
    assert not fr(0, far, fm)[0]
    assert not fr(7, p[:1], n[:1])[0]  # no finger holds contact 7


def test_the_state_machine_keeps_its_contacts_within_the_reach_it_tests():
    """A development object on which the finger-reach test once answered by history: it
    warm-started each finger's IK from its last answer, the behaviours asked about trials
    they then refused, and the state machine found a contact it had kept out of reach
    (an internal error). Now each answer starts from the palm's solve, and the planner
    ends with a reachable grasp."""
    from graspsense.planning.spatial.grasp import plan_spatial_grasp
    from graspsense.planning.spatial.scenario import SpatialScenario
    from graspsense.sim.objects import make_object

    hand = HandSpec()
    o = make_object("random:949")
    P = SpatialScenario.for_hand(hand, param=o.param).problem(o.triangles)
    g = plan_spatial_grasp(P, hand, "behaviours", seed=1)
    assert g.reach is not None and g.reach.reachable


def _cylinder_sides(radius=0.04, height=0.06, n=48):
    """A closed cylinder's triangles (object frame, base at z = 0)."""
    from graspsense.modeling.meshes import prism_mesh
    from graspsense.modeling.planar.contours import PolygonContour

    a = 2 * np.pi * np.arange(n) / n
    return prism_mesh(PolygonContour(np.c_[np.cos(a), np.sin(a)] * radius), 1.0, height)


def _wall_before(p, out, distance):
    """A square wall (two triangles, 4 cm a side) ``distance`` (m) out from the point ``p``
    (3,) along the unit outward normal ``out`` (3,), facing it."""
    side = np.cross(out, [0, 0, 1.0])
    centre = p + distance * out
    c = [centre + s * 0.02 * side + t * np.array([0, 0, 0.02])
         for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]])


def test_closing_is_clear_on_an_open_side_and_blocked_by_the_table_or_a_wall():
    """Three contacts half-way up a cylinder's side close clear of it and of the table;
    the same contacts 2 mm above the table do not (the tip sphere, 8 mm in radius, sits
    6 mm below the table top); and a wall 1 cm outside one contact stops its finger
    (the tip starts 2.8 cm out along the normal, on the far side of the wall)."""
    from graspsense.planning.spatial.reach import closing_clearance

    hand = HandSpec()
    tris = _cylinder_sides()
    p, n = _ring(0.03, [17, 137, 257])
    r = reach(p, n, hand, triangles=tris)
    assert r.reachable
    c = closing_clearance(hand, r.X_OH, r.assignment, p, n, r.joints, tris)
    assert np.all(c > 0) and np.isfinite(c).all()
    low, nl = _ring(0.002, [17, 137, 257])
    r_low = reach(low, nl, hand)  # IK alone reaches it ...
    c_low = closing_clearance(hand, r_low.X_OH, r_low.assignment, low, nl, r_low.joints,
                              tris)
    assert r_low.reachable and c_low.min() < -0.005  # ... but the table is in the way
    assert not reach(low, nl, hand, triangles=tris).reachable
    # a square wall (two triangles) facing contact 0, 1 cm out along its outward normal
    walled = np.concatenate([tris, _wall_before(p[0], -n[0], 0.01)])
    c_wall = closing_clearance(hand, r.X_OH, r.assignment, p, n, r.joints, walled)
    f0 = int(np.flatnonzero(r.assignment == 0)[0])
    assert c_wall[f0] < 0 and np.delete(c_wall, f0).min() > 0


def test_the_closing_starts_from_the_approach_the_finger_reaches():
    """Finger 0's contact has its tip centre 11.2 cm out along its base's x axis, facing
    out along it; the finger is 12 cm long, so its approach is 6 mm out, not 2 cm
    (``modeling.hand.approach_hand``): the tip's centre starts 0.8 + 0.6 = 1.4 cm out. A
    wall 2.5 cm out, facing the contact, is more than the tip's radius from that closing,
    so it is clear (the clearance is then the radius: nothing within it), where a tip
    starting 2 cm out (its centre at 2.8 cm) would overlap it by 0.5 cm; a wall 1.2 cm out
    stands across the path (the centre goes from 1.4 to 0.8 cm out): the centre passes
    within 0.2 mm of it at one of the ten steps (a third of the way), about -0.8 cm."""
    from graspsense.modeling.hand import finger_base, solve_hand
    from graspsense.planning.spatial.reach import closing_clearance

    hand = HandSpec()
    X = np.eye(4)
    XB = finger_base(hand, 0)
    out = XB[:3, :3] @ np.array([1.0, 0, 0])
    p = (XB[:3, :3] @ np.array([0.112 - hand.tip_radius, 0, 0]) + XB[:3, 3])[None]
    assign = np.array([0, -1, -1])
    sols = solve_hand(hand, X, p, out[None], assign)
    assert sols[0].reachable
    joints = [sols[0].q, None, None]
    c = closing_clearance(hand, X, assign, p, -out[None], joints, _wall_before(p[0], out, 0.025))
    assert c[0] == pytest.approx(hand.tip_radius) and np.isinf(c[1:]).all()
    c = closing_clearance(hand, X, assign, p, -out[None], joints, _wall_before(p[0], out, 0.012))
    assert c[0] == pytest.approx(-hand.tip_radius, abs=3e-4)


def test_an_idle_finger_has_no_closing_to_clear():
    from graspsense.planning.spatial.reach import closing_clearance

    # a four-fingered hand on two opposite contacts: two fingers close, two stay open
    hand = HandSpec(fingers=4)
    p, n = _ring(0.03, [0, 180])
    r = reach(p, n, hand)
    assert r.reachable and (r.assignment < 0).sum() == 2
    c = closing_clearance(hand, r.X_OH, r.assignment, p, n, r.joints, _cylinder_sides())
    assert np.isinf(c[r.assignment < 0]).all() and np.isfinite(c[r.assignment >= 0]).all()


def test_closes_clear_needs_every_finger_posed_and_clear():
    from graspsense.planning.spatial.reach import closes_clear

    hand = HandSpec()
    tris = _cylinder_sides()
    p, n = _ring(0.03, [17, 137, 257])
    r = reach(p, n, hand, triangles=tris)
    assert closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, tris)
    assert not closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, tris, clearance=1.0)
    missing = list(r.joints)
    missing[int(np.flatnonzero(r.assignment >= 0)[0])] = None
    assert not closes_clear(hand, r.X_OH, r.assignment, p, n, missing, tris)


def test_a_fingertip_that_does_not_fit_at_its_contact_is_refused(monkeypatch):
    """At its contact a tip sphere (8 mm) on an open side touches that contact alone: its
    fit is 0 (by hand: its centre 8 mm out along the normal from a point on the 48-gon's
    circumcircle, which lies at most 0.04 (1 - cos(pi / 48)) = 0.09 mm outside the facet).
    A wall 10 mm out in front of contact 0 passes 2 mm from that centre: the sphere
    overlaps it by 8 - 2 = 6 mm (a notch 10 mm wide for a 16 mm tip); one 12 mm out by
    4 mm. Closing clear, a fit may overlap by the IK's 1 mm only; grazing by as much as
    the closing may (here 4.5 mm): the 6 mm notch is refused either way, the 4 mm one only
    closing clear. (The closing path is taken as clear here, to judge the fit alone.)"""
    import graspsense.planning.spatial.reach as rm

    hand = HandSpec()
    tris = _cylinder_sides()
    p, n = _ring(0.03, [17, 137, 257])
    r = reach(p, n, hand, triangles=tris)
    fit = rm.contact_fit(hand, r.X_OH, r.assignment, r.joints, tris)
    assert np.all(np.abs(fit) < 1e-4)
    f0 = int(np.flatnonzero(r.assignment == 0)[0])
    notch = np.concatenate([tris, _wall_before(p[0], -n[0], 0.010)])
    fit_w = rm.contact_fit(hand, r.X_OH, r.assignment, r.joints, notch)
    assert fit_w[f0] == pytest.approx(-0.006, abs=1e-4)
    assert np.all(np.abs(np.delete(fit_w, f0)) < 1e-4)
    wider = np.concatenate([tris, _wall_before(p[0], -n[0], 0.012)])
    assert rm.contact_fit(hand, r.X_OH, r.assignment, r.joints, wider)[f0] == \
        pytest.approx(-0.004, abs=1e-4)
    monkeypatch.setattr(rm, "closing_clearance", lambda *a, **k: np.full(3, np.inf))
    graze = -0.0045
    assert rm.closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, tris)
    assert not rm.closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, notch)
    assert not rm.closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, notch, graze)
    assert not rm.closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, wider)
    assert rm.closes_clear(hand, r.X_OH, r.assignment, p, n, r.joints, wider, graze)
    idle = r.assignment.copy()
    idle[f0] = -1  # the finger at the wall idle: nothing of it to fit
    assert np.isinf(rm.contact_fit(hand, r.X_OH, idle, r.joints, notch)[f0])
