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
from functools import lru_cache

import numpy as np

from graspsense.modeling.base.tolerances import IK_TOL

__all__ = ["APPROACH_STANDOFF", "APPROACH_STANDOFFS", "HandSpec", "IKResult", "finger_base",
           "fk", "jacobian", "ik_finger", "ik_batch", "solve_hand", "approach_hand",
           "palm_pose_for", "finger_points"]


#: How far (m) outside its contact, along the outward normal, a fingertip starts its
#: approach before it closes (the trial's approach pose; the planner keeps that path
#: clear of the table).
APPROACH_STANDOFF = 0.02

#: The approach standoffs (m) a finger tries in turn, largest first (:func:`approach_hand`):
#: 2 cm out along the normal is beyond the reach of many a finger whose contact is near
#: the edge of its workspace (of the 75 reachable ground-truth plans on 40 development
#: objects, two seeds, 68 had a finger whose IK missed its 2 cm approach target, by up to
#: 39 mm); its joints then started from a posture beside the normal, and the straight line
#: in joint space from there swept the tip sideways into the object, knocking it away
#: before the grasp closed.
APPROACH_STANDOFFS = (APPROACH_STANDOFF, 0.012, 0.006, 0.003)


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


def _fk_batch(lengths: np.ndarray, q: np.ndarray, direction: bool = True):
    """Tip centres, last-link directions and their Jacobians of many postures at once.

    Parameters
    ----------
    lengths : ndarray, shape (J - 1,)
        Link lengths (m).
    q : ndarray, shape (B, J)
        Joint angles (rad): abduction, then the flexions.
    direction : bool
        Also the direction and its Jacobian (else those two are None).

    Returns
    -------
    p, d : ndarray, shape (B, 3)
        Tip centre (m) and unit last-link direction, in the finger base frame.
    Jp, Jd : ndarray, shape (B, 3, J)
        Their derivatives by the joints: the closed forms of :func:`fk` and
        :func:`jacobian`, and for the direction ``d = Rz(q0) (cos s_n, 0, -sin s_n)``:
        ``dd/dq0 = Rz'(q0) (...)`` and ``dd/dq_k = Rz(q0) (-sin s_n, 0, -cos s_n)`` for
        every flexion joint.
    """
    B, J = q.shape
    s = np.cumsum(q[:, 1:], axis=1)  # (B, n): s_k = q1 + ... + qk
    cs, sn = np.cos(s), np.sin(s)
    lc, ls = lengths * cs, lengths * sn
    c0, s0 = np.cos(q[:, :1]), np.sin(q[:, :1])  # (B, 1)
    # every column is Rz(q0) (radial, tangential, vertical): the tip (x, 0, z),
    # dp/dq0 = (0, x, 0), dp/dq_k = (dx_k, 0, dz_k); with the direction also
    # d = (cos s_n, 0, -sin s_n), dd/dq0 = (0, cos s_n, 0), dd/dq_k = (-sin s_n, 0, -cos s_n)
    K = 2 + 2 * J if direction else 1 + J
    rad, tan, ver = np.zeros((3, B, K))
    rad[:, 0] = tan[:, 1] = lc.sum(axis=1)
    ver[:, 0] = -ls.sum(axis=1)
    rad[:, 2:1 + J] = -np.cumsum(ls[:, ::-1], axis=1)[:, ::-1]
    ver[:, 2:1 + J] = -np.cumsum(lc[:, ::-1], axis=1)[:, ::-1]
    if direction:
        rad[:, 1 + J] = tan[:, 2 + J] = cs[:, -1]
        ver[:, 1 + J] = -sn[:, -1]
        rad[:, 3 + J:] = ver[:, 1 + J:2 + J]
        ver[:, 3 + J:] = -cs[:, -1:]
    out = np.stack([c0 * rad - s0 * tan, s0 * rad + c0 * tan, ver], axis=1)  # (B, 3, K)
    if not direction:
        return out[:, :, 0], None, out[:, :, 1:], None
    return out[:, :, 0], out[:, :, 1 + J], out[:, :, 1:1 + J], out[:, :, 2 + J:]


def _fk_full(lengths: np.ndarray, q: np.ndarray):
    """:func:`_fk_batch` of one posture ``q`` (J,): tip centre (3,), last-link direction
    (3,) and their Jacobians (3, J) in the base frame, in one pass. The IK of a single
    target (a finger's warm start, many times per plan) runs on this: on one row the
    batch's bookkeeping cost more than the arithmetic (the tests hold the two equal)."""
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


