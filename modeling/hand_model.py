"""The multifingered hand's kinematic model (shared by the workcell and the planner).

Geometry (metres, radians). The palm frame H has z up; the hand approaches from above.
Finger f sits on a circle of radius ``palm_radius`` at angle ``psi_f = 2 pi f / F`` in the
palm's xy plane. Its base frame B has x radial (outward), z = z_H. Each finger has an
abduction joint about z_B followed by ``J - 1`` flexion joints about the (abducted) y
axis; positive flexion curls the finger down (toward -z_H). Links extend along x by
``link_lengths``; a fingertip sphere of radius ``tip_radius`` is centred at the end.

Forward kinematics of a fingertip centre in B::

    p_B = Rz(q0) sum_k l_k (cos s_k, 0, -sin s_k),   s_k = q1 + ... + qk

Finger Jacobians come from differentiating that (checked against pybullet's in the
workcell's tests). Inverse kinematics places the tip sphere on a target point with an
approach direction (damped least squares, joint limits respected) and says which finger
cannot reach. It lives in modeling so that planning (manipulability, reachability) and the
workcell (URDF, execution) share one model without planning importing the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HandSpec", "IKResult", "finger_base", "fk", "jacobian", "ik_finger",
           "solve_hand", "palm_pose_for"]


@dataclass(frozen=True)
class HandSpec:
    """Hand parameters (defaults: 3 fingers of 4 joints)."""

    fingers: int = 3
    link_lengths: tuple = (0.05, 0.04, 0.03)
    palm_radius: float = 0.05
    tip_radius: float = 0.008
    abduction_limit: float = 0.6
    flexion_limits: tuple = (-0.4, 1.7)
    link_radius: float = 0.006
    max_torque: float = 1.0

    def __post_init__(self):
        if self.fingers < 2:
            raise ValueError(f"a hand needs at least 2 fingers, got {self.fingers}")
        if len(self.link_lengths) < 1 or min(self.link_lengths) <= 0:
            raise ValueError("link lengths must be positive")

    @property
    def joints_per_finger(self) -> int:
        return 1 + len(self.link_lengths)

    @property
    def lower(self) -> np.ndarray:
        n = len(self.link_lengths)
        return np.r_[-self.abduction_limit, np.full(n, self.flexion_limits[0])]

    @property
    def upper(self) -> np.ndarray:
        n = len(self.link_lengths)
        return np.r_[self.abduction_limit, np.full(n, self.flexion_limits[1])]

    @property
    def nominal(self) -> np.ndarray:
        return 0.5 * (self.lower + self.upper)


def finger_base(spec: HandSpec, f: int) -> np.ndarray:
    """``X_HB`` (4, 4): finger f's base frame in the palm frame."""
    psi = 2 * np.pi * f / spec.fingers
    X = np.eye(4)
    X[:2, :2] = [[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]]
    X[:3, 3] = [spec.palm_radius * np.cos(psi), spec.palm_radius * np.sin(psi), 0.0]
    return X


