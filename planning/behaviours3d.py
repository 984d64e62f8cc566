"""Contact Geometry in 3-D: migrating contacts over ``(u, v)`` (DESIGN.md section 7).

For contact ``j`` the force model gives its generators' derivatives along both surface
coordinates; summed over the generators and projected on the task subspace they form the
``D x 2`` matrix ``J_j = [P dW_j/du, P dW_j/dv]``. With ``S`` the sum of the ``2N`` error
vectors, the first-order model of the error after a move ``dx = (du, dv)`` is
``|S - J_j dx|^2``; its minimiser is the optimal step of DESIGN.md generalised to two
coordinates, ``dx = (J_j^T J_j)^-1 J_j^T S`` (the planar rule ``<dw/du, S> / |dw/du|^2``
along each coordinate alone), damped where ``J_j`` is near singular. Steps are bounded by
a per-contact trust region in units of the coordinates' periods, which grows after an
accepted step and halves after a rejected one; a step is accepted when the model's
``|S|^2`` does not grow and the new position is accessible on the true surface. One
contact moves at a time, chosen by a nested-optimality rule: ``steepest`` (largest
``|J_j^T S|``) or ``least`` (the contact whose own generators leave the largest task
error). Only the moved contact is re-evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spatial import SpatialProblem
from .tasks import Task
from .wrench import task_errors

__all__ = ["CG3DResult", "contact_geometry_3d"]


@dataclass
class CG3DResult:
    """Outcome of one 3-D Contact Geometry run.

    Attributes
    ----------
    uv : ndarray, shape (n, 2)
    steps : int
        Accepted steps.
    converged, stopped : bool
    rejected_inaccessible : int
        Trial positions refused because the surface there is inaccessible.
    path : list of (int, float, float)
        ``(contact, u, v)`` after each accepted step.
    """

    uv: np.ndarray
    steps: int
    converged: bool
    stopped: bool
    rejected_inaccessible: int
    path: list = field(default_factory=list)


def _summed_error(gens: np.ndarray, task: Task) -> np.ndarray:
    ep, em = task_errors(gens.reshape(-1, gens.shape[-1]), task)
    return (ep + em) @ task.directions


def contact_geometry_3d(problem: SpatialProblem, uv, series=None, task: Task | None = None,
                        rule: str = "steepest", max_steps: int = 400,
                        max_step: float = 1 / 16, step_tol: float = 1e-4,
                        gain_tol: float = 1e-10, stop=None) -> CG3DResult:
    """Run Contact Geometry over ``(u, v)`` until the proposed steps vanish.

    Parameters
    ----------
    uv : array_like, shape (n, 2)
        Starting coordinates (accessible).
    series : Series2D, optional
        The model descended (default: the problem's final model).
    max_step : float
        Largest move per step, as a fraction of each coordinate's period.
    step_tol : float
        Converged when every proposed step (in periods) is below this ...
    gain_tol : float
        ... or predicts a reduction of ``|S|^2`` below this.
    stop : callable(uv) -> bool, optional
        Checked after each accepted step; True ends the run.
    """
    if rule not in ("steepest", "least"):
        raise ValueError(f"unknown contact-selection rule '{rule}'; expected steepest or least")
    series = problem.model() if series is None else series
    task = problem.task if task is None else task
    uv = problem.wrap(uv)
    n = len(uv)
    per = np.array(problem.periods)
    trust = np.full(n, float(max_step))
    gens = problem.model_wrench(series, uv)  # (n, G, D)
    du, dv = problem.model_gradient(series, uv)
    P = task.projector
    steps = refused = 0
    path: list = []

    def jac(j):
        return np.stack([du[j].sum(axis=0) @ P, dv[j].sum(axis=0) @ P], axis=1)  # (D, 2)

    J = [jac(j) for j in range(n)]
    s = _summed_error(gens, task)
    for _ in range(max_steps):
        drive = np.array([np.linalg.norm(Jj.T @ s) for Jj in J])
        props = []
        for j in range(n):
            A = J[j].T @ J[j]
            lam = 1e-9 * max(float(np.trace(A)), 1e-12)
            dx = np.linalg.solve(A + lam * np.eye(2), J[j].T @ s)
            props.append(dx)
        props = np.array(props)  # (n, 2), in coordinate units
        size = np.max(np.abs(props) / per, axis=1)
        gain = np.einsum("ij,ij->i", props, np.array([Jj.T @ s for Jj in J]))
        live = (size > step_tol) & (trust > step_tol) & (gain > gain_tol)
        if not live.any():
            return CG3DResult(uv, steps, True, False, refused, path)
        if rule == "steepest":
            j = int(np.argmax(np.where(live, drive, -np.inf)))
        else:
            own = np.array([float(np.sum(np.square(task_errors(gens[k], task))))
                            for k in range(n)])
            j = int(np.argmax(np.where(live, own, -np.inf)))
        dx = props[j]
        if size[j] > trust[j]:
            dx = dx * (trust[j] / size[j])
        trial = problem.wrap(uv[j] + dx)[0]
        if not problem.accessible(trial[None], [j])[0]:
            trust[j] *= 0.5
            refused += 1
            continue
        g_new = problem.model_wrench(series, trial[None])[0]
        trial_gens = gens.copy()
        trial_gens[j] = g_new
        s_new = _summed_error(trial_gens, task)
        if float(s_new @ s_new) <= float(s @ s) + 1e-15:
            uv = uv.copy()
            uv[j] = trial
            gens, s = trial_gens, s_new
            a, b = problem.model_gradient(series, trial[None])
            du[j], dv[j] = a[0], b[0]
            J[j] = jac(j)
            steps += 1
            trust[j] = min(max_step, trust[j] * 1.5)
            path.append((j, float(trial[0]), float(trial[1])))
            if stop is not None and stop(uv):
                return CG3DResult(uv, steps, False, True, refused, path)
        else:
            trust[j] *= 0.5
    return CG3DResult(uv, steps, False, False, refused, path)
