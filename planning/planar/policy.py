"""Migration policies: the Contact Geometry rule of a second contact, and its zeros.

With one contact fixed at ``U``, the rule ``du(u)`` (see
:func:`planning.planar.behaviours.migration_field`) says where a second contact at ``u`` moves.
Its sign changes are the policy's fixed points: ``du`` falling through zero (negative
slope) attracts, rising through zero repels. On an exact polygon model ``du`` also jumps
at corners; a sign change there is reported with ``jump: true``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.planning.planar.behaviours import migration_field
from graspsense.planning.planar.problem import PlanarProblem

__all__ = ["Policy", "migration_policy"]


@dataclass
class Policy:
    """A sampled migration policy.

    Attributes
    ----------
    u : ndarray, shape (m,)
        Grid of positions ``(k + 1/2) L / m`` (offset by half a cell so that no grid point
        lands on a symmetric zero).
    du : ndarray, shape (m,)
        The rule at each position.
    zeros : list of dict
        ``{"u", "kind": "stable"|"unstable", "jump"}`` per sign change, refined by bisection.
    """

    u: np.ndarray
    du: np.ndarray
    zeros: list


def migration_policy(problem: PlanarProblem, fixed: float, model=None,
                     points: int = 512) -> Policy:
    """Sample ``du(u)`` over the contour and locate its sign changes.

    Raises
    ------
    ValueError
        ``points < 8`` or a non-finite fixed position.
    """
    if int(points) != points or points < 8:
        raise ValueError(f"points must be a whole number >= 8, got {points}")
    if not np.isfinite(fixed):
        raise ValueError("the fixed contact's surface coordinate must be finite")
    length = problem.length
    fixed = float(np.mod(fixed, length))
    model = problem.model() if model is None else model
    u = (np.arange(points) + 0.5) * (length / points)
    du = migration_field(problem, fixed, u, model)
    scale = max(float(np.max(np.abs(du))), 1e-12)
    zeros = []
    nxt = np.roll(du, -1)
    for k in np.flatnonzero(np.sign(du) != np.sign(nxt)):
        if du[k] == 0 and nxt[k] == 0:
            continue
        a = u[k]
        b = u[k] + length / points  # may pass L: the field wraps
        fa = du[k]
        for _ in range(40):
            m = 0.5 * (a + b)
            fm = float(migration_field(problem, fixed, [np.mod(m, length)], model)[0])
            if np.sign(fm) == np.sign(fa) and fm != 0:
                a, fa = m, fm
            else:
                b = m
        uz = float(np.mod(0.5 * (a + b), length))
        if uz > length * (1 - 1e-12):
            uz = 0.0
        left = float(migration_field(problem, fixed, [np.mod(a, length)], model)[0])
        right = float(migration_field(problem, fixed, [np.mod(b, length)], model)[0])
        jump = bool(abs(left - right) > 1e-3 * scale)
        zeros.append({"u": uz, "kind": "stable" if du[k] > nxt[k] else "unstable",
                      "jump": jump})
    zeros.sort(key=lambda z: z["u"])
    return Policy(u, du, zeros)