def fk(spec: HandSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip centre (3,) and last-link direction (3,) in the finger base frame."""
    q = np.asarray(q, dtype=np.float64)
    l = np.asarray(spec.link_lengths)
    s = np.cumsum(q[1:])
    planar = np.array([np.sum(l * np.cos(s)), 0.0, -np.sum(l * np.sin(s))])
    c, sn = np.cos(q[0]), np.sin(q[0])
    Rz = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1.0]])
    d = Rz @ np.array([np.cos(s[-1]), 0.0, -np.sin(s[-1])])
    return Rz @ planar, d


def jacobian(spec: HandSpec, q: np.ndarray) -> np.ndarray:
    """d(tip centre)/dq in the finger base frame, (3, J)."""
    q = np.asarray(q, dtype=np.float64)
    l = np.asarray(spec.link_lengths)
    s = np.cumsum(q[1:])
    x = np.sum(l * np.cos(s))
    c, sn = np.cos(q[0]), np.sin(q[0])
    J = np.zeros((3, len(q)))
    J[:, 0] = [-sn * x, c * x, 0.0]
    for k in range(1, len(q)):  # joint k moves links k..n
        dx = -np.sum(l[k - 1:] * np.sin(s[k - 1:]))
        dz = -np.sum(l[k - 1:] * np.cos(s[k - 1:]))
        J[:, k] = [c * dx, sn * dx, dz]
    return J


@dataclass
class IKResult:
    """One finger's solution: joints, tip residual (m), approach misalignment (rad)."""

    q: np.ndarray
    residual: float
    misalignment: float
    reachable: bool


def _fk_full(lengths: np.ndarray, q: np.ndarray):
    """Tip centre, last-link direction and their Jacobians (3, J) in the base frame, in
    one pass (the closed forms of :func:`fk` and :func:`jacobian`, and for the direction
    ``d = Rz(q0) (cos s_n, 0, -sin s_n)``: ``dd/dq0 = Rz'(q0) (...)`` and ``dd/dq_k =
    Rz(q0) (-sin s_n, 0, -cos s_n)`` for every flexion joint)."""
    s = np.cumsum(q[1:])
    cs, sn = np.cos(s), np.sin(s)
    lc, ls = lengths * cs, lengths * sn
    x, z = lc.sum(), -ls.sum()
    c0, s0 = np.cos(q[0]), np.sin(q[0])
    n = len(q)
    p = np.array([c0 * x, s0 * x, z])
    d = np.array([c0 * cs[-1], s0 * cs[-1], -sn[-1]])
    dx = -np.cumsum(ls[::-1])[::-1]  # d x / d q_k, k = 1..n-1
    dz = -np.cumsum(lc[::-1])[::-1]
    Jp = np.empty((3, n))
    Jp[:, 0] = (-s0 * x, c0 * x, 0.0)
    Jp[0, 1:], Jp[1, 1:], Jp[2, 1:] = c0 * dx, s0 * dx, dz
    Jd = np.empty((3, n))
    Jd[:, 0] = (-s0 * cs[-1], c0 * cs[-1], 0.0)
    Jd[:, 1:] = np.array([-c0 * sn[-1], -s0 * sn[-1], -cs[-1]])[:, None]
    return p, d, Jp, Jd


def _dls(spec, q, target_B, approach_B, weight, iters):
    lo, hi = spec.lower, spec.upper
    lengths = np.asarray(spec.link_lengths, dtype=np.float64)
    lam = 1e-4
    eye = np.eye(len(q))
    use_d = approach_B is not None and weight > 0
    for _ in range(iters):
        p, d, Jp, Jd = _fk_full(lengths, q)
        e = target_B - p
        if use_d:
            A = np.vstack([Jp, weight * Jd])
            b = np.concatenate([e, weight * (approach_B - d)])
        else:
            if e @ e < 1e-16:  # within 1e-8 m: done
                break
            A, b = Jp, e
        dq = np.linalg.solve(A.T @ A + lam * eye, A.T @ b)
        q = np.clip(q + dq, lo, hi)
        if dq @ dq < 1e-20:
            break
    return q


def ik_finger(spec: HandSpec, target_B: np.ndarray, approach_B: np.ndarray | None = None,
              q0=None, iters: int = 40, tol: float = 1e-3,
              approach_weight: float = 0.05, starts: int = 3) -> IKResult:
    """Place the tip centre at ``target_B`` (finger base frame), the last link along
    ``approach_B`` if given, within the joint limits.

    Damped least squares from a few starting postures: first position and approach
    together for a third of ``iters`` (the approach weighted by ``approach_weight`` m per
    unit direction error), then position alone from there until it converges, so the
    approach is met as well as the position allows.
    """
    inits = [spec.nominal.copy()] if q0 is None else [np.array(q0, dtype=np.float64)]
    if q0 is None and spec.joints_per_finger == 4:
        inits += [np.r_[0.0, 0.8, 0.4, 0.2], np.r_[0.0, 0.2, 0.8, 0.8]]
    best = None
    for q in inits[:starts]:
        q = _dls(spec, q, target_B, approach_B, approach_weight, max(iters // 3, 1))
        q = _dls(spec, q, target_B, None, 0.0, iters)
        p, d = fk(spec, q)
        res = float(np.linalg.norm(target_B - p))
        mis = 0.0 if approach_B is None else float(np.arccos(np.clip(d @ approach_B, -1, 1)))
        key = (res > tol, mis, res)
        if best is None or key < best[0]:
            best = (key, IKResult(q, res, mis, res < tol))
    return best[1]


def palm_pose_for(spec: HandSpec, points_W: np.ndarray, normals_W: np.ndarray,
                  heights=(0.02, 0.04, 0.06), yaws: int = 12):
    """Choose a palm pose above the contacts and assign contacts to fingers.

    Tries palm heights above the highest contact and yaws about z (the palm level, over
    the contacts' centroid): ``yaws`` uniform ones and, when there are as many contacts as
    fingers, the yaw that puts every finger's base azimuth best over its contact (a finger
    barely swings sideways where its contact lies below its base, as on a cylinder the
    palm's size); assigns contacts to fingers in angular order, and keeps the pose whose
    worst finger IK residual is smallest.

    Returns
    -------
    (X_WH, assignment, solutions)
        ``assignment[f]`` is the contact index of finger f (or -1 for an idle finger).
    """
    c = points_W.mean(axis=0)
    top = float(points_W[:, 2].max())
    ang = np.arctan2(points_W[:, 1] - c[1], points_W[:, 0] - c[0])
    order = np.argsort(ang)
    cands = [2 * np.pi * k / yaws for k in range(yaws)]
    if len(points_W) == spec.fingers:
        slots = 2 * np.pi * np.arange(spec.fingers) / spec.fingers
        cands.append(float(np.angle(np.mean(np.exp(1j * (ang[order] - slots))))))
    best = None
    for h in heights:
        for yaw in cands:
            X = np.eye(4)
            X[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
            X[:3, 3] = [c[0], c[1], top + h]
            sols, assign = _solve_assignment(spec, X, points_W, normals_W, order, starts=1)
            live = [s for s in sols if s is not None]
            key = (max(s.residual for s in live) > 1e-3,
                   float(np.mean([s.misalignment for s in live])),
                   max(s.residual for s in live))
            if best is None or key < best[0]:
                best = (key, X, assign)
    # the chosen pose, solved with every starting posture
    sols = solve_hand(spec, best[1], points_W, normals_W, best[2])
    return best[1], best[2], sols


def _solve_assignment(spec, X_WH, p, n, order, starts=3):
    F = spec.fingers
    m = len(p)
    # fingers in angular order around the palm take the contacts in angular order
    cand = []
    for shift in range(F):
        assign = -np.ones(F, dtype=int)
        for i, ci in enumerate(order):
            assign[(i * F // m + shift) % F] = ci
        cand.append(assign)
    best = None
    for assign in cand:
        sols = solve_hand(spec, X_WH, p, n, assign, starts=starts)
        worst = max(s.residual for s in sols if s is not None)
        if best is None or worst < best[0]:
            best = (worst, sols, assign)
    return best[1], best[2]


def solve_hand(spec: HandSpec, X_WH, points_W, normals_W, assign, standoff: float = 0.0,
               starts: int = 3):
    """IK for every assigned finger: tip sphere touching its contact from outside.

    ``standoff`` (m) backs the target off along the outward normal (approach poses).
    """
    out = []
    H_inv = np.linalg.inv(X_WH)
    for f in range(spec.fingers):
        ci = assign[f]
        if ci < 0:
            out.append(None)
            continue
        XB = finger_base(spec, f)
        T = np.linalg.inv(XB) @ H_inv
        target_W = points_W[ci] + (spec.tip_radius + standoff) * normals_W[ci]
        tB = T[:3, :3] @ target_W + T[:3, 3]
        aB = T[:3, :3] @ (-normals_W[ci])
        out.append(ik_finger(spec, tB, aB, starts=starts))
    return out
