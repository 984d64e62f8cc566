"""Principal kinematic axes as wrenches: what the fingers can push with (docs/design.md
section 7, the PKA behaviour).

A finger with tip Jacobian ``J = U S V^T`` (base frame) moves its tip fastest along
``u_1`` (velocity gain ``sigma_1``); by the duality of velocity and force, unit joint
torques give tip forces along the same axes with the reciprocal gains ``1 / sigma_i``:
the force ellipsoid. At its contact the finger can therefore apply the forces
``+- u_i / sigma_i`` (world frame), and the object feels the wrenches
``(f, r x f)`` (moments about the problem's origin, over its radius ``rho`` as
everywhere in 3-D). Those ``6`` wrenches per finger are the hand's *PKA wrenches*. Their
extents along the task directions give task errors exactly as the contacts' generators
do; the PKA behaviour moves the palm, fingertips held on their contacts, to the pose whose
PKA wrenches leave the smallest squared task error, that is whose strong force axes line
up with what the task asks for.
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.hand import HandSpec, finger_base, jacobian
from graspsense.planning.spatial.manipulability import palm_search
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import error2, task_errors

__all__ = ["pka_wrenches", "pka_error2", "align_pka"]


def pka_wrenches(spec: HandSpec, X_OH: np.ndarray, points: np.ndarray, assign, joints,
                 origin: np.ndarray, rho: float) -> np.ndarray:
    """The PKA wrenches (6 per assigned finger, (k, 6)) of a posture (module doc).

    Parameters
    ----------
    X_OH : ndarray, shape (4, 4)
        Palm pose in the object frame.
    points : ndarray, shape (n, 3)
        Contacts (object frame, m); finger ``f`` holds ``points[assign[f]]``.
    joints : list of ndarray (J,) or None
    origin : ndarray, shape (3,)
        Moment origin (m).
    rho : float
        Moment scale (m).
    """
    out = []
    for f, c in enumerate(assign):
        if c < 0 or joints[f] is None:
            continue
        R = (X_OH @ finger_base(spec, f))[:3, :3]
        u, s, _ = np.linalg.svd(jacobian(spec, joints[f]), full_matrices=False)
        forces = (R @ (u / np.maximum(s, 1e-9))).T  # (3, 3): rows u_i / sigma_i, object
        forces = np.r_[forces, -forces]
        r = points[c] - origin
        out.append(np.c_[forces, np.cross(r, forces) / rho])
    return np.concatenate(out) if out else np.zeros((0, 6))


def pka_error2(task: Task, wrenches: np.ndarray) -> float:
    """Squared task error ``E^2`` of the PKA wrenches, normalised by their total size (so
    that pressing harder everywhere is not mistaken for alignment)."""
    if len(wrenches) == 0:
        return float("inf")
    scale = float(np.max(np.linalg.norm(wrenches, axis=1)))
    ep, em = task_errors(wrenches / max(scale, 1e-12), task)
    return error2(ep, em)


def align_pka(spec: HandSpec, task: Task, X_OH, points, normals_in, assign, joints,
              origin, rho, **search):
    """The PKA behaviour: the palm pose (fingertips held) whose PKA wrenches leave the
    smallest :func:`pka_error2`. Returns ``(X_OH, joints, E^2, trace)``."""
    def score(X, q):
        return -pka_error2(task, pka_wrenches(spec, X, points, assign, q, origin, rho))

    X, q, m, trace = palm_search(spec, X_OH, points, normals_in, assign, joints, score,
                                 **search)
    return X, q, -m, [-t for t in trace]
