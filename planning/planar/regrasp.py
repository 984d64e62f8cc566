"""Regrasp: serve a sequence of tasks by migrating contacts while the grasp stays stable.

docs/design.md section 7. For each new task the state machine re-enters with the current
contacts as its start and plans the grasp the new task wants (the target). Contacts then
migrate to their targets one at a time, and a contact may lift only when the contacts
left behind are still sufficient for the task being held (the previous one). When no
remaining contact may lift, the migration is *blocked* and says so; the grasp keeps the
contacts it has.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.planar.state_machine import PlannerConfig, PlanResult, plan_grasp
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import GraspQuality, sufficiency

__all__ = ["Move", "RegraspStage", "regrasp", "migrate"]


@dataclass(frozen=True)
class Move:
    """One contact lifted from ``u_from`` and placed at ``u_to``."""

    contact: int
    u_from: float
    u_to: float


@dataclass
class RegraspStage:
    """One task of the sequence.

    Attributes
    ----------
    task : Task
    start : ndarray, shape (n,)
        Contacts when the task arrived.
    target : ndarray, shape (n,)
        The grasp the planner wants for this task.
    final : ndarray, shape (n,)
        Contacts after migration (equal to ``target`` unless blocked).
    moves : list of Move
    blocked : list of int
        Contacts that needed to move but could not lift.
    plan : PlanResult
    quality : GraspQuality
        Of ``final`` for this task, on the true geometry.
    """

    task: Task
    start: np.ndarray
    target: np.ndarray
    final: np.ndarray
    moves: list = field(default_factory=list)
    blocked: list = field(default_factory=list)
    plan: PlanResult | None = None
    quality: GraspQuality | None = None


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


def _migrate(hold: PlanarProblem, current: np.ndarray, target: np.ndarray, tol: float):
    pending = [j for j in range(len(current))
               if abs(np.mod(target[j] - current[j] + hold.length / 2, hold.length)
                      - hold.length / 2) > tol]
    cur, lifts, blocked = migrate(current, target, pending, lambda rest: sufficiency(
        hold.generators(rest), hold.task).sufficient)
    return cur, [Move(j, float(a), float(b)) for j, a, b in lifts], blocked


def regrasp(make_problem, tasks: list[Task], config: PlannerConfig | None = None,
            init=None) -> list[RegraspStage]:
    """Run a task sequence from one grasp to the next.

    Parameters
    ----------
    make_problem : callable(Task) -> PlanarProblem
        Builds the problem for a task (same shape, contact model and constraints).
    tasks : list of Task
        At least one.
    config : PlannerConfig, optional
    init : array_like, optional
        Starting contacts of the first task.

    Returns
    -------
    list of RegraspStage
    """
    if not tasks:
        raise ValueError("regrasp needs at least one task")
    # each task's target is the planner's converged grasp, not merely the first goal
    cfg = PlannerConfig(**{**(config or PlannerConfig()).__dict__, "stop_at_goal": False})
    stages: list[RegraspStage] = []
    us = None
    hold = None
    for task in tasks:
        problem = make_problem(task)
        if us is None:
            res = plan_grasp(problem, cfg, init=init)
            start = np.array(res.trace[0]["contacts"])
            final, moves, blocked = res.us.copy(), [], []
        else:
            start = us.copy()
            # re-entry: the contacts already sit on the features the last task wanted, so
            # plan at the final resolution instead of climbing from the 1-harmonic model
            sub = PlannerConfig(**{**cfg.__dict__, "use_pregrasp": False, "graduated": False})
            res = plan_grasp(problem, sub, init=us)
            final, moves, blocked = _migrate(hold, us, res.us, 1e-9 * problem.length)
        stages.append(RegraspStage(
            task=task, start=start, target=res.us.copy(), final=final, moves=moves,
            blocked=blocked, plan=res, quality=problem.evaluate(final),
        ))
        us, hold = final, problem
    return stages
