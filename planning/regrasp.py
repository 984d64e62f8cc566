"""What the planar and the spatial regrasp share (docs/design.md section 7): serving a
sequence of tasks from one grasp to the next, and migrating contacts one at a time while
the ones left behind hold the task being held.

The planners differ in how they plan a first grasp and re-enter with the current
contacts (:mod:`graspsense.planning.planar.regrasp`,
:mod:`graspsense.planning.spatial.regrasp`); :func:`serve_tasks` takes both as callables.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Move", "RegraspStage", "migrate", "serve_tasks"]


@dataclass(frozen=True)
class Move:
    """One contact lifted from ``lifted_from`` and placed at ``placed_at``: surface
    coordinates, ``u`` (float) in the plane, ``(u, v)`` (tuple) in 3-D."""

    contact: int
    lifted_from: float | tuple
    placed_at: float | tuple


@dataclass
class RegraspStage:
    """One task of the sequence.

    Attributes
    ----------
    task : Task
    start : ndarray, shape (n,) or (n, 2)
        Contacts when the task arrived.
    target : ndarray, shape (n,) or (n, 2)
        The grasp the planner wants for this task.
    final : ndarray, shape (n,) or (n, 2)
        Contacts after migration (equal to ``target`` unless blocked).
    moves : list of Move
    blocked : list of int
        Contacts that needed to move but could not lift.
    plan : PlanResult or Plan3DResult
    quality : GraspQuality
        Of ``final`` for this task, on the true geometry.
    """

    task: object
    start: np.ndarray
    target: np.ndarray
    final: np.ndarray
    moves: list = field(default_factory=list)
    blocked: list = field(default_factory=list)
    plan: object = None
    quality: object = None


def migrate(current: np.ndarray, target: np.ndarray, pending: list, rest_holds) -> tuple:
    """Move contacts to their targets one at a time, lifting only where the rest hold.

    Parameters
    ----------
    current, target : ndarray, shape (n, ...)
        Contact coordinates (one row per contact: ``u`` in the plane, ``(u, v)`` in 3-D).
    pending : list of int
        The contacts whose target differs from where they are.
    rest_holds : callable(rest) -> bool
        Whether the contacts ``rest`` (the others, in order) hold the task being held.

    Returns
    -------
    (final, lifts, blocked)
        ``lifts`` as ``(contact, from, to)`` in order; ``blocked`` the contacts that could
        not lift. The contact with the longest way to go lifts first: it gains most.
    """
    cur = current.copy()
    lifts = []
    pending = list(pending)
    while pending:
        liftable = [j for j in pending
                    if len(cur) > 1 and rest_holds(np.delete(cur, j, axis=0))]
        if not liftable:
            break
        j = max(liftable, key=lambda k: float(np.linalg.norm(np.atleast_1d(target[k] - cur[k]))))
        lifts.append((j, cur[j].copy() if np.ndim(cur[j]) else float(cur[j]), target[j]))
        cur[j] = target[j]
        pending.remove(j)
    return cur, lifts, pending


def serve_tasks(make_problem, tasks: list, plan, first, resume, init, contacts,
                migrate_to) -> list:
    """Serve ``tasks`` in order.

    Parameters
    ----------
    make_problem : callable(Task) -> problem
    tasks : list of Task
        At least one.
    plan : callable(problem, config, init=contacts) -> plan
        The planner (the state machine of the plane or of 3-D).
    first, resume : config
        The planner's settings for the first task, and for re-entering from the current
        contacts on the next ones.
    init : array_like or None
        The first task's starting contacts.
    contacts : callable(plan) -> ndarray
        A plan's contacts.
    migrate_to : callable(held problem, current, target) -> (final, moves, blocked)

    Raises
    ------
    ValueError
        No task.
    """
    if not tasks:
        raise ValueError("regrasp needs at least one task")
    stages: list = []
    cur = hold = None
    for task in tasks:
        problem = make_problem(task)
        res = plan(problem, first if cur is None else resume, init=init if cur is None else cur)
        target = contacts(res)
        if cur is None:
            start = np.array(res.trace[0]["contacts"])
            final, moves, blocked = target.copy(), [], []
        else:
            start = cur.copy()
            final, moves, blocked = migrate_to(hold, cur, target)
        stages.append(RegraspStage(task, start, target.copy(), final, moves, blocked, res,
                                   problem.evaluate(final)))
        cur, hold = final, problem
    return stages
