"""Planar grasp behaviours: Contact Geometry (with subtasks) and the first-order model it
shares with Pregrasp (:mod:`graspsense.planning.planar.pregrasp`; docs/design.md 7).

Every behaviour controls one descriptor with one subset of the degrees of freedom, using
the first-order model of how the summed error vector ``S = sum_k e_k`` changes:

    |S(x + dx)|^2 ~ |S - dx P dW/dx|^2,  dx_opt = <P dW/dx, S> / |P dW/dx|^2,

``P`` the projection on the task subspace and ``W`` the summed generator wrenches of the
grasp. Steps are bounded by a per-DOF trust radius that grows on success and halves when
a step does not lower ``|S|^2`` (a step across a discontinuity of an exact polygon model
can overshoot).

*Contact Geometry* moves one contact along the surface (``x = u``); which one is the
nested-optimality rule: ``steepest`` (largest ``|<S, P dW_j/du>|``) or ``least``
(least registered: the contact whose own generators leave the largest squared task
error). *Subtasks* make the rule see a symmetric axis that no contact spans: on a
deficient axis ``t_i`` each contact gets one side, ``(alpha_i+, 0)`` or ``(0, alpha_i-)``,
and is driven by the uncovered part of that side only; a covered grasp of deficient rank
gets the same along the direction its generators miss.

When Contact Geometry and the subtasks stall short of the goal, the state machine slides
or relocates one contact on the true geometry
(:mod:`graspsense.planning.planar.placement`).

*Pregrasp* (its own module) moves the hand frame with the same model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.modeling.base.tolerances import GAIN_TOL, STEP_TOL
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import task_errors

__all__ = [
    "summed_errors",
    "CGResult",
    "contact_geometry",
    "migration_field",
    "assign_subtasks",
    "Subtask",
    "SELECTION_RULES",
]

SELECTION_RULES = ("steepest", "least")


def summed_errors(task: Task, gens: np.ndarray, subtasks: list | None) -> np.ndarray:
    """Per-contact summed error vectors S_j, shape (n, D).

    Parameters
    ----------
    gens : ndarray, shape (n, G, D)
        Generator wrenches of every contact.
    subtasks : list of Subtask, optional

    Without subtasks every contact sees the same ``S = sum_k e_k``. Along a subtask's
    direction ``d`` contact j sees instead the uncovered part of its own one-sided
    subtask: ``max(0, target_j - <w_j, d>)`` on the ``+`` side, ``min(0, ...)`` on the
    ``-`` side; the rest of ``S`` is unchanged.
    """
    n = gens.shape[0]
    ep, em = task_errors(gens.reshape(-1, gens.shape[2]), task)
    s = np.repeat(((ep + em) @ task.directions)[None, :], n, axis=0)  # (n, D)
    for sub in subtasks or ():
        d = sub.direction
        gap = sub.targets - gens.sum(axis=1) @ d  # (n,)
        own = np.where(sub.signs > 0, np.maximum(gap, 0.0), np.minimum(gap, 0.0))
        s += (own - s @ d)[:, None] * d
    return s


@dataclass(frozen=True)
class Subtask:
    """One-sided subtasks along one direction the grasp does not yet span.

    Attributes
    ----------
    direction : ndarray, shape (D,)
        Unit direction in wrench space (a deficient task axis, or the direction a
        rank-deficient grasp cannot push along).
    signs : ndarray, shape (n,)
        +1 for contacts asked to push along ``direction``, -1 for those asked against it.
    targets : ndarray, shape (n,)
        Each contact's own signed target for ``<w_j, direction>``.
    """

    direction: np.ndarray
    signs: np.ndarray
    targets: np.ndarray


def _drives(problem: PlanarProblem, model, us: np.ndarray, task: Task, subtasks,
            gens=None, dws=None, s=None):
    """Proposed steps (n,), drives <S_j, P dW_j> (n,) and S (n, D) for every contact.

    ``gens`` and ``dws`` (n, G, D), the model's wrenches and derivatives at ``us``, are
    evaluated when not given (Contact Geometry keeps them and updates one row a step), and
    so is ``s``, the summed errors of ``gens`` (Contact Geometry keeps those of its last
    accepted trial).
    """
    gens = model.wrench(us) if gens is None else gens
    dws = model.dwrench(us) if dws is None else dws
    s = summed_errors(task, gens, subtasks) if s is None else s
    dw = task.project(dws.sum(axis=1))  # (n, D)
    denom = np.einsum("ij,ij->i", dw, dw)
    drive = np.einsum("ij,ij->i", dw, s)
    tiny = 1e-18
    step = np.where(denom > tiny, drive / np.maximum(denom, tiny), 0.0)
    return step, drive, s


def _own_error2(gens: np.ndarray, task: Task) -> np.ndarray:
    """Squared task error each contact's own generators leave, (n,); gens (n, G, D)."""
    out = np.empty(gens.shape[0])
    for j in range(gens.shape[0]):
        ep, em = task_errors(gens[j], task)
        out[j] = ep @ ep + em @ em
    return out


