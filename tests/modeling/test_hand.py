"""modeling.hand: the hand's kinematics (finite differences), IK and palm poses."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec, finger_base, fk, ik_finger, jacobian, palm_pose_for


def _world_tip(spec, X_WH, f, q):
    XB = X_WH @ finger_base(spec, f)
    p, _ = fk(spec, q)
    return XB[:3, :3] @ p + XB[:3, 3], XB


def test_jacobian_matches_finite_differences(rng):
    spec = HandSpec()
    q = rng.uniform(spec.lower, spec.upper)
    h = 1e-7
    fd = np.stack([(fk(spec, q + h * e)[0] - fk(spec, q - h * e)[0]) / (2 * h)
                   for e in np.eye(4)], 1)
    np.testing.assert_allclose(jacobian(spec, q), fd, atol=1e-8)


def test_ik_reaches_and_says_when_it_cannot():
    spec = HandSpec()
    q = np.array([0.2, 0.6, 0.5, 0.4])
    target, _ = fk(spec, q)
    r = ik_finger(spec, target)
    assert r.reachable and r.residual < 1e-6
    assert np.all(r.q >= spec.lower - 1e-12) and np.all(r.q <= spec.upper + 1e-12)
    far = ik_finger(spec, np.array([0.3, 0.0, 0.0]))  # beyond 12 cm of finger
    assert not far.reachable and far.residual > 0.1


def test_palm_pose_reaches_side_contacts_of_a_cube():
    spec = HandSpec()
    p = np.array([[0.03, 0, 0.03], [-0.03, 0.012, 0.03], [-0.03, -0.012, 0.03]])
    n_out = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    X, assign, sols = palm_pose_for(spec, p, n_out)
    assert sorted(assign.tolist()) == [0, 1, 2]
    assert all(s.reachable for s in sols)
    for f, s in enumerate(sols):
        tip, _ = _world_tip(spec, X, f, s.q)
        np.testing.assert_allclose(tip, p[assign[f]] + spec.tip_radius * n_out[assign[f]],
                                   atol=1e-3)


def test_hand_validation():
    with pytest.raises(ValueError, match="at least 2 fingers"):
        HandSpec(fingers=1)
    with pytest.raises(ValueError, match="positive"):
        HandSpec(link_lengths=(0.05, -0.01))


def test_batched_kinematics_match_fk_jacobian_and_finite_differences(rng):
    # the tip and direction of many postures at once against the closed forms of fk and
    # jacobian; the direction's Jacobian against central differences of fk's direction;
    # the one-posture twin (the single-target IK's) against the batch
    from graspsense.modeling.hand import _fk_batch, _fk_full

    spec = HandSpec()
    q = rng.uniform(spec.lower, spec.upper, size=(7, 4))
    p, d, Jp, Jd = _fk_batch(np.asarray(spec.link_lengths), q)
    h = 1e-7
    for i in range(len(q)):
        p0, d0 = fk(spec, q[i])
        np.testing.assert_allclose(p[i], p0, atol=1e-15)
        np.testing.assert_allclose(d[i], d0, atol=1e-15)
        np.testing.assert_allclose(Jp[i], jacobian(spec, q[i]), atol=1e-15)
        fd = np.stack([(fk(spec, q[i] + h * e)[1] - fk(spec, q[i] - h * e)[1]) / (2 * h)
                       for e in np.eye(4)], 1)
        np.testing.assert_allclose(Jd[i], fd, atol=1e-7)
        for a, b in zip(_fk_full(np.asarray(spec.link_lengths), q[i]),
                        (p[i], d[i], Jp[i], Jd[i]), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-15)
    p1, d1, Jp1, Jd1 = _fk_batch(np.asarray(spec.link_lengths), q, direction=False)
    assert d1 is None and Jd1 is None
    np.testing.assert_array_equal(p1, p)
    np.testing.assert_array_equal(Jp1, Jp)


@pytest.mark.parametrize("with_approach", [False, True])
@pytest.mark.parametrize("warm", [False, True])
def test_ik_batch_solves_each_target_as_if_alone(rng, with_approach, warm):
    # reachable targets (fk of random postures) and unreachable ones, solved together and
    # one at a time: the same joints and verdicts (each problem stops on its own)
    from graspsense.modeling.hand import ik_batch

    spec = HandSpec()
    q = rng.uniform(spec.lower, spec.upper, size=(6, 4))
    targets = np.array([fk(spec, x)[0] for x in q] + [[0.3, 0.0, 0.0], [0.0, 0.2, -0.1]])
    aims = rng.normal(size=(len(targets), 3))
    aims /= np.linalg.norm(aims, axis=1, keepdims=True)
    aims = aims if with_approach else None
    q0 = np.clip(np.r_[q, q[:2]] + 0.1, spec.lower, spec.upper) if warm else None
    many = ik_batch(spec, targets, aims, q0=q0)
    for i, s in enumerate(many):
        one = ik_finger(spec, targets[i], None if aims is None else aims[i],
                        q0=None if q0 is None else q0[i])
        np.testing.assert_allclose(s.q, one.q, atol=1e-9)
        assert s.reachable == one.reachable
        assert s.residual == pytest.approx(one.residual, abs=1e-9)
    assert not many[-2].reachable and not many[-1].reachable
    if not warm and not with_approach:
        assert all(s.reachable for s in many[:6])


def test_ik_batch_validation():
    from graspsense.modeling.hand import ik_batch

    spec = HandSpec()
    with pytest.raises(ValueError, match=r"targets must have shape \(m, 3\), got \(2, 4\)"):
        ik_batch(spec, np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"approaches must have shape \(2, 3\)"):
        ik_batch(spec, np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"q0 must have shape \(2, 4\)"):
        ik_batch(spec, np.zeros((2, 3)), q0=np.zeros((2, 3)))
    assert ik_batch(spec, np.zeros((0, 3))) == []


def test_finger_points_follow_the_links_to_the_tip():
    """The base, each link's middle and end: the last point is the tip of fk, and each
    end lies its link's length from the one before (by hand, for any joints)."""
    from graspsense.modeling.hand import HandSpec, finger_points, fk

    h = HandSpec()
    q = np.array([0.3, 0.4, -0.2, 0.9])
    pts = finger_points(h, q)
    assert pts.shape == (2 * len(h.link_lengths) + 1, 3)
    assert np.allclose(pts[0], 0) and np.allclose(pts[-1], fk(h, q)[0])
    ends = pts[[0, 2, 4, 6]]
    assert np.linalg.norm(np.diff(ends, axis=0), axis=1) == pytest.approx(h.link_lengths)
    assert np.allclose(pts[1], 0.5 * (pts[0] + pts[2]))


