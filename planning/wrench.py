"""Grip transform, task errors, coverage, sufficiency, efficiency and epsilon.

docs/design.md section 5. Everything works on generator wrenches ``(M, D)`` (rows: one
generator of one contact, D = 3 planar or 6 spatial) and a :class:`~planning.tasks.Task`.

- extents ``beta_i+ = sum_j max(0, <g_j, t_i>)``, ``beta_i- = sum_j min(0, <g_j, t_i>)``;
- errors ``e_i+ = alpha_i+ - beta_i+``, ``e_i- = alpha_i- - beta_i-``, the ``2N`` error
  vectors ``e_i+ t_i``, ``e_i- t_i`` and ``E^2 = sum_i e_i+^2 + e_i-^2``;
- covered: ``e_i+ <= tol`` and ``e_i- >= -tol`` for every ``i``;
- sufficient: a strictly positive combination of all generators sums to zero in the task
  subspace (for frictionless contacts exactly the design's ``lambda_j >= 1`` on the
  normal wrenches; for frictional ones the classical positive-span test of force
  closure), and the generators have full rank in the task subspace;
- efficiency: the least total normal force that produces each task wrench ``alpha t_i``;
- Ferrari-Canny epsilon: radius of the largest origin-centred ball inside the convex
  hull of the generators, moments divided by the object's largest radius.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from graspsense.modeling.base.tolerances import COVER_TOL, HULL_TOL, LP_TOL, RANK_TOL
from graspsense.planning.tasks import Task

__all__ = [
    "grip_transform_2d",
    "extents",
    "task_errors",
    "error_vectors",
    "error_sum",
    "error2",
    "residual2",
    "is_covered",
    "Sufficiency",
    "sufficiency",
    "min_normal_force",
    "required_grip",
    "ferrari_canny",
    "moment_mask",
    "GraspQuality",
    "evaluate_grasp",
]


def moment_mask(dim: int) -> np.ndarray:
    """Boolean mask (D,) of the moment channels of a D-dimensional wrench."""
    if dim == 3:
        return np.array([False, False, True])
    if dim == 6:
        return np.array([False] * 3 + [True] * 3)
    raise ValueError(f"wrench dimension must be 3 or 6, got {dim}")


def grip_transform_2d(r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Planar grip transform ``G(f) = (f, r x f)``.

    Parameters
    ----------
    r : ndarray, shape (m, 2)
        Contact points relative to the task-frame origin.
    f : ndarray, shape (m, 2)
        Contact forces.

    Returns
    -------
    ndarray, shape (m, 3)
    """
    r = np.asarray(r, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    if r.shape != f.shape or r.ndim != 2 or r.shape[1] != 2:
        raise ValueError(f"r and f must both have shape (m, 2), got {r.shape} and {f.shape}")
    mz = r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]
    return np.column_stack([f, mz])


def _check_gens(gens, task: Task) -> np.ndarray:
    g = np.asarray(gens, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] != task.dim:
        raise ValueError(f"generators must have shape (M, {task.dim}), got {g.shape}")
    return g


def extents(gens, task: Task) -> tuple[np.ndarray, np.ndarray]:
    """``beta+`` and ``beta-`` per task direction, each (N,)."""
    p = _check_gens(gens, task) @ task.directions.T  # (M, N)
    return np.maximum(p, 0.0).sum(axis=0), np.minimum(p, 0.0).sum(axis=0)


def task_errors(gens, task: Task) -> tuple[np.ndarray, np.ndarray]:
    """``e+ = alpha+ - beta+`` and ``e- = alpha- - beta-``, each (N,)."""
    bp, bm = extents(gens, task)
    return task.alpha_plus - bp, task.alpha_minus - bm


def error_vectors(e_plus, e_minus, task: Task) -> np.ndarray:
    """The 2N error vectors ``e_i+ t_i`` then ``e_i- t_i``, shape (2N, D)."""
    t = task.directions
    return np.concatenate([e_plus[:, None] * t, e_minus[:, None] * t])


def error_sum(gens, task: Task) -> np.ndarray:
    """Sum of the 2N error vectors, shape (D,): what the behaviours drive to zero."""
    ep, em = task_errors(gens, task)
    return (ep + em) @ task.directions


def error2(e_plus, e_minus) -> float:
    """Total squared error ``E^2 = sum e+^2 + e-^2`` (docs/design.md)."""
    return float(e_plus @ e_plus + e_minus @ e_minus)