@dataclass
class CGResult:
    """Outcome of one Contact Geometry run.

    Attributes
    ----------
    us : ndarray, shape (n,)
        Final surface coordinates.
    steps : int
        Accepted steps.
    converged : bool
        Every proposed step fell below tolerance (or its trust radius vanished).
    stopped : bool
        The ``stop`` callback ended the run (e.g. the goal was reached).
    constraint_hits : int
        Steps cut short by an inaccessible arc or a contact range.
    path : list of (int, float)
        ``(contact, u)`` after each accepted step, for plotting migration paths.
    """

    __repr__ = short_repr

    us: np.ndarray
    steps: int
    converged: bool
    stopped: bool
    constraint_hits: int
    path: list = field(default_factory=list)


def contact_geometry(problem: PlanarProblem, us, model=None, task: Task | None = None,
                     rule: str = "steepest", subtasks=None, max_steps: int = 2000,
                     max_step: float | None = None, stop=None,
                     step_tol: float = STEP_TOL, gain_tol: float = GAIN_TOL) -> CGResult:
    """Run Contact Geometry until the proposed steps vanish.

    Parameters
    ----------
    problem : PlanarProblem
    us : array_like, shape (n,)
        Starting surface coordinates.
    model : force model, optional
        The model the behaviour descends (default: the problem's).
    task : Task, optional
        Default: the problem's task.
    rule : {"steepest", "least"}
        Nested-optimality contact selection.
    subtasks : list of Subtask, optional
        One-sided subtasks, see :func:`assign_subtasks`.
    max_steps : int
        Bound on proposed steps (accepted or rejected).
    max_step : float, optional
        Largest move per step in arc length (default ``L / 16``).
    stop : callable(us) -> bool, optional
        Checked after each accepted step; True ends the run.
    step_tol : float
        Converged when every proposed step is below ``step_tol * L`` ...
    gain_tol : float
        ... or predicts a reduction of ``|S|^2`` below ``gain_tol`` (the first-order
        model's ``<P dW, S>^2 / |P dW|^2``).
    """
    if rule not in SELECTION_RULES:
        raise ValueError(f"unknown contact-selection rule '{rule}'; expected steepest or least")
    model = problem.model() if model is None else model
    task = problem.task if task is None else task
    us = np.array(us, dtype=np.float64)
    length = problem.length
    max_step = length / 16 if max_step is None else max_step
    tol = step_tol * length
    if rule == "steepest" and task.dim == 3:
        return _cg_floats(problem, model, us, task, subtasks, max_steps, max_step, stop, tol,
                          gain_tol)
    return _cg_general(problem, model, us, task, rule, subtasks, max_steps, max_step, stop,
                       tol, gain_tol)