@lru_cache(maxsize=8)
def _arrays(spec: HandSpec):
    """The hand's link lengths (J - 1,), joint limits (J,) and the IK's damping (J, J),
    built once per hand (read only: the IK's inner loop asks for them on every call)."""
    out = (np.asarray(spec.link_lengths, dtype=np.float64), spec.lower, spec.upper,
           1e-4 * np.eye(spec.joints_per_finger))
    for a in out:
        a.flags.writeable = False
    return out


def _dls(spec, q, target_B, approach_B, weight, iters):
    """Damped least squares for many IK problems at once: joints (B, J) from ``q``
    (B, J) toward tip targets (B, 3) and, with ``approach_B`` (B, 3) and ``weight > 0``,
    last-link directions. Each problem stops on its own (position within 1e-8 m when the
    direction is not asked for, or a step below 1e-10 rad) and keeps its joints from
    then on, as if solved alone."""
    lengths, lo, hi, damp = _arrays(spec)
    q = np.array(q, dtype=np.float64)
    use_d = approach_B is not None and weight > 0
    if len(q) == 1:  # one problem: the same iteration without the batch's bookkeeping
        t = target_B[0]
        for _ in range(iters):
            p, d, Jp, Jd = _fk_full(lengths, q[0])
            e = t - p
            if use_d:
                A = np.concatenate([Jp, weight * Jd])
                b = np.concatenate([e, weight * (approach_B[0] - d)])
            else:
                if e @ e < 1e-16:
                    break
                A, b = Jp, e
            dq = np.linalg.solve(A.T @ A + damp, A.T @ b)
            q[0] = np.minimum(np.maximum(q[0] + dq, lo), hi)
            if dq @ dq < 1e-20:
                break
        return q
    live = None  # every problem still going (a slice, no copies) ...
    for _ in range(iters):
        # ... or the indices of those still going
        qs, ts = (q, target_B) if live is None else (q[live], target_B[live])
        p, d, Jp, Jd = _fk_batch(lengths, qs, use_d)
        e = ts - p
        if use_d:
            A = np.concatenate([Jp, weight * Jd], axis=1)  # (b, 6, J)
            aim = approach_B if live is None else approach_B[live]
            b = np.concatenate([e, weight * (aim - d)], axis=1)
        else:
            going = (e * e).sum(axis=1) >= 1e-16  # within 1e-8 m: done
            if not going.all():
                live = np.flatnonzero(going) if live is None else live[going]
                if len(live) == 0:
                    break
                qs, Jp, e = q[live], Jp[going], e[going]
            A, b = Jp, e
        At = A.transpose(0, 2, 1)
        dq = np.linalg.solve(At @ A + damp, At @ b[:, :, None])[:, :, 0]
        moved = np.minimum(np.maximum(qs + dq, lo), hi)
        if live is None:
            q[:] = moved
        else:
            q[live] = moved
        going = (dq * dq).sum(axis=1) >= 1e-20
        if not going.all():
            live = np.flatnonzero(going) if live is None else live[going]
            if len(live) == 0:
                break
    return q


def _starts(spec: HandSpec, starts: int) -> np.ndarray:
    """The starting postures (S, J) of a search without a warm start."""
    inits = [spec.nominal.copy()]
    if spec.joints_per_finger == 4:
        inits += [np.r_[0.0, 0.8, 0.4, 0.2], np.r_[0.0, 0.2, 0.8, 0.8]]
    return np.array(inits[:max(1, starts)])


