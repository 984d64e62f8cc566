"""Manipulability of the hand (docs/design.md section 7).

- *Principal kinematic axes*: the SVD ``J = U S V^T`` of a finger's tip Jacobian (3 x
  joints); the axes are ``sigma_i u_i``. The *finger index* is ``prod sigma_i`` (for a
  square Jacobian ``|det J|``; in general ``sqrt(det J J^T)``, Yoshikawa's measure).
- *Joint-limit weight*: ``prod_k cos(2 pi ((q_k - q_k,nom) / (q_k,max - q_k,min))^2)``:
  1 at the nominal posture, 0 at a limit when the nominal posture is mid-range.
- *Hand index*: ``M_hand = 1 / sum_i 1 / M_i`` over the fingers' weighted indices (the
  parallel-resistance combination: the weakest finger dominates; 0 if any is 0).
- *The field*: offline, over each finger's workspace in bins (6.35 mm by default), the
  best weighted index and the joint configuration that attains it, from a grid over the
  joint ranges; stored on disk under a key of the hand's parameters, so it is rebuilt
  when the hand changes and reused otherwise.
- *The behaviour*: with fingertips held on their contacts, enumerate hand-frame moves
  (a step along and about each palm axis), solve each finger's IK to its contact, and
  take the move with the best hand index while every finger still reaches; repeat until
  no move improves.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from graspsense.modeling.hand import HandSpec, finger_base, fk, ik_batch, jacobian
from graspsense.planning.spatial.problem import pose_moves

__all__ = ["principal_axes", "finger_index", "joint_limit_weight", "hand_index",
           "ManipulabilityField", "build_field", "load_field", "hold_contacts", "palm_search",
           "pose_hand_index", "improve_hand_pose"]


def principal_axes(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values (r,) and principal kinematic axes ``sigma_i u_i`` (3, r) of a tip
    Jacobian (3, n)."""
    J = np.asarray(J, dtype=np.float64)
    if J.ndim != 2:
        raise ValueError(f"a Jacobian must be 2-D, got shape {J.shape}")
    u, s, _ = np.linalg.svd(J, full_matrices=False)
    return s, u * s


def finger_index(J: np.ndarray) -> float:
    """``prod sigma_i`` of a tip Jacobian (3, n)."""
    s, _ = principal_axes(J)
    return float(np.prod(s))


def joint_limit_weight(q, lower, upper, nominal=None) -> float:
    """The joint-limit coefficient of a posture (module doc)."""
    q, lo, hi = (np.asarray(x, dtype=np.float64) for x in (q, lower, upper))
    if np.any(hi <= lo):
        raise ValueError("every joint needs upper > lower")
    nom = 0.5 * (lo + hi) if nominal is None else np.asarray(nominal, dtype=np.float64)
    x = (q - nom) / (hi - lo)
    return float(np.prod(np.cos(2 * np.pi * x**2)))


def hand_index(indices) -> float:
    """Parallel-resistance combination ``1 / sum 1 / M_i`` (0 if any ``M_i`` is 0)."""
    m = np.asarray(indices, dtype=np.float64)
    if m.size == 0 or np.any(m < 0):
        raise ValueError("hand index needs one non-negative index per finger")
    if np.any(m == 0):
        return 0.0
    return float(1.0 / np.sum(1.0 / m))


def _weighted(spec: HandSpec, q) -> float:
    return finger_index(jacobian(spec, q)) * max(
        joint_limit_weight(q, spec.lower, spec.upper, spec.nominal), 0.0)