def _cg_general(problem: PlanarProblem, model, us: np.ndarray, task: Task, rule: str,
                subtasks, max_steps: int, max_step: float, stop, tol: float,
                gain_tol: float) -> CGResult:
    """Contact Geometry in numpy for any rule and dimension: every error recomputed from
    all generators after each trial (the reference the float loop is tested against)."""
    n = len(us)
    length = problem.length
    trust = np.full(n, max_step)
    steps = hits = 0
    path: list = []
    gens = model.wrench(us)  # kept current: a step re-evaluates only the moved contact
    dws = model.dwrench(us)
    s = None
    for _ in range(max_steps):
        step, drive, s = _drives(problem, model, us, task, subtasks, gens, dws, s)
        gain = drive * step
        live = (np.abs(step) > tol) & (trust > tol) & (gain > gain_tol)
        if not np.any(live):
            return CGResult(us, steps, True, False, hits, path)
        if rule == "steepest":
            j = int(np.argmax(np.where(live, np.abs(drive), -np.inf)))
        else:
            own = _own_error2(gens, task)
            j = int(np.argmax(np.where(live, own, -np.inf)))
        du = max(-trust[j], min(trust[j], float(step[j])))
        u_new, hit = problem.constraints.move(us[j], du, j)
        if hit and _pressed(us[j], u_new, length, tol):
            trust[j] = 0.0  # pressed against a constraint: this contact is done
            hits += 1
            continue
        trial = us.copy()
        trial[j] = u_new
        w_new, dw_new = _at(model, u_new)
        before = float(s[j] @ s[j])
        trial_gens = gens.copy()
        trial_gens[j] = w_new
        trial_s = summed_errors(task, trial_gens, subtasks)
        after_s = trial_s[j]
        if float(after_s @ after_s) <= before + 1e-15:
            us = trial
            gens = trial_gens
            s = trial_s
            dws[j] = dw_new
            steps += 1
            hits += int(hit)
            trust[j] = min(max_step, trust[j] * 1.5)
            path.append((j, float(u_new)))
            if stop is not None and stop(us):
                return CGResult(us, steps, False, True, hits, path)
        else:
            trust[j] *= 0.5
    return CGResult(us, steps, False, False, hits, path)


def _pressed(u: float, u_new: float, length: float, tol: float) -> bool:
    """A constrained move that went (almost) nowhere: the contact sits on the constraint."""
    half = 0.5 * length
    return abs((u_new - u + half) % length - half) <= tol + 1e-5 * half


def _at(model, u: float) -> tuple[np.ndarray, np.ndarray]:
    """The model's wrenches and derivative (G, D) at one coordinate."""
    at = getattr(model, "wrench_and_derivative", None)
    if at is not None:
        return at(u)
    return model.wrench([u])[0], model.dwrench([u])[0]


def _summed_at(model, proj: np.ndarray):
    """``u`` to the model's summed generators and ``P dW/du`` at one coordinate, two lists
    of 3 floats (the models' :meth:`summed`; from :func:`_at` for a model without it)."""
    summed = getattr(model, "summed", None)
    if summed is not None:
        return summed(proj)

    def at(u):
        w, dw = _at(model, u)
        return w.sum(axis=0).tolist(), (dw.sum(axis=0) @ proj).tolist()
    return at


def _own_s(subs, k, w, x, y, z):
    """Contact k's S from the common S (x, y, z) and its summed generators w (3,): each
    subtask replaces S's component along its direction by k's uncovered one-sided part."""
    for e0, e1, e2, signs, targets in subs:
        gap = targets[k] - (w[0] * e0 + w[1] * e1 + w[2] * e2)
        own = (gap if gap > 0.0 else 0.0) if signs[k] > 0 else (gap if gap < 0.0 else 0.0)
        c = own - (x * e0 + y * e1 + z * e2)
        x, y, z = x + c * e0, y + c * e1, z + c * e2
    return x, y, z


def _steepest(s, pdw, denom, wsum, trust, subs, tol, gain_tol):
    """The steepest rule: the contact whose predicted step has the largest drive
    ``|<P dW_k/du, S_k>|`` and that step, ``(k, step)``; ``k = -1`` when none is left."""
    s0, s1, s2 = s
    j, best, step = -1, -1.0, 0.0
    for k in range(len(pdw)):
        if denom[k] <= 1e-18 or trust[k] <= tol:
            continue
        x, y, z = _own_s(subs, k, wsum[k], s0, s1, s2) if subs else s
        p0, p1, p2 = pdw[k]
        drive = p0 * x + p1 * y + p2 * z
        st = drive / denom[k]
        if abs(st) > tol and drive * st > gain_tol and abs(drive) > best:
            j, best, step = k, abs(drive), st
    return j, step