def test_palm_pose_for_takes_the_best_pose_its_accept_takes():
    """An accept that refuses every pose leaves the best by residual; one that refuses
    only that pose gives another, still reaching every contact."""
    from graspsense.modeling.hand import HandSpec, palm_pose_for

    h = HandSpec()
    a = np.radians([17, 137, 257])
    p = np.c_[0.04 * np.cos(a), 0.04 * np.sin(a), np.full(3, 0.03)]
    out = np.c_[np.cos(a), np.sin(a), np.zeros(3)]
    X0, s0, _ = palm_pose_for(h, p, out)
    X1, s1, _ = palm_pose_for(h, p, out, accept=lambda X, s, sols: False)
    assert np.allclose(X0, X1) and (s0 == s1).all()
    X2, _, sols = palm_pose_for(h, p, out, accept=lambda X, s, sols: not np.allclose(X, X0))
    assert not np.allclose(X2, X0) and all(x.reachable for x in sols if x is not None)


def test_solve_hand_keeps_a_given_posture_that_reaches():
    """With ``q0``: a posture whose tip is within the IK's 1 mm of its target is kept as
    it is (here 0.6 mm off: built by moving the target 0.6 mm from the posture's tip,
    where a fresh IK would converge elsewhere), a posture that does not reach is solved
    from, and fingers without one are solved as before."""
    from graspsense.modeling.hand import solve_hand

    spec = HandSpec()
    X = np.eye(4)
    qs = [np.array([0.1, 0.9, 0.7, 0.5]), np.array([-0.2, 1.0, 0.6, 0.4]),
          np.array([0.0, 0.8, 0.8, 0.6])]
    tips = np.array([_world_tip(spec, X, f, q)[0] for f, q in enumerate(qs)])
    n_out = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    points = tips - spec.tip_radius * n_out
    points[0] += [0.0, 0.0006, 0.0]  # 0.6 mm: within the tolerance
    assign = np.array([0, 1, 2])
    far = qs[1] + [0.0, -0.3, 0.0, 0.0]  # a posture 1-2 cm away
    sols = solve_hand(spec, X, points, n_out, assign, q0=[qs[0], far, None])
    np.testing.assert_array_equal(sols[0].q, qs[0])
    assert sols[0].reachable and sols[0].residual == pytest.approx(0.0006, abs=1e-9)
    assert sols[1].reachable and sols[1].residual < 1e-3  # solved from far
    cold = solve_hand(spec, X, points, n_out, assign)
    np.testing.assert_array_equal(sols[2].q, cold[2].q)
    assert not np.allclose(cold[0].q, qs[0], atol=1e-3)  # a fresh IK goes elsewhere


