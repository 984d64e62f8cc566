"""modeling.hand_model: the hand's kinematics (finite differences), IK and palm poses."""

import numpy as np
import pytest

from modeling.hand_model import HandSpec, finger_base, fk, ik_finger, jacobian, palm_pose_for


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
