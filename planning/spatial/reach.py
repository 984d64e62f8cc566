"""What the hand can reach: contact ranges from its kinematics (docs/design.md section 7).

The planner keeps the hand in the loop through its kinematic model
(:mod:`modeling.hand`). :func:`reach` places the palm above a contact set and
solves every finger's inverse kinematics (the tip sphere touching its contact from
outside): the set is reachable when every assigned finger's tip residual is within 1 mm.
:class:`FingerReach` turns a chosen palm pose and finger assignment into the planner's
contact ranges: contact ``j`` may only sit where its finger's IK reaches it (position
only, warm-started from the finger's last posture, then the full search). Contact
Geometry then migrates contacts within what the hand can do, so the plan it ends with is
reachable by construction (and checked again).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.hand import HandSpec, finger_base, ik_finger, palm_pose_for

__all__ = ["Reach", "reach", "FingerReach"]


@dataclass
class Reach:
    """Whether the hand reaches a contact set.

    Attributes
    ----------
    reachable : bool
    X_OH : ndarray, shape (4, 4)
        The palm pose in the object frame (object at rest on its base).
    assignment : ndarray, shape (F,)
        Contact index per finger (-1: idle).
    residuals : list of float or None
        Per finger, the IK tip residual (m); None for an idle finger.
    joints : list of ndarray or None
        Per finger, the IK solution.
    """

    reachable: bool
    X_OH: np.ndarray
    assignment: np.ndarray
    residuals: list
    joints: list

    @property
    def worst_residual(self) -> float | None:
        r = [x for x in self.residuals if x is not None]
        return max(r) if r else None


def reach(points, normals_in, hand: HandSpec | None = None) -> Reach:
    """Palm pose and every finger's IK for contacts (object frame, inward normals)."""
    hand = hand or HandSpec()
    X, assign, sols = palm_pose_for(hand, np.asarray(points, float),
                                    -np.asarray(normals_in, float))
    return Reach(all(s is None or s.reachable for s in sols), X, np.asarray(assign),
                 [None if s is None else float(s.residual) for s in sols],
                 [None if s is None else s.q for s in sols])


class FingerReach:
    """Contact ranges of a fixed palm pose: callable ``(j, points (k, 3), normals (k, 3))
    -> bool (k,)``, True where contact j's finger reaches (tip residual within ``tol``).

    Parameters
    ----------
    hand : HandSpec
    r : Reach
        The palm pose and assignment (from :func:`reach`).
    """

    def __init__(self, hand: HandSpec, r: Reach, tol: float = 1e-3):
        self.hand = hand
        self.X_HO = np.linalg.inv(r.X_OH)
        self.finger = {int(c): f for f, c in enumerate(r.assignment) if c >= 0}
        self.q = {f: (None if q is None else np.array(q)) for f, q in enumerate(r.joints)}
        self.tol = tol
        self.T = [np.linalg.inv(finger_base(hand, f)) @ self.X_HO for f in range(hand.fingers)]

    def __call__(self, j: int, points: np.ndarray, normals_in: np.ndarray) -> np.ndarray:
        f = self.finger.get(int(j))
        if f is None:
            return np.zeros(len(points), dtype=bool)
        T = self.T[f]
        out = np.zeros(len(points), dtype=bool)
        for i, (p, n) in enumerate(zip(points, normals_in, strict=True)):
            target = T[:3, :3] @ (p - self.hand.tip_radius * n) + T[:3, 3]
            # warm start: position only from the finger's last posture (a small move of
            # the contact is a small move of the joints); the full search only if that fails
            s = ik_finger(self.hand, target, None, q0=self.q[f], starts=1)
            if s.residual > self.tol:
                s = ik_finger(self.hand, target, T[:3, :3] @ n)
            if s.residual <= self.tol:
                self.q[f] = s.q
            out[i] = s.residual <= self.tol
        return out