@dataclass
class ManipulabilityField:
    """Best weighted finger index per workspace bin, in the finger base frame.

    Attributes
    ----------
    origin : ndarray, shape (3,)
        Centre of bin (0, 0, 0), m.
    bin : float
        Bin edge, m.
    index : ndarray, shape (nx, ny, nz)
        Best weighted index (0 where no configuration lands).
    joints : ndarray, shape (nx, ny, nz, J)
        The configuration attaining it.
    key : str
        Hash of the hand's parameters and the bin.
    """

    origin: np.ndarray
    bin: float
    index: np.ndarray
    joints: np.ndarray
    key: str

    def lookup(self, p_B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index (k,) and joints (k, J) of the bins holding points (k, 3); 0 outside."""
        p = np.atleast_2d(np.asarray(p_B, dtype=np.float64))
        idx = np.rint((p - self.origin) / self.bin).astype(int)
        shape = np.array(self.index.shape)
        ok = np.all((idx >= 0) & (idx < shape), axis=1)
        val = np.zeros(len(p))
        q = np.zeros((len(p), self.joints.shape[-1]))
        val[ok] = self.index[tuple(idx[ok].T)]
        q[ok] = self.joints[tuple(idx[ok].T)]
        return val, q


def _key(spec: HandSpec, bin_size: float, steps: int) -> str:
    text = json.dumps({"hand": asdict(spec), "bin": bin_size, "steps": steps},
                      sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def build_field(spec: HandSpec, bin_size: float = 0.00635, steps: int = 9
                ) -> ManipulabilityField:
    """Sample every joint on ``steps`` values over its range and keep, per bin, the best
    weighted index (module doc)."""
    grids = [np.linspace(lo, hi, steps) for lo, hi in zip(spec.lower, spec.upper,
                                                          strict=True)]
    Q = np.stack(np.meshgrid(*grids, indexing="ij"), -1).reshape(-1, spec.joints_per_finger)
    P = np.array([fk(spec, q)[0] for q in Q])
    W = np.array([_weighted(spec, q) for q in Q])
    lo = P.min(axis=0)
    idx = np.rint((P - lo) / bin_size).astype(int)
    shape = tuple(idx.max(axis=0) + 1)
    index = np.zeros(shape)
    joints = np.zeros(shape + (spec.joints_per_finger,))
    order = np.argsort(W)  # ascending: the best written last
    for k in order:
        t = tuple(idx[k])
        index[t] = W[k]
        joints[t] = Q[k]
    return ManipulabilityField(lo, float(bin_size), index, joints,
                               _key(spec, bin_size, steps))


def load_field(spec: HandSpec, cache_dir=None, bin_size: float = 0.00635, steps: int = 9
               ) -> ManipulabilityField:
    """The field for this hand from the on-disk cache (``cache_dir``, default
    ``$GRASPSENSE_CACHE`` or ``~/.cache/graspsense``), built and stored when missing,
    unreadable or damaged, or when the hand changed (the file name carries the key)."""
    from graspsense.modeling.base.checks import load_npz
    from graspsense.modeling.base.files import save_npz

    d = Path(cache_dir or os.environ.get("GRASPSENSE_CACHE",
                                         Path.home() / ".cache" / "graspsense"))
    key = _key(spec, bin_size, steps)
    path = d / f"manipulability-{key}.npz"
    if path.exists():
        try:
            z = load_npz(path, "manipulability cache")
            return ManipulabilityField(z["origin"], float(z["bin"]), z["index"], z["joints"],
                                       key)
        except (ValueError, KeyError, TypeError, IndexError):
            pass  # a damaged cache is rebuilt, below
    f = build_field(spec, bin_size, steps)
    save_npz(path, origin=f.origin, bin=np.array(f.bin), index=f.index, joints=f.joints)
    return f


def hold_contacts(spec: HandSpec, X_OH, points, normals_in, assign, q0):
    """Joints per finger (None for idle ones) holding every assigned fingertip on its
    contact from the palm pose ``X_OH``, warm-started from ``q0``; None if any fails."""
    return hold_contacts_many(spec, [X_OH], points, normals_in, assign, q0)[0]


def hold_contacts_many(spec: HandSpec, poses, points, normals_in, assign, q0) -> list:
    """:func:`hold_contacts` from each palm pose (4, 4) of ``poses``, the fingers of all
    of them in one IK batch (:func:`modeling.hand.ik_batch`)."""
    fingers = [f for f, c in enumerate(assign) if c >= 0]
    if not fingers:
        return [[None] * len(assign) for _ in poses]
    targets = []
    B_inv = {f: np.linalg.inv(finger_base(spec, f)) for f in fingers}  # X_BH per finger
    for X in poses:
        X_HO = np.linalg.inv(X)
        for f in fingers:
            c = assign[f]
            T = B_inv[f] @ X_HO
            targets.append(T[:3, :3] @ (points[c] - spec.tip_radius * normals_in[c]) + T[:3, 3])
    sols = ik_batch(spec, np.array(targets), None,
                    q0=np.array([q0[f] for _ in poses for f in fingers]), starts=1)
    out = []
    for i in range(len(poses)):
        mine = sols[i * len(fingers):(i + 1) * len(fingers)]
        if not all(s.reachable for s in mine):
            out.append(None)
            continue
        qs = [None] * len(assign)
        for f, s in zip(fingers, mine, strict=True):
            qs[f] = s.q
        out.append(qs)
    return out


def palm_search(spec: HandSpec, X_OH, points, normals_in, assign, joints, score,
                step_m: float = 0.005, step_rad: float = 0.08, max_iters: int = 20):
    """Hill-climb the palm pose with fingertips held: a step along and about each palm
    axis, the move with the best ``score(X_OH, joints)`` (higher is better) while every
    finger reaches, until none improves. Returns ``(X_OH, joints, score, trace)``. The
    twelve moves' fingers are solved together, one IK batch per step."""
    X = np.array(X_OH, dtype=np.float64)
    q = hold_contacts(spec, X, points, normals_in, assign, list(joints)) or list(joints)
    m = score(X, q)
    trace = [m]
    for _ in range(max_iters):
        best = (m, None)
        moves = list(pose_moves(X, step_m, step_rad))
        for Y, qy in zip(moves, hold_contacts_many(spec, moves, points, normals_in, assign,
                                                   q), strict=True):
            if qy is None:
                continue
            my = score(Y, qy)
            if my > best[0] + 1e-15:
                best = (my, (Y, qy))
        if best[1] is None:
            break
        m = best[0]
        X, q = best[1]
        trace.append(m)
    return X, q, m, trace


def pose_hand_index(spec: HandSpec, joints) -> float:
    """Hand index of a posture: the parallel-resistance combination of the fingers'
    weighted indices (idle fingers left out)."""
    return hand_index([_weighted(spec, q) for q in joints if q is not None])


def improve_hand_pose(spec: HandSpec, X_OH, points, normals_in, assign, joints,
                      step_m: float = 0.005, step_rad: float = 0.08, max_iters: int = 20):
    """The Manipulability behaviour (module doc): returns ``(X_OH, joints, index, trace)``
    with ``trace`` the hand index after each accepted move."""
    return palm_search(spec, X_OH, points, normals_in, assign, joints,
                       lambda X, q: pose_hand_index(spec, q), step_m, step_rad, max_iters)
