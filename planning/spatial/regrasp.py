"""Regrasp in 3-D: serve a sequence of spatial tasks by migrating contacts while the grasp
stays stable (docs/design.md section 7).

For each new task the spatial state machine re-enters with the current contacts as its
start (no Pregrasp, the final harmonics: the contacts already sit where the last task
wanted them) and plans the grasp the new task wants. Contacts then migrate to their
targets one at a time, and a contact may lift only when the contacts left behind are
still sufficient for the task being held (the previous one). When no remaining contact
may lift, the migration is *blocked* and says so; the grasp keeps the contacts it has.
(With three fingers and point contacts with friction, two contacts are never sufficient
in 6-D, rank 5 at most: such a grasp can only be regrasped with a fourth finger or soft
contacts, and the planner reports the block instead of lifting.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.planning.planar.regrasp import migrate
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.state_machine import Plan3DResult, Planner3DConfig, plan_grasp_3d
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import sufficiency

__all__ = ["Move3D", "Regrasp3DStage", "regrasp_3d"]


@dataclass(frozen=True)
class Move3D:
    """One contact lifted from ``uv_from`` and placed at ``uv_to``."""

    contact: int
    uv_from: tuple
    uv_to: tuple


@dataclass
class Regrasp3DStage:
    """One task of the sequence: start, target and final contacts (n, 2), the moves, the
    contacts that could not lift, the plan, and the final grasp's quality for the task."""

    task: Task
    start: np.ndarray
    target: np.ndarray
    final: np.ndarray
    moves: list = field(default_factory=list)
    blocked: list = field(default_factory=list)
    plan: Plan3DResult | None = None
    quality: object = None


def _migrate(hold: SpatialProblem, current: np.ndarray, target: np.ndarray, tol: float):
    pending = [j for j in range(len(current))
               if np.max(np.abs(target[j] - current[j])) > tol]
    cur, lifts, blocked = migrate(current, target, pending, lambda rest: sufficiency(
        hold.generators(rest), hold.task).sufficient)
    return cur, [Move3D(j, tuple(a), tuple(b)) for j, a, b in lifts], blocked


def regrasp_3d(make_problem, tasks: list, config: Planner3DConfig | None = None,
               init=None) -> list:
    """Run a spatial task sequence from one grasp to the next.

    Parameters
    ----------
    make_problem : callable(Task) -> SpatialProblem
        The same surface, contact model and constraints for each task.
    tasks : list of Task
        At least one.
    """
    if not tasks:
        raise ValueError("regrasp needs at least one task")
    cfg = config or Planner3DConfig()
    stages: list = []
    uv = hold = None
    for task in tasks:
        problem = make_problem(task)
        if uv is None:
            res = plan_grasp_3d(problem, cfg, init=init)
            start = np.array(res.trace[0]["contacts"])
            final, moves, blocked = res.uv.copy(), [], []
        else:
            start = uv.copy()
            sub = Planner3DConfig(**{**cfg.__dict__, "use_pregrasp": False,
                                     "graduated": False, "hand": None})
            res = plan_grasp_3d(problem, sub, init=uv)
            final, moves, blocked = _migrate(hold, uv, res.uv, 1e-9)
        stages.append(Regrasp3DStage(task, start, res.uv.copy(), final, moves, blocked, res,
                                     problem.evaluate(final)))
        uv, hold = final, problem
    return stages
