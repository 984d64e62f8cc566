"""Contact Geometry in 3-D: migrating contacts over ``(u, v)`` (docs/design.md section 7).

For contact ``j`` the force model gives its generators' derivatives along both surface
coordinates; summed over the generators and projected on the task subspace they form the
``D x 2`` matrix ``J_j = [P dW_j/du, P dW_j/dv]``. With ``S`` the sum of the ``2N`` error
vectors, the first-order model of the error after a move ``dx = (du, dv)`` is
``|S - J_j dx|^2``; its minimiser is the optimal step of docs/design.md generalised to two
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

from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import task_errors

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
        Trial positions the model accepted but the true surface refused (inaccessible).
    path : list of (int, float, float)
        ``(contact, u, v)`` after each accepted step.
    """

    uv: np.ndarray
    steps: int
    converged: bool
    stopped: bool
    rejected_inaccessible: int
    path: list = field(default_factory=list)


def _trial(x, x0, x1, f, pu, pv) -> np.ndarray:
    """The position (1, 2) a fraction ``f`` of the step ``(x0, x1)`` from ``x`` (u wraps,
    v is clamped to its period)."""
    return np.array([[(x[0] + f * x0) % pu, min(max(x[1] + f * x1, 0.0), pv)]])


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
    pu, pv = problem.periods
    trust = [float(max_step)] * n
    # the loop needs each contact's generators only summed (W_j, D = 6), so it reads a
    # 6-channel series of the summed scaled model wrenches; the least-registered rule
    # also keeps the generators for each contact's own errors
    ssum = problem.summed_model(series)
    gens = problem.model_wrench(series, uv) if rule == "least" else None  # (n, G, D)
    P = task.projector
    # S = sum of the error vectors is linear in the summed generators W:
    # S = sum_i (alpha_i+ + alpha_i-) t_i - M W, M = sum_i t_i t_i^T (the clipped parts
    # of the extents add back up), so a trial of contact j changes S by -M dW_j
    dirs = task.directions
    a0 = (task.alpha_plus + task.alpha_minus) @ dirs
    M = dirs.T @ dirs
    read = ssum.reader()  # (u, v) -> W_j and its slopes, from one set of phases
    # per contact W_j and its slopes
    wsum, du, dv = (np.array(x) for x in zip(*(read(a, b) for a, b in uv.tolist()),
                                               strict=True))  # (n, D) each
    s = a0 - M @ wsum.sum(axis=0)
    s2 = float(s @ s)
    # per contact the rows of J_j^T = [P dW_j/du; P dW_j/dv] (2, D) and J_j^T J_j (2, 2)
    Jt = np.stack([du @ P, dv @ P], axis=1)  # (n, 2, D)
    A = (Jt @ Jt.transpose(0, 2, 1)).tolist()
    u_list = uv.tolist()
    vb = [problem.v_bounds(j) for j in range(n)]

    def judge(x, j, s):
        """The model at contact j's trial position x (2,): its summed generators and
        slopes, and S and |S|^2 if it moved there."""
        ws, w_du, w_dv = read(x[0], x[1])
        s_new = s - M @ (ws - wsum[j])
        return ws, w_du, w_dv, s_new, float(s_new @ s_new)

    steps = refused = 0
    path: list = []
    for _ in range(max_steps):
        g = (Jt @ s).tolist()  # (n, 2): J_j^T S
        best = None
        if rule == "least":
            own = [float(np.sum(np.square(task_errors(gens[k], task)))) for k in range(n)]
        for k in range(n):
            (a00, a01), (a10, a11) = A[k]
            g0, g1 = g[k]
            # the damped 2 x 2 normal equations (J^T J + lam I) dx = J^T S, by Cramer
            lam = 1e-9 * max(a00 + a11, 1e-12)
            a00, a11 = a00 + lam, a11 + lam
            det = a00 * a11 - a01 * a10
            x0, x1 = (a11 * g0 - a01 * g1) / det, (a00 * g1 - a10 * g0) / det
            # a step out of the contact's v bounds is cut back to the bound along its
            # direction, or, from on the bound, slides along u alone (an active set)
            v, (lo, hi) = u_list[k][1], vb[k]
            if v + x1 > hi or v + x1 < lo:
                bound = hi if x1 > 0 else lo
                if abs(bound - v) <= 1e-12:
                    x0, x1 = g0 / a00, 0.0
                else:
                    f = (bound - v) / x1
                    x0, x1 = f * x0, f * x1
            size = max(abs(x0) / pu, abs(x1) / pv)
            if not (size > step_tol and trust[k] > step_tol and x0 * g0 + x1 * g1 > gain_tol):
                continue
            key = (g0 * g0 + g1 * g1) if rule == "steepest" else own[k]
            if best is None or key > best[0]:
                best = (key, k, x0, x1, size)
        if best is None:
            return CG3DResult(uv, steps, True, False, refused, path)
        _, j, x0, x1, size = best
        trial = _trial(u_list[j], x0, x1, min(1.0, trust[j] / size), pu, pv)
        # the model judges a trial first (no ray cast), then the true surface: a trial
        # fails when either refuses it, and either way the trust halves, so the order
        # changes only what is counted as refused
        ws_new, dw_du, dw_dv, s_new, s2_new = judge(trial[0], j, s)
        if s2_new <= s2 + 1e-15 and not problem.accessible(trial, [j])[0]:
            # each refusal halves the trust, and the same contact comes next again (its
            # key does not depend on the trust) until a shorter step is accessible or the
            # trust falls below step_tol: the trials of those halvings, cast at once
            halved, tr, m = [], trust[j], 0
            while True:
                tr, m = tr * 0.5, m + 1
                if tr <= step_tol:
                    break
                if tr < size:  # shorter than the refused trial (else the same one)
                    halved.append((m, tr, _trial(u_list[j], x0, x1, tr / size, pu, pv)[0]))
            ok = problem.accessible(np.array([t for _, _, t in halved]).reshape(-1, 2),
                                    [j] * len(halved)) if halved else []
            first = next((i for i, a in enumerate(ok) if a), None)
            if first is None:  # refused at every trust above step_tol
                refused += m
                trust[j] = tr
                continue
            m, tr, t = halved[first]
            refused += m
            trust[j] = tr
            trial = t[None]
            ws_new, dw_du, dw_dv, s_new, s2_new = judge(t, j, s)
        if s2_new <= s2 + 1e-15:
            uv = uv.copy()
            uv[j] = trial[0]
            u_list[j] = trial[0].tolist()
            wsum[j] = ws_new
            if gens is not None:
                gens[j] = problem.model_wrench(series, trial)[0]
            s, s2 = s_new, s2_new
            Jt[j, 0], Jt[j, 1] = dw_du @ P, dw_dv @ P
            A[j] = (Jt[j] @ Jt[j].T).tolist()
            steps += 1
            trust[j] = min(max_step, trust[j] * 1.5)
            path.append((j, u_list[j][0], u_list[j][1]))
            if stop is not None and stop(uv):
                return CG3DResult(uv, steps, False, True, refused, path)
        else:
            trust[j] *= 0.5
    return CG3DResult(uv, steps, False, False, refused, path)
