"""Spatial Pregrasp (docs/design.md section 7): the hand frame moves over its six DOFs,
the fingers closing in the hand frame's xy-plane toward its axis so that the contacts ride
with it (:func:`closing_contacts`), and the move that lowers the task error ``E^2`` most
is taken; the step halves when none does.
"""

from __future__ import annotations

import numpy as np

from graspsense.planning.spatial.problem import SpatialProblem, pose_moves
from graspsense.planning.wrench import error2, task_errors

__all__ = ["closing_contacts", "pregrasp"]


def closing_contacts(problem: SpatialProblem, X_OH: np.ndarray, fingers: int):
    """Where ``fingers`` fingers closing in the hand frame's xy-plane touch the surface.

    Returns
    -------
    (points (F, 3), inward normals (F, 3), ok (F,) bool)
    """
    R, c = X_OH[:3, :3], X_OH[:3, 3]
    psi = 2 * np.pi * np.arange(fingers) / fingers
    radial = np.c_[np.cos(psi), np.sin(psi), np.zeros(fingers)] @ R.T
    far = 4.0 * problem.rho + 1.0
    rays = np.c_[c + far * radial, -radial]
    th, tri = problem.cast_rays(rays)
    ok = tri >= 0
    pts = np.where(ok[:, None], rays[:, :3] + np.where(ok, th, 0.0)[:, None] * rays[:, 3:],
                   np.nan)
    nrm = np.where(ok[:, None], -problem.outward[np.maximum(tri, 0)], np.nan)
    ok &= np.nan_to_num(pts[:, 2], nan=-np.inf) >= problem.base_z + problem.min_height
    return pts, nrm, ok


def _pose_error(problem, X, fingers):
    p, n, ok = closing_contacts(problem, X, fingers)
    if not ok.all():
        return np.inf, p, n
    g = problem.contact_wrenches(p, n).reshape(-1, 6)
    ep, em = task_errors(g, problem.task)
    return error2(ep, em), p, n


def pregrasp(problem: SpatialProblem, X_OH: np.ndarray, fingers: int,
                max_iters: int = 60, step_m: float | None = None, step_rad: float = 0.2,
                min_step: float = 1e-3):
    """Pregrasp over the six hand-frame DOFs (module doc).

    Returns
    -------
    (X_OH (4, 4), points (F, 3), normals (F, 3), E^2, iterations)
    """
    step_m = 0.25 * problem.rho if step_m is None else step_m
    X = np.array(X_OH, dtype=np.float64)
    e, p, n = _pose_error(problem, X, fingers)
    it = 0
    scale = 1.0
    while it < max_iters and scale * max(step_m / problem.rho, step_rad) > min_step:
        it += 1
        best = (e, None)
        for Y in pose_moves(X, scale * step_m, scale * step_rad):
            ey, py, ny = _pose_error(problem, Y, fingers)
            if ey < best[0] - 1e-12:
                best = (ey, (Y, py, ny))
        if best[1] is None:
            scale *= 0.5
            continue
        e = best[0]
        X, p, n = best[1]
    return X, p, n, e, it