def residual2(e_plus, e_minus) -> float:
    """Squared *uncovered* error: only ``e+ > 0`` and ``e- < 0`` count (0 iff covered)."""
    p, m = np.maximum(e_plus, 0.0), np.minimum(e_minus, 0.0)
    return float(p @ p + m @ m)


def is_covered(e_plus, e_minus, tol: float = COVER_TOL) -> bool:
    return bool(e_plus.max(initial=-np.inf) <= tol and e_minus.min(initial=np.inf) >= -tol)


@dataclass(frozen=True)
class Sufficiency:
    """Result of the sufficiency test.

    Attributes
    ----------
    sufficient : bool
        Null space with strictly positive forces and full rank, in the task subspace.
    null_space : bool
        The LP found weights ``c_g >= 1`` with ``sum_g c_g Q g_g = 0``.
    rank : int
        Rank of the generators projected on the task subspace.
    required_rank : int
        Dimension of the task subspace.
    weights : ndarray, shape (M,) or None
        The LP's internal-force weights when feasible.
    """

    sufficient: bool
    null_space: bool
    rank: int
    required_rank: int
    weights: np.ndarray | None


def _rank(a: np.ndarray) -> int:
    if a.size == 0:
        return 0
    s = np.linalg.svd(a, compute_uv=False)
    return int((s > RANK_TOL * max(1.0, float(np.abs(a).max()))).sum())


def sufficiency(gens, task: Task, method: str = "nnls") -> Sufficiency:
    """Sufficiency (docs/design.md section 5), judged in the subspace the task spans.

    Parameters
    ----------
    gens : ndarray, shape (M, D)
    task : Task
    method : {"nnls", "lp"}
        How the null-space feasibility problem (find ``c >= 1`` with ``A c = 0``, ``A``
        the generators projected on the task basis) is solved. ``lp`` is the linear
        programme as written (scipy's HiGHS); ``nnls`` substitutes ``c = 1 + d`` and asks
        whether ``min_{d >= 0} |A d + A 1|`` is zero (Lawson-Hanson, about 50 times
        faster on planner-sized problems; the tests check that both agree).
    """
    g = _check_gens(gens, task)
    q = task.basis  # (r, D)
    a = q @ g.T  # (r, M)
    r_req = q.shape[0]
    m = g.shape[0]
    if m == 0:
        return Sufficiency(False, False, 0, r_req, None)
    rank = _rank(a)
    scale = max(1.0, float(np.abs(a).max()))
    if method == "nnls":
        from scipy.optimize import nnls

        d, resid = nnls(a, -a.sum(axis=1))
        x = 1.0 + d
        ok = bool(resid <= LP_TOL * scale * max(1.0, float(np.sum(x))))
    elif method == "lp":
        from scipy.optimize import linprog

        res = linprog(c=np.ones(m), A_eq=a, b_eq=np.zeros(r_req), bounds=[(1.0, None)] * m,
                      method="highs")
        x = res.x if res.status == 0 else None
        ok = bool(x is not None and np.max(np.abs(a @ x), initial=0.0)
                  <= LP_TOL * scale * max(1.0, float(np.sum(x))))
    else:
        raise ValueError(f"unknown sufficiency method '{method}'; expected nnls or lp")
    return Sufficiency(bool(ok and rank >= r_req), ok, rank, r_req, x if ok else None)


def min_normal_force(gens, normal_weights, task: Task) -> np.ndarray:
    """Least total normal force to produce each task wrench.

    For every task direction and sign with a non-zero magnitude, solves
    ``min sum_g c_g n_g`` subject to ``sum_g c_g Q g_g = Q (alpha t_i)``, ``c >= 0``
    (``n_g`` the normal-force component of generator g, Q the task basis).

    Parameters
    ----------
    gens : ndarray, shape (M, D)
    normal_weights : ndarray, shape (M,)

    Returns
    -------
    ndarray, shape (2N,)
        Entries for ``alpha_i+ t_i`` then ``alpha_i- t_i``; ``0`` where the magnitude is
        zero and ``inf`` where no non-negative combination produces the wrench.
    """
    from scipy.optimize import linprog

    g = _check_gens(gens, task)
    w = np.asarray(normal_weights, dtype=np.float64)
    if w.shape != (g.shape[0],):
        raise ValueError(f"normal_weights must have shape ({g.shape[0]},), got {w.shape}")
    q = task.basis
    a = q @ g.T
    mags = np.concatenate([task.alpha_plus, task.alpha_minus])
    dirs = np.concatenate([task.directions, task.directions])
    out = np.zeros(len(mags))
    for k, (m, t) in enumerate(zip(mags, dirs, strict=True)):
        if m == 0:
            continue
        res = linprog(c=w, A_eq=a, b_eq=q @ (m * t), bounds=[(0, None)] * g.shape[0],
                      method="highs")
        out[k] = float(res.fun) if res.status == 0 else np.inf
    return out


