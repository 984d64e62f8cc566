"""sim.hand: the generated URDF hand, its kinematic model checked against pybullet's."""

import numpy as np
import pytest

from graspsense.sim.engine import Session
from graspsense.sim.hand import HandSpec, finger_base, fk, jacobian, load_hand


def _world_tip(spec, X_WH, f, q):
    XB = X_WH @ finger_base(spec, f)
    p, _ = fk(spec, q)
    return XB[:3, :3] @ p + XB[:3, 3], XB


@pytest.mark.parametrize("spec", [HandSpec(), HandSpec(fingers=4, link_lengths=(0.06, 0.04))])
def test_fk_and_jacobians_match_pybullet(spec):
    X_WH = np.eye(4)
    X_WH[:3, 3] = [0.1, -0.2, 0.3]
    rng = np.random.default_rng(0)
    with Session() as s:
        h = load_hand(s, spec, X_WH)
        movable = [j for j in range(s.call("getNumJoints", h.body))
                   if s.call("getJointInfo", h.body, j)[2] != s.p.JOINT_FIXED]
        assert len(movable) == spec.fingers * spec.joints_per_finger
        for _ in range(3):
            q = rng.uniform(spec.lower, spec.upper, (spec.fingers, spec.joints_per_finger))
            for f in range(spec.fingers):
                for k, j in enumerate(h.joints[f]):
                    s.call("resetJointState", h.body, j, float(q[f, k]))
            allq = [s.call("getJointState", h.body, j)[0] for j in movable]
            for f in range(spec.fingers):
                ls = s.call("getLinkState", h.body, h.tips[f], computeForwardKinematics=True)
                pw, XB = _world_tip(spec, X_WH, f, q[f])
                np.testing.assert_allclose(pw, ls[4], atol=1e-6)
                jl, _ = s.call("calculateJacobian", h.body, h.tips[f], [0, 0, 0], allq,
                               [0.0] * len(allq), [0.0] * len(allq))
                cols = [movable.index(j) for j in h.joints[f]]
                np.testing.assert_allclose(XB[:3, :3] @ jacobian(spec, q[f]),
                                           np.asarray(jl)[:, cols], atol=1e-6)


def test_every_link_has_the_hands_friction():
    """Each link carries lateral friction 1.0 and spinning friction 0.01, so a fingertip's
    contact with an object (0.8) has friction 0.8 x 1.0 = 0.8, above the planner's 0.5.
    Set in one call with the collision margin, pybullet left them at its defaults (0.5
    and 0): the contacts had friction 0.4, and grasps planned sufficient at 0.5 slipped."""
    with Session() as s:
        h = load_hand(s, HandSpec(), np.eye(4))
        for link in range(s.call("getNumJoints", h.body)):
            info = s.call("getDynamicsInfo", h.body, link)
            assert info[1] == pytest.approx(1.0), link  # lateral friction
            assert info[7] == pytest.approx(0.01), link  # spinning friction
