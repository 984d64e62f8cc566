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

from graspsense.modeling.base.reprs import short_repr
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

    __repr__ = short_repr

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


def _bounded_step(x0, x1, g0, a00, v, lo, hi):
    """A step out of a contact's v bounds cut back to the bound along its direction, or,
    from on the bound, sliding along u alone (an active set)."""
    if v + x1 > hi or v + x1 < lo:
        bound = hi if x1 > 0 else lo
        if abs(bound - v) <= 1e-12:
            return g0 / a00, 0.0
        f = (bound - v) / x1
        return f * x0, f * x1
    return x0, x1


class _Descent:
    """The state of one Contact Geometry run: the contacts, their summed model wrenches
    and slopes, the summed error vector ``S`` and the per-contact trust regions.

    ``S`` is linear in the summed generators ``W``: ``S = sum_i (alpha_i+ + alpha_i-) t_i -
    M W`` with ``M = sum_i t_i t_i^T`` (the clipped parts of the extents add back up), so
    a trial of contact ``j`` changes ``S`` by ``-M dW_j``; the loop needs each contact's
    generators only summed (6 channels), read with their slopes from one set of phases
    (:meth:`~graspsense.modeling.spatial.force_model.Series2D.reader`).
    """

    def __init__(self, problem, uv, series, task, rule, max_step, step_tol, gain_tol):
        self.problem, self.series, self.task, self.rule = problem, series, task, rule
        self.step_tol, self.gain_tol, self.max_step = step_tol, gain_tol, max_step
        self.uv = problem.wrap(uv)
        n = self.n = len(self.uv)
        self.pu, self.pv = problem.periods
        self.trust = [float(max_step)] * n
        self.gens = problem.model_wrench(series, self.uv) if rule == "least" else None
        self.P = task.projector
        dirs = task.directions
        self.a0 = (task.alpha_plus + task.alpha_minus) @ dirs
        self.M = dirs.T @ dirs
        self.read = problem.summed_model(series).reader()
        self.wsum, du, dv = (np.array(x) for x in zip(
            *(self.read(a, b) for a, b in self.uv.tolist()), strict=True))  # (n, D) each
        self.s = self.a0 - self.M @ self.wsum.sum(axis=0)
        self.s2 = float(self.s @ self.s)
        # per contact the rows of J_j^T = [P dW_j/du; P dW_j/dv] (2, D) and J_j^T J_j
        self.Jt = np.stack([du @ self.P, dv @ self.P], axis=1)  # (n, 2, D)
        self.A = (self.Jt @ self.Jt.transpose(0, 2, 1)).tolist()
        self.u_list = self.uv.tolist()
        self.vb = [problem.v_bounds(j) for j in range(n)]
        self.steps = self.refused = 0
        self.path: list = []

    def judge(self, x, j):
        """The model at contact j's trial position x (2,): its summed generators and
        slopes, and S and |S|^2 if it moved there."""
        ws, w_du, w_dv = self.read(x[0], x[1])
        s_new = self.s - self.M @ (ws - self.wsum[j])
        return ws, w_du, w_dv, s_new, float(s_new @ s_new)

    def select(self):
        """The contact to move and its step, by the rule: ``(j, x0, x1, size)``, or None
        when every proposed step has vanished."""
        g = (self.Jt @ self.s).tolist()  # (n, 2): J_j^T S
        best = None
        if self.rule == "least":
            own = [float(np.sum(np.square(task_errors(self.gens[k], self.task))))
                   for k in range(self.n)]
        for k in range(self.n):
            (a00, a01), (a10, a11) = self.A[k]
            g0, g1 = g[k]
            # the damped 2 x 2 normal equations (J^T J + lam I) dx = J^T S, by Cramer
            lam = 1e-9 * max(a00 + a11, 1e-12)
            a00, a11 = a00 + lam, a11 + lam
            det = a00 * a11 - a01 * a10
            x0, x1 = _bounded_step((a11 * g0 - a01 * g1) / det, (a00 * g1 - a10 * g0) / det,
                                   g0, a00, self.u_list[k][1], *self.vb[k])
            size = max(abs(x0) / self.pu, abs(x1) / self.pv)
            if not (size > self.step_tol and self.trust[k] > self.step_tol
                    and x0 * g0 + x1 * g1 > self.gain_tol):
                continue
            key = (g0 * g0 + g1 * g1) if self.rule == "steepest" else own[k]
            if best is None or key > best[0]:
                best = (key, k, x0, x1, size)
        return None if best is None else best[1:]

    def shorter(self, j, x0, x1, size):
        """After the true surface refused a trial the model accepted: each refusal halves
        the trust, and the same contact comes next again (its key does not depend on the
        trust) until a shorter step is accessible or the trust falls below step_tol. The
        trials of those halvings, cast at once; returns the first accessible (1, 2), or
        None."""
        halved, tr, m = [], self.trust[j], 0
        while True:
            tr, m = tr * 0.5, m + 1
            if tr <= self.step_tol:
                break
            if tr < size:  # shorter than the refused trial (else the same one)
                halved.append((m, tr, _trial(self.u_list[j], x0, x1, tr / size, self.pu,
                                             self.pv)[0]))
        ok = self.problem.accessible(np.array([t for _, _, t in halved]).reshape(-1, 2),
                                     [j] * len(halved)) if halved else []
        first = next((i for i, a in enumerate(ok) if a), None)
        if first is None:  # refused at every trust above step_tol
            self.refused += m
            self.trust[j] = tr
            return None
        m, tr, t = halved[first]
        self.refused += m
        self.trust[j] = tr
        return t[None]

    def accept(self, j, trial, ws_new, dw_du, dw_dv, s_new, s2_new) -> None:
        uv = self.uv = self.uv.copy()
        uv[j] = trial[0]
        self.u_list[j] = trial[0].tolist()
        self.wsum[j] = ws_new
        if self.gens is not None:
            self.gens[j] = self.problem.model_wrench(self.series, trial)[0]
        self.s, self.s2 = s_new, s2_new
        self.Jt[j, 0], self.Jt[j, 1] = dw_du @ self.P, dw_dv @ self.P
        self.A[j] = (self.Jt[j] @ self.Jt[j].T).tolist()
        self.steps += 1
        self.trust[j] = min(self.max_step, self.trust[j] * 1.5)
        self.path.append((j, self.u_list[j][0], self.u_list[j][1]))

    def result(self, converged: bool, stopped: bool) -> CG3DResult:
        return CG3DResult(self.uv, self.steps, converged, stopped, self.refused, self.path)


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
    d = _Descent(problem, uv, series, task, rule, max_step, step_tol, gain_tol)
    for _ in range(max_steps):
        best = d.select()
        if best is None:
            return d.result(True, False)
        j, x0, x1, size = best
        trial = _trial(d.u_list[j], x0, x1, min(1.0, d.trust[j] / size), d.pu, d.pv)
        # the model judges a trial first (no ray cast), then the true surface: a trial
        # fails when either refuses it, and either way the trust halves, so the order
        # changes only what is counted as refused
        judged = d.judge(trial[0], j)
        if judged[4] <= d.s2 + 1e-15 and not problem.accessible(trial, [j])[0]:
            trial = d.shorter(j, x0, x1, size)
            if trial is None:
                continue
            judged = d.judge(trial[0], j)
        if judged[4] <= d.s2 + 1e-15:
            d.accept(j, trial, *judged)
            if stop is not None and stop(d.uv):
                return d.result(False, True)
        else:
            d.trust[j] *= 0.5
    return d.result(False, False)