def ik_batch(spec: HandSpec, targets_B, approaches_B=None, q0=None, iters: int = 40,
             tol: float = IK_TOL, approach_weight: float = 0.05, starts: int = 3) -> list:
    """:func:`ik_finger` for many targets at once (one array computation per iteration
    for all of them and all their starting postures).

    Parameters
    ----------
    targets_B : array_like, shape (m, 3)
        Tip centres (m), each in its finger's base frame.
    approaches_B : array_like, shape (m, 3), optional
        Unit last-link directions, same frames.
    q0 : array_like, shape (m, J), optional
        Warm starts (one posture each; ``starts`` is then 1).

    Returns
    -------
    list of IKResult
        One per target, in order.
    """
    t = np.asarray(targets_B, dtype=np.float64)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"targets must have shape (m, 3), got {t.shape}")
    m = len(t)
    a = None if approaches_B is None else np.asarray(approaches_B, dtype=np.float64)
    if a is not None and a.shape != (m, 3):
        raise ValueError(f"approaches must have shape ({m}, 3), got {a.shape}")
    J = spec.joints_per_finger
    if q0 is None:
        inits = _starts(spec, starts)
    else:
        inits = np.asarray(q0, dtype=np.float64)
        if inits.shape != (m, J):
            raise ValueError(f"q0 must have shape ({m}, {J}), got {inits.shape}")
    S = 1 if q0 is not None else len(inits)
    if m == 0:
        return []
    # rows i * S + k: target i from starting posture k
    Q = np.array(inits) if q0 is not None else np.tile(inits, (m, 1))
    T = np.repeat(t, S, axis=0)
    A = None if a is None else np.repeat(a, S, axis=0)
    Q = _dls(spec, Q, T, A, approach_weight, max(iters // 3, 1))
    Q = _dls(spec, Q, T, None, 0.0, iters)
    p, d, _, _ = _fk_batch(_arrays(spec)[0], Q)
    res = np.linalg.norm(T - p, axis=1).tolist()
    mis = [0.0] * len(Q) if A is None else \
        np.arccos(np.clip((d * A).sum(axis=1), -1, 1)).tolist()
    out = []
    for i in range(m):
        best = None
        for r in range(i * S, (i + 1) * S):
            key = (res[r] > tol, mis[r], res[r])
            if best is None or key < best[0]:
                best = (key, IKResult(Q[r].copy(), res[r], mis[r], res[r] < tol))
        out.append(best[1])
    return out


def ik_finger(spec: HandSpec, target_B: np.ndarray, approach_B: np.ndarray | None = None,
              q0=None, iters: int = 40, tol: float = IK_TOL,
              approach_weight: float = 0.05, starts: int = 3) -> IKResult:
    """Place the tip centre at ``target_B`` (finger base frame), the last link along
    ``approach_B`` if given, within the joint limits.

    Damped least squares from a few starting postures: first position and approach
    together for a third of ``iters`` (the approach weighted by ``approach_weight`` m per
    unit direction error), then position alone from there until it converges, so the
    approach is met as well as the position allows. (:func:`ik_batch` of one target.)
    """
    return ik_batch(spec, np.reshape(target_B, (1, 3)),
                    None if approach_B is None else np.reshape(approach_B, (1, 3)),
                    None if q0 is None else np.reshape(q0, (1, -1)), iters, tol,
                    approach_weight, starts)[0]


def palm_pose_for(spec: HandSpec, points_W: np.ndarray, normals_W: np.ndarray,
                  heights=(0.02, 0.04, 0.06), yaws: int = 12, accept=None):
    """Choose a palm pose above the contacts and assign contacts to fingers.

    Tries palm heights above the highest contact and yaws about z (the palm level, over
    the contacts' centroid): ``yaws`` uniform ones and, when there are as many contacts as
    fingers, the yaw that puts every finger's base azimuth best over its contact (a finger
    barely swings sideways where its contact lies below its base, as on a cylinder the
    palm's size); assigns contacts to fingers in angular order, and keeps the pose whose
    worst finger IK residual is smallest.

    ``accept``, optional, is a callable ``(X_WH, assignment, solutions) -> bool`` (for
    instance: the fingers close on the contacts without meeting the table or the
    object): the best pose every finger reaches and ``accept`` takes is returned, the
    best by residual when it takes none.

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
    X_all = []
    for h in heights:
        for yaw in cands:
            X = np.eye(4)
            X[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
            X[:3, 3] = [c[0], c[1], top + h]
            X_all.append(X)
    # every pose with every assignment, one IK batch (one starting posture each)
    shifts = _assignments(spec, len(points_W), order)
    sols = _solve_many(spec, [(X, a) for X in X_all for a in shifts], points_W, normals_W,
                       starts=1)
    ranked = []
    for i, X in enumerate(X_all):
        # the assignment whose worst finger residual is smallest (the first on a tie)
        pick = None
        for k, assign in enumerate(shifts):
            s = sols[i * len(shifts) + k]
            worst = max(x.residual for x in s if x is not None)
            if pick is None or worst < pick[0]:
                pick = (worst, s, assign)
        live = [x for x in pick[1] if x is not None]
        key = (max(x.residual for x in live) > IK_TOL,
               float(np.mean([x.misalignment for x in live])),
               max(x.residual for x in live))
        ranked.append((key, i, X, pick[2]))
    ranked.sort(key=lambda r: r[:2])
    first = None
    for _, _, X, assign in ranked:
        # the pose solved with every starting posture
        sols = solve_hand(spec, X, points_W, normals_W, assign)
        if first is None:
            first = (X, assign, sols)
        if accept is None or not all(x is None or x.reachable for x in sols):
            break
        if accept(X, assign, sols):
            return X, assign, sols
    return first


def finger_points(spec: HandSpec, q: np.ndarray) -> np.ndarray:
    """Points (2 J - 1, 3) along a finger at joints ``q`` in its base frame: the base,
    then each link's middle and end; the last is the tip sphere's centre."""
    q = np.asarray(q, dtype=np.float64)
    s = np.cumsum(q[1:])
    step = np.asarray(spec.link_lengths)[:, None] * np.c_[np.cos(s), np.zeros_like(s),
                                                          -np.sin(s)]
    ends = np.cumsum(step, axis=0)
    mids = ends - 0.5 * step
    pts = np.r_[np.zeros((1, 3)), np.stack([mids, ends], axis=1).reshape(-1, 3)]
    c, sn = np.cos(q[0]), np.sin(q[0])
    return pts @ np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1.0]]).T


def _assignments(spec: HandSpec, m: int, order) -> list:
    """The candidate finger assignments (F,) of ``m`` contacts in angular ``order``:
    fingers in angular order around the palm take the contacts in angular order, at each
    of the F rotations."""
    F = spec.fingers
    out = []
    for shift in range(F):
        assign = -np.ones(F, dtype=int)
        for i, ci in enumerate(order):
            assign[(i * F // m + shift) % F] = ci
        out.append(assign)
    return out


def _solve_many(spec: HandSpec, poses, points_W, normals_W, standoff: float = 0.0,
                starts: int = 3) -> list:
    """:func:`solve_hand` of many ``(X_WH, assign)`` pairs in one IK batch: per pair the
    list of per-finger IKResult (None for an idle finger)."""
    targets, approaches, slots = _finger_targets(spec, poses, points_W, normals_W, standoff)
    out = [[None] * spec.fingers for _ in poses]
    if targets:
        for (i, f), s in zip(slots, ik_batch(spec, np.array(targets), np.array(approaches),
                                             starts=starts), strict=True):
            out[i][f] = s
    return out


def _finger_targets(spec: HandSpec, poses, points_W, normals_W, standoff):
    """Per assigned finger of each ``(X_WH, assign)``: its tip centre's target and approach
    direction in its base frame, and ``(pose index, finger)``. ``standoff``: one (m), or
    one per contact."""
    away = np.broadcast_to(np.asarray(standoff, dtype=np.float64), (len(points_W),))
    targets, approaches, slots = [], [], []
    B_inv = [np.linalg.inv(finger_base(spec, f)) for f in range(spec.fingers)]  # X_BH
    for i, (X_WH, assign) in enumerate(poses):
        H_inv = np.linalg.inv(X_WH)
        for f in range(spec.fingers):
            ci = assign[f]
            if ci < 0:
                continue
            T = B_inv[f] @ H_inv
            target_W = points_W[ci] + (spec.tip_radius + away[ci]) * normals_W[ci]
            targets.append(T[:3, :3] @ target_W + T[:3, 3])
            approaches.append(T[:3, :3] @ (-normals_W[ci]))
            slots.append((i, f))
    return targets, approaches, slots


def approach_hand(spec: HandSpec, X_WH, points_W, normals_W, assign, q0=None):
    """Every assigned finger's approach posture: the tip out along its contact's outward
    normal by the largest standoff of :data:`APPROACH_STANDOFFS` its IK reaches (within
    ``IK_TOL``). The 2 cm one is solved as :func:`solve_hand` solves it from ``q0``; the
    shorter ones, for a finger that misses it, from its ``q0`` alone, all in one batch
    (the contact posture is next to them, and the closing stays on its IK branch).

    Parameters
    ----------
    X_WH : ndarray, shape (4, 4)
        The palm in the contacts' frame W.
    points_W, normals_W : ndarray, shape (k, 3)
        Contacts (m) and outward unit normals, frame W.
    assign : array-like of int, shape (F,)
        Contact index per finger, -1 idle.
    q0 : list of ndarray or None
        Per finger its posture at the contact (or None: the 2 cm answer only).

    Returns
    -------
    sols : list of IKResult or None, length F
        The approach posture per finger (None idle); where no standoff is reached (a
        finger at a joint limit that cannot back out along the normal at all), the
        nearest answer at the largest, with ``reachable`` False.
    standoffs : ndarray, shape (k,), float64
        The standoff (m) each contact's approach takes (the largest for an unused one and
        for one that none reaches).
    """
    pts = np.asarray(points_W, dtype=np.float64).reshape(-1, 3)
    assign = np.asarray(assign, dtype=int)
    away = np.full(len(pts), APPROACH_STANDOFFS[0])
    sols = solve_hand(spec, X_WH, pts, normals_W, assign, standoff=away, q0=q0)
    short = np.full(len(assign), -1)
    for f, x in enumerate(sols):
        if x is not None and not x.reachable and q0 is not None and q0[f] is not None:
            short[f] = assign[f]
    if (short < 0).all():
        return sols, away
    targets, approaches, slots = [], [], []
    for s in APPROACH_STANDOFFS[1:]:
        t, a, sl = _finger_targets(spec, [(X_WH, short)], pts, normals_W, s)
        targets += t
        approaches += a
        slots += [(s, f) for _, f in sl]
    Q = np.array([np.clip(np.asarray(q0[f], dtype=np.float64), spec.lower, spec.upper)
                  for _, f in slots])
    got = ik_batch(spec, np.array(targets), np.array(approaches), q0=Q)
    for (s, f), x in zip(slots, got, strict=True):  # largest standoff first
        if x.reachable and not sols[f].reachable:
            sols[f], away[assign[f]] = x, s
    return sols, away


def solve_hand(spec: HandSpec, X_WH, points_W, normals_W, assign, standoff=0.0,
               starts: int = 3, q0=None):
    """IK for every assigned finger: tip sphere touching its contact from outside.

    ``standoff`` (m; one, or one per contact) backs the target off along the outward
    normal (approach poses; negative: pressed in).
    ``q0``, optional, is a posture per finger (None where there is none) to start from
    as well: a posture of ``q0`` that already reaches (within ``IK_TOL``, 1 mm) is kept as
    it is, else a finger keeps its answer from ``q0`` when that reaches or is nearer than
    the usual starts' (so that a planner's posture, and the approach to it, stay on one
    branch of the finger's IK).
    """
    if q0 is None:
        return _solve_many(spec, [(X_WH, assign)], points_W, normals_W, standoff, starts)[0]
    targets, approaches, slots = _finger_targets(spec, [(X_WH, assign)], points_W,
                                                 normals_W, standoff)
    warm = [(k, f) for k, (_, f) in enumerate(slots) if q0[f] is not None]
    kept = {}
    if warm:
        Q = np.array([np.clip(np.asarray(q0[f], dtype=np.float64), spec.lower, spec.upper)
                      for _, f in warm])
        T = np.array([targets[k] for k, _ in warm])
        A = np.array([approaches[k] for k, _ in warm])
        p, d, _, _ = _fk_batch(_arrays(spec)[0], Q)
        res = np.linalg.norm(T - p, axis=1)
        for j, (_, f) in enumerate(warm):
            if res[j] < IK_TOL:  # as it is
                mis = float(np.arccos(np.clip(d[j] @ A[j], -1, 1)))
                kept[f] = IKResult(Q[j].copy(), float(res[j]), mis, True)
        again = [j for j, (_, f) in enumerate(warm) if f not in kept]
        got = ik_batch(spec, T[again], A[again], q0=Q[again]) if again else []
    # the usual starts for the rest (each target is solved as if alone)
    rest = np.array([-1 if f in kept else a for f, a in enumerate(assign)])
    sols = _solve_many(spec, [(X_WH, rest)], points_W, normals_W, standoff, starts)[0]
    sols = [kept.get(f, x) for f, x in enumerate(sols)]
    if warm:
        for j, s in zip(again, got, strict=True):
            f = warm[j][1]
            if s.reachable or s.residual <= sols[f].residual:
                sols[f] = s
    return sols