def test_approach_hand_backs_off_as_far_as_the_finger_reaches():
    """Finger 0's contact has its tip centre 11.2 cm out along its base's x axis, the
    outward normal along that axis: the approach targets lie 11.2 cm + standoff from the
    base, and the finger is 12 cm long (5 + 4 + 3 cm), so 2 cm (13.2) and 1.2 cm (12.4)
    are out of reach and 6 mm (11.8) is the largest it reaches. Finger 1's contact, its tip
    centre 8 cm out and 5 cm below the base, facing up, takes the full 2 cm (3 cm below
    the base; the flexion limits keep the tip from rising much higher there). A contact
    12.5 cm out is out of reach at every standoff: the nearest answer at the largest, not
    reachable. The shorter standoffs start from the contact postures; without them, the
    2 cm answer is all there is."""
    from graspsense.modeling.hand import APPROACH_STANDOFFS, approach_hand, solve_hand

    spec = HandSpec()
    X = np.eye(4)
    XB = [finger_base(spec, f) for f in range(2)]
    n_B = [np.array([1.0, 0, 0]), np.array([0, 0, 1.0])]
    centre_B = [np.array([0.112, 0, 0]), np.array([0.08, 0, -0.05])]
    n_out = np.array([XB[f][:3, :3] @ n_B[f] for f in range(2)] + [[1.0, 0, 0]])
    p = np.array([XB[f][:3, :3] @ (centre_B[f] - spec.tip_radius * n_B[f]) + XB[f][:3, 3]
                  for f in range(2)] + [[0.0, 0, 0]])
    assign = np.array([0, 1, -1])
    at = solve_hand(spec, X, p[:2], n_out[:2], assign)
    assert all(s.reachable for s in at[:2])
    sols, away = approach_hand(spec, X, p, n_out, assign, q0=[s.q for s in at[:2]] + [None])
    assert sols[2] is None
    np.testing.assert_allclose(away, [0.006, APPROACH_STANDOFFS[0], APPROACH_STANDOFFS[0]])
    # without the contact postures to start from, only the 2 cm answer
    cold, away_cold = approach_hand(spec, X, p, n_out, assign)
    assert not cold[0].reachable and cold[1].reachable
    np.testing.assert_allclose(away_cold, APPROACH_STANDOFFS[0])
    for f in range(2):
        tip, _ = _world_tip(spec, X, f, sols[f].q)
        assert sols[f].reachable
        np.testing.assert_allclose(tip, p[f] + (spec.tip_radius + away[f]) * n_out[f],
                                   atol=1e-3)
    far = XB[0][:3, :3] @ np.array([0.125 - spec.tip_radius, 0, 0]) + XB[0][:3, 3]
    one = np.array([0, -1, -1])
    near = solve_hand(spec, X, far[None], n_out[:1], one)[0]  # the nearest it gets
    sols, away = approach_hand(spec, X, far[None], n_out[:1], one, q0=[near.q, None, None])
    assert not near.reachable and not sols[0].reachable and away[0] == APPROACH_STANDOFFS[0]
    at2cm = solve_hand(spec, X, far[None], n_out[:1], one, standoff=APPROACH_STANDOFFS[0],
                       q0=[near.q, None, None])
    np.testing.assert_array_equal(sols[0].q, at2cm[0].q)