def required_grip(gens, normal_weights, task: Task) -> float:
    """The least total normal force (N, in the generators' units of unit normal force)
    with which the grasp resists every wrench of ``task``: the largest of
    :func:`min_normal_force` over its directions and signs.

    With a task in physical units (:func:`planning.tasks.trial_task`) this is the grip
    the fingers must press with, together, for the grasp to hold in the trial; a grasp
    holds with margin when its fingers press harder than this.

    Parameters
    ----------
    gens : ndarray, shape (M, D)
    normal_weights : ndarray, shape (M,)

    Returns
    -------
    float
        ``inf`` when some task wrench is out of the grasp's reach.
    """
    f = min_normal_force(gens, normal_weights, task)
    return float(np.max(f)) if len(f) else 0.0


def ferrari_canny(gens, moment_scale: float) -> float:
    """Ferrari-Canny epsilon of a set of generator wrenches.

    Parameters
    ----------
    gens : ndarray, shape (M, D)
    moment_scale : float
        The object's largest radius; moment channels are divided by it.

    Returns
    -------
    float
        Radius of the largest origin-centred ball in the convex hull of the generators,
        0 when the origin is not strictly inside (or the set is not full-dimensional).
    """
    from scipy.spatial import ConvexHull, QhullError

    g = np.array(gens, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] not in (3, 6):
        raise ValueError(f"generators must have shape (M, 3) or (M, 6), got {g.shape}")
    if not (np.isfinite(moment_scale) and moment_scale > 0):
        raise ValueError(f"moment_scale must be positive, got {moment_scale}")
    d = g.shape[1]
    g[:, moment_mask(d)] /= moment_scale
    if g.shape[0] <= d or np.linalg.matrix_rank(g) < d:
        return 0.0
    try:
        hull = ConvexHull(g)
    except QhullError:
        return 0.0
    dist = -hull.equations[:, -1]  # inside: normal . x + offset <= 0, unit normals
    eps = float(np.min(dist))
    return eps if eps > HULL_TOL else 0.0


@dataclass(frozen=True)
class GraspQuality:
    """Everything the planner reports about a grasp for a task."""

    beta_plus: np.ndarray
    beta_minus: np.ndarray
    e_plus: np.ndarray
    e_minus: np.ndarray
    error2: float
    residual2: float
    covered: bool
    sufficient: bool
    null_space: bool
    rank: int
    required_rank: int
    epsilon: float
    efficiency: np.ndarray

    @property
    def goal(self) -> bool:
        """Covered and sufficient: what the planners aim for."""
        return self.covered and self.sufficient

    def to_dict(self) -> dict:
        out = {}
        for k, v in asdict(self).items():
            if isinstance(v, np.ndarray):
                out[k] = [None if not np.isfinite(x) else float(x) for x in v]
            else:
                out[k] = v
        return out


def evaluate_grasp(gens, normal_weights, task: Task, moment_scale: float,
                   with_efficiency: bool = True) -> GraspQuality:
    """Evaluate generator wrenches (M, D) against a task: every quantity of this module.

    With ``with_efficiency=False`` the efficiency LPs and the epsilon hull are skipped
    (NaN), for the planner's inner loop, and ``normal_weights`` (M,) is not used (it may
    be None).
    """
    g = _check_gens(gens, task)
    bp, bm = extents(g, task)
    ep, em = task.alpha_plus - bp, task.alpha_minus - bm
    suf = sufficiency(g, task)
    eff = (min_normal_force(g, normal_weights, task) if with_efficiency
           else np.full(2 * task.n, np.nan))
    eps = ferrari_canny(g, moment_scale) if with_efficiency else float("nan")
    return GraspQuality(
        beta_plus=bp, beta_minus=bm, e_plus=ep, e_minus=em, error2=error2(ep, em),
        residual2=residual2(ep, em), covered=is_covered(ep, em), sufficient=suf.sufficient,
        null_space=suf.null_space, rank=suf.rank, required_rank=suf.required_rank,
        epsilon=eps, efficiency=eff,
    )
