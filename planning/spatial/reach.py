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

__all__ = ["Reach", "reach", "FingerReach", "closing_clearance", "closes_clear", "contact_fit"]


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


def closing_clearance(hand: HandSpec, X_OH, assignment, points, normals_in, joints,
                      triangles, steps: int = 10) -> np.ndarray:
    """How clear each finger's closing is (F,) (m; ``inf`` for an idle finger).

    The trial sets each finger at its approach posture (the tip out along the normal by
    the largest standoff it reaches, :func:`~graspsense.modeling.hand.approach_hand`,
    solved from the contact posture) and drives the joints to the contact along a straight
    line in joint space (``sim.trial.TrialConfig.close_ramp_s``). Along it, in ``steps``
    steps, the clearance is the least of the finger's height above the support (its link
    points less the link radius, its tip centre less the tip radius; the support is the
    triangles' lowest point) and, before the last fifth of the path, the tip sphere's
    distance from the object (at most the tip's radius: nothing nearer counts as clear).
    Negative: the table or another part of the object stops the finger before it touches
    its contact.

    Parameters
    ----------
    X_OH : ndarray, shape (4, 4)
        The palm in the object frame.
    assignment : ndarray, shape (F,)
        Contact index per finger, -1 idle.
    points, normals_in : ndarray, shape (k, 3)
        Contacts and inward normals (object frame).
    joints : list of ndarray or None
        Per finger, its joints at the contact.
    triangles : ndarray, shape (n, 3, 3)
        The object's surface (object frame, m).
    """
    from graspsense.modeling.hand import approach_hand, finger_points

    X = np.asarray(X_OH, dtype=np.float64)
    pts, n = np.asarray(points, float), np.asarray(normals_in, float)
    tris = np.asarray(triangles, dtype=np.float64)
    base_z = float(tris[..., 2].min())
    # from the contact postures, as the trial solves its approach (one IK branch)
    pre, _ = approach_hand(hand, X, pts, -n, assignment, q0=joints)
    out = np.full(hand.fingers, np.inf)
    t = np.linspace(0.0, 1.0, steps + 1)
    for f, c in enumerate(assignment):
        if c < 0 or joints[f] is None or pre[f] is None:
            continue
        XB = X @ finger_base(hand, f)
        q = (1 - t)[:, None] * pre[f].q[None, :] + t[:, None] * np.asarray(joints[f])[None]
        chain = np.array([finger_points(hand, qk) for qk in q]) @ XB[:3, :3].T + XB[:3, 3]
        table = min(float((chain[:, :-1, 2] - base_z).min()) - hand.link_radius,
                    float((chain[:, -1, 2] - base_z).min()) - hand.tip_radius)
        out[f] = min(table, _tip_gap(chain[t < 0.8, -1], tris, hand.tip_radius))
    return out


def _tip_gap(centres: np.ndarray, tris: np.ndarray, radius: float) -> float:
    """The least distance (m) from tip spheres of ``radius`` centred at (k, 3) to the
    triangles (n, 3, 3), or ``radius`` (clear) when none lies within it: only triangles
    whose bounding boxes come that near the centres are measured."""
    from graspsense.modeling.base.geometry import points_triangle_distances

    lo, hi = centres.min(axis=0) - radius, centres.max(axis=0) + radius
    near = np.all((tris.max(axis=1) >= lo) & (tris.min(axis=1) <= hi), axis=1)
    if not near.any():
        return radius
    t = tris[near]
    return float(points_triangle_distances(centres, t).min()) - radius


def contact_fit(hand: HandSpec, X_OH, assignment, joints, triangles) -> np.ndarray:
    """How far each fingertip's sphere at its contact posture lies clear of the object
    (F,) (m; ``inf`` for an idle finger): about 0 where it touches its contact alone,
    negative where it overlaps another part of the object (a notch the sphere does not
    fit), which :func:`closing_clearance` does not see (it leaves the last fifth of the
    path out, where the tip comes down onto its own face). The arguments as there: the
    palm ``X_OH`` (4, 4) in the object frame, ``assignment`` (F,) of contact indices (-1
    idle), ``joints`` per finger at its contact (or None), the object's ``triangles``
    (n, 3, 3) in its frame (m).
    """
    from graspsense.modeling.hand import finger_points

    X = np.asarray(X_OH, dtype=np.float64)
    tris = np.asarray(triangles, dtype=np.float64)
    out = np.full(hand.fingers, np.inf)
    for f, c in enumerate(assignment):
        if c < 0 or joints[f] is None:
            continue
        XB = X @ finger_base(hand, f)
        tip = finger_points(hand, np.asarray(joints[f]))[-1] @ XB[:3, :3].T + XB[:3, 3]
        out[f] = _tip_gap(tip[None], tris, hand.tip_radius)
    return out


def closes_clear(hand: HandSpec, X_OH, assignment, points, normals_in, joints, triangles,
                 clearance: float = 0.0) -> bool:
    """Whether every assigned finger has its joints at the contact, closes on it at least
    ``clearance`` (m) clear of the table and the object (:func:`closing_clearance`; the
    arguments as there), and its tip fits there (:func:`contact_fit`): overlapping the
    object by at most ``tolerances.TIP_FIT_TOL`` or, when ``clearance`` lets the tips
    graze (negative), by at most that much."""
    from graspsense.modeling.base.tolerances import TIP_FIT_TOL

    if any(q is None for q, c in zip(joints, assignment, strict=True) if c >= 0):
        return False
    if contact_fit(hand, X_OH, assignment, joints, triangles).min() < min(-TIP_FIT_TOL,
                                                                          clearance):
        return False
    return bool(closing_clearance(hand, X_OH, assignment, points, normals_in, joints,
                                  triangles).min() >= clearance)


def reach(points, normals_in, hand: HandSpec | None = None, triangles=None,
          clearance: float = 0.0) -> Reach:
    """Palm pose and every finger's IK for contacts (object frame, inward normals).

    With the object's ``triangles`` (n, 3, 3), a pose counts only when every finger
    closes on its contact clear of the table and of the object by ``clearance`` (m)
    (:func:`closing_clearance`); the best such palm pose is taken, and the contacts
    are unreachable when there is none.
    """
    hand = hand or HandSpec()
    pts, out = np.asarray(points, float), -np.asarray(normals_in, float)
    accept = None
    if triangles is not None:
        def accept(X, assign, sols):
            return closes_clear(hand, X, assign, pts, -out,
                                [None if x is None else x.q for x in sols], triangles,
                                clearance)
    X, assign, sols = palm_pose_for(hand, pts, out, accept=accept)
    ok = all(s is None or s.reachable for s in sols)
    if ok and accept is not None:
        ok = accept(X, assign, sols)
    return Reach(ok, X, np.asarray(assign),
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
            # warm start: position only from the finger's posture at the palm's solve (a
            # small move of the contact is a small move of the joints); the full search
            # only if that fails. Always from that posture, never from the last answer:
            # the answer for a point must not depend on the points asked before it (the
            # behaviours ask about trials they then refuse, and the state machine holds
            # the contacts it kept to the same test)
            s = ik_finger(self.hand, target, None, q0=self.q[f], starts=1)
            if s.residual > self.tol:
                s = ik_finger(self.hand, target, T[:3, :3] @ n)
            out[i] = s.residual <= self.tol
        return out
