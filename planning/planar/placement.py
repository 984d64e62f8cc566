"""Moves of one contact judged on the true geometry: the slide, and the placed restart.

Contact Geometry lowers the summed error ``|S|^2`` of the model; the goal is coverage on
the true geometry. Where the two part (on random polygons Contact Geometry and the
subtasks cycle between two grasps a few hundredths of uncovered error short of coverage),
the state machine (:mod:`graspsense.planning.planar.state_machine`) moves one contact by
the goal's own measure, the uncovered squared task error
``sum max(e+, 0)^2 + min(e-, 0)^2``, the others kept:

- :func:`slide` keeps the contact on the surface: it moves it along the contour, within a
  reach and over accessible surface only, to where the uncovered error is least. It is a
  migration (the finger never lifts), so it is taken first.
- :func:`relocate` lifts it and puts it down anywhere it may reach: the placed restart,
  taken when no slide lowers the error.

Extents add over contacts, so each is one array expression over ``contacts x positions``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.planning.planar.problem import PlanarProblem

__all__ = ["Placement", "slide", "relocate"]


@dataclass(frozen=True)
class Placement:
    """Where :func:`slide` or :func:`relocate` puts one contact.

    Attributes
    ----------
    contact : int
        The contact moved.
    u : float
        Its new surface coordinate, arc length.
    residual2 : float
        The uncovered squared task error of the grasp with it there (true geometry).
    """

    contact: int
    u: float
    residual2: float


def _uncovered(problem: PlanarProblem, us: np.ndarray):
    """The uncovered squared task error of ``us`` with one contact moved: a function of
    ``(j, bp, bm)`` giving it (m,) for contact ``j`` replaced by one at each of m
    positions whose extents are ``bp`` and ``bm`` (m, N)."""
    task = problem.task
    own_p, own_m = problem.extents(us)  # (n, N): each contact's share of beta+ and beta-
    tot_p, tot_m = own_p.sum(axis=0), own_m.sum(axis=0)

    def r2(j, bp, bm):
        ep = task.alpha_plus - (tot_p - own_p[j] + bp)  # (m, N)
        em = task.alpha_minus - (tot_m - own_m[j] + bm)
        return (np.maximum(ep, 0.0) ** 2).sum(axis=1) + (np.minimum(em, 0.0) ** 2).sum(axis=1)

    return r2


def slide(problem: PlanarProblem, us, reach: float = 0.25, samples: int = 64
          ) -> Placement | None:
    """Slide one contact along the surface to where the grasp is least uncovered.

    Every contact is tried at ``samples`` evenly spaced positions on each side of where it
    is, out to ``reach`` of the perimeter, as far as the surface it may reach runs
    unbroken (a finger that slides does not cross inaccessible surface); the move that
    lowers the uncovered squared task error most wins.

    Parameters
    ----------
    us : array_like, shape (n,)
        The stalled grasp's surface coordinates, arc length.
    reach : float
        How far a contact may slide each way, as a fraction of the perimeter, in (0, 0.5].
    samples : int
        Positions tried on each side of each contact, >= 1.

    Returns
    -------
    Placement or None
        None when no slide lowers the uncovered error (a grasp already covered included).

    Raises
    ------
    ValueError
        If ``reach`` or ``samples`` is out of range.
    """
    if not 0.0 < reach <= 0.5:
        raise ValueError(f"reach must be in (0, 0.5] of the perimeter, got {reach}")
    if int(samples) != samples or samples < 1:
        raise ValueError(f"samples must be a whole number >= 1, got {samples}")
    us = np.atleast_1d(np.asarray(us, dtype=np.float64))
    uncovered = _uncovered(problem, us)
    here = problem.judge(us).residual2
    offsets = np.arange(1, int(samples) + 1) * (reach * problem.length / samples)
    best = None
    for j in range(len(us)):
        for side in (1.0, -1.0):
            u = problem.contour.wrap(us[j] + side * offsets)
            u = u[np.cumprod(problem.constraints.allowed(u, j)).astype(bool)]
            if not len(u):
                continue
            r2 = uncovered(j, *problem.extents(u))
            i = int(np.argmin(r2))
            if r2[i] < here * (1.0 - 1e-9) and (best is None or r2[i] < best.residual2):
                best = Placement(j, float(u[i]), float(r2[i]))
    return best


def relocate(problem: PlanarProblem, us, exclude=(), samples: int = 256) -> Placement | None:
    """The placed restart: lift one contact and put it where the grasp is least uncovered.

    Every contact not in ``exclude`` is tried at ``samples`` evenly spaced positions of the
    surface it may reach, the others kept where they are; the pair whose grasp leaves the
    least uncovered squared task error on the true geometry wins (the positions' extents
    are cached on the problem).

    Parameters
    ----------
    us : array_like, shape (n,)
        The stalled grasp's surface coordinates, arc length.
    exclude : iterable of int
        Contacts not to lift (say, the one lifted last, so that two do not take turns).
    samples : int
        Positions tried per contact.

    Returns
    -------
    Placement or None
        None when no contact may be lifted, or none has an allowed position that is not
        its own.
    """
    us = np.atleast_1d(np.asarray(us, dtype=np.float64))
    grid, bp_grid, bm_grid = problem.surface_extents(samples)
    skip = set(int(j) for j in exclude)
    uncovered = _uncovered(problem, us)
    best = None
    for j in range(len(us)):
        if j in skip:
            continue
        ok = problem.constraints.allowed(grid, j)
        ok &= np.abs((grid - us[j] + 0.5 * problem.length) % problem.length
                     - 0.5 * problem.length) > 0.5 * problem.length / samples
        if not ok.any():
            continue
        r2 = uncovered(j, bp_grid[ok], bm_grid[ok])
        i = int(np.argmin(r2))
        if best is None or r2[i] < best.residual2:
            best = Placement(j, float(grid[ok][i]), float(r2[i]))
    return best