def _judged(s, m, old, new, subs, j):
    """S after contact j's summed generators go from ``old`` to ``new`` (3,), and the
    squared errors before and after (contact j's own, with subtasks)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    s0, s1, s2 = s
    d0, d1, d2 = new[0] - old[0], new[1] - old[1], new[2] - old[2]
    t0 = s0 - (m00 * d0 + m01 * d1 + m02 * d2)
    t1 = s1 - (m10 * d0 + m11 * d1 + m12 * d2)
    t2 = s2 - (m20 * d0 + m21 * d1 + m22 * d2)
    if subs:
        x, y, z = _own_s(subs, j, old, s0, s1, s2)
        before = x * x + y * y + z * z
        x, y, z = _own_s(subs, j, new, t0, t1, t2)
        after = x * x + y * y + z * z
    else:
        before = s0 * s0 + s1 * s1 + s2 * s2
        after = t0 * t0 + t1 * t1 + t2 * t2
    return (t0, t1, t2), before, after


def _cg_floats(problem: PlanarProblem, model, us: np.ndarray, task: Task, subtasks,
               max_steps: int, max_step: float, stop, tol: float, gain_tol: float) -> CGResult:
    """Contact Geometry with the steepest rule in plain floats: the planner's inner loop.

    ``S`` is linear in the summed generators: ``beta_i+ + beta_i- = <W, t_i>`` (the
    clipped parts add back up), so ``S = sum_i alpha_i t_i - M W`` with
    ``alpha_i = alpha_i+ + alpha_i-`` and ``M = sum_i t_i t_i^T``. A trial that moves
    contact j changes ``W`` by ``dw = W_j(new) - W_j`` and ``S`` by ``-M dw``. A subtask
    replaces, for contact k, the component of ``S`` along its direction ``d`` by the
    uncovered part of k's own one-sided target, which depends on ``<W_k, d>`` alone
    (:func:`summed_errors`). So each step costs one model evaluation and a few 3-vector
    products, written out here (numpy's per-call cost would dominate at D = 3); decisions
    are those of :func:`_cg_general`.
    """
    n = len(us)
    length = problem.length
    dirs = task.directions
    a0, a1, a2 = ((task.alpha_plus + task.alpha_minus) @ dirs).tolist()
    m = (dirs.T @ dirs).tolist()
    subs = [(*(float(x) for x in sub.direction), sub.signs.tolist(), sub.targets.tolist())
            for sub in subtasks or ()]
    at = _summed_at(model, task.projector)
    wsum, pdw = [], []  # (n, 3) each: every contact's summed generators and P dW_j/du
    for u0 in us.tolist():
        ws0, pd0 = at(u0)
        wsum.append(ws0)
        pdw.append(pd0)
    denom = [x * x + y * y + z * z for x, y, z in pdw]
    w = [sum(r[i] for r in wsum) for i in range(3)]
    s = tuple(a - (mi[0] * w[0] + mi[1] * w[1] + mi[2] * w[2])
              for a, mi in zip((a0, a1, a2), m, strict=True))
    u = [float(x) for x in us]
    trust = [max_step] * n
    steps = hits = 0
    path: list = []
    for _ in range(max_steps):
        j, step = _steepest(s, pdw, denom, wsum, trust, subs, tol, gain_tol)
        if j < 0:
            return CGResult(np.array(u), steps, True, False, hits, path)
        du = max(-trust[j], min(trust[j], step))
        u_new, hit = problem.constraints.move(u[j], du, j)
        if hit and _pressed(u[j], u_new, length, tol):
            trust[j] = 0.0  # pressed against a constraint: this contact is done
            hits += 1
            continue
        ws_new, pd_new = at(u_new)
        t, before, after = _judged(s, m, wsum[j], ws_new, subs, j)
        if after <= before + 1e-15:
            u[j] = u_new
            wsum[j] = ws_new
            s = t
            x, y, z = pdw[j] = pd_new
            denom[j] = x * x + y * y + z * z
            steps += 1
            hits += int(hit)
            trust[j] = min(max_step, trust[j] * 1.5)
            path.append((j, float(u_new)))
            if stop is not None and stop(np.array(u)):
                return CGResult(np.array(u), steps, False, True, hits, path)
        else:
            trust[j] *= 0.5
    return CGResult(np.array(u), steps, False, False, hits, path)


def migration_field(problem: PlanarProblem, fixed: float, u, model=None,
                    task: Task | None = None) -> np.ndarray:
    """The migration rule ``du(u)`` of a second contact with one contact fixed.

    Parameters
    ----------
    fixed : float
        Surface coordinate of the fixed contact.
    u : ndarray, shape (m,)
        Positions of the moving contact.

    Returns
    -------
    ndarray, shape (m,)
        ``<P dw/du, S> / |P dw/du|^2`` at each position (0 where the derivative vanishes).
    """
    model = problem.model() if model is None else model
    task = problem.task if task is None else task
    u = np.atleast_1d(np.asarray(u, dtype=np.float64))
    w_fixed = model.wrench([fixed])[0]  # (G, D)
    w = model.wrench(u)  # (m, G, D)
    # S = sum_i (alpha_i+ + alpha_i-) t_i - P(sum of all generators), per position
    base = (task.alpha_plus + task.alpha_minus) @ task.directions
    # extents are sums of clipped projections, so compute them per position:
    proj_fixed = w_fixed @ task.directions.T  # (G, N)
    proj = w @ task.directions.T  # (m, G, N)
    bp = np.clip(proj_fixed, 0, None).sum(0) + np.clip(proj, 0, None).sum(1)
    bm = np.clip(proj_fixed, None, 0).sum(0) + np.clip(proj, None, 0).sum(1)
    s = base - (bp + bm) @ task.directions  # (m, D)
    dw = task.project(model.dwrench(u).sum(axis=1))
    denom = np.einsum("ij,ij->i", dw, dw)
    drive = np.einsum("ij,ij->i", dw, s)
    return np.where(denom > 1e-18, drive / np.maximum(denom, 1e-18), 0.0)


def _split(p: np.ndarray, us: np.ndarray) -> np.ndarray:
    """+1 for the upper half of contacts by projection ``p``, -1 for the rest.

    Where no contact pushes along the direction yet, contacts are dealt alternately in
    surface order (which makes a pinwheel on a regular polygon).
    """
    n = len(us)
    alternate = np.empty(n)
    alternate[np.argsort(us)] = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    key = alternate if np.all(np.abs(p) < 1e-9) else p + 1e-12 * alternate
    signs = -np.ones(n)
    signs[np.argsort(-key)[: (n + 1) // 2]] = 1.0
    return signs


def assign_subtasks(problem: PlanarProblem, us, task: Task | None = None,
                    margin: float = 0.1) -> list:
    """One-sided subtasks where the grasp falls short.

    - Every uncovered symmetric task axis ``t_i`` gets one: the upper half of contacts by
      projection take ``(alpha_i+, 0)``, the rest ``(0, alpha_i-)``, each side's magnitude
      shared equally within it, times ``1 + margin``.
    - When every axis is covered but the generators do not span the task subspace (say
      opposite contacts on one line), the direction they cannot push along gets one, with
      a quarter of the task's largest magnitude per side: enough to break the alignment.

    Returns
    -------
    list of Subtask
        Empty when nothing is deficient.
    """
    task = problem.task if task is None else task
    us = np.asarray(us, dtype=np.float64)
    n = len(us)
    if n < 2:
        return []
    gens = problem.exact.wrench(us)  # (n, G, D)
    flat = gens.reshape(-1, gens.shape[2])
    ep, em = task_errors(flat, task)
    w = gens.sum(axis=1)  # (n, D)
    out = []
    for i in range(task.n):
        if ep[i] <= 1e-9 and em[i] >= -1e-9:
            continue
        if task.alpha_plus[i] == 0 or task.alpha_minus[i] == 0:
            continue  # one-sided already: the plain rule has drive there
        d = task.directions[i]
        signs = _split(w @ d, us)
        n_plus = int(np.sum(signs > 0))
        targets = np.where(signs > 0, task.alpha_plus[i] / n_plus,
                           task.alpha_minus[i] / (n - n_plus)) * (1.0 + margin)
        out.append(Subtask(d, signs, targets))
    if not out:
        q = task.basis
        a = q @ flat.T  # (r, M)
        left, sv, _ = np.linalg.svd(a, full_matrices=True)
        sv = np.r_[sv, np.zeros(left.shape[0] - len(sv))]
        if sv[-1] < 1e-6 * max(1.0, sv[0]):
            d = q.T @ left[:, -1]
            signs = _split(w @ d, us)
            n_plus = int(np.sum(signs > 0))
            mag = 0.25 * float(np.max(np.abs(np.r_[task.alpha_plus, task.alpha_minus])))
            targets = np.where(signs > 0, mag / n_plus, -mag / (n - n_plus))
            out.append(Subtask(d, signs, targets))
    return out
