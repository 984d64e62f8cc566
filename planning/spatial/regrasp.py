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

import numpy as np

from graspsense.planning.regrasp import Move, migrate, serve_tasks
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d
from graspsense.planning.wrench import sufficiency

__all__ = ["regrasp_3d"]


def _migrate(hold: SpatialProblem, current: np.ndarray, target: np.ndarray, tol: float):
    pending = [j for j in range(len(current))
               if np.max(np.abs(target[j] - current[j])) > tol]
    cur, lifts, blocked = migrate(current, target, pending, lambda rest: sufficiency(
        hold.generators(rest), hold.task).sufficient)
    return cur, [Move(j, tuple(a), tuple(b)) for j, a, b in lifts], blocked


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
    cfg = config or Planner3DConfig()
    sub = Planner3DConfig(**{**cfg.__dict__, "use_pregrasp": False, "graduated": False,
                             "hand": None})
    return serve_tasks(make_problem, tasks, plan_grasp_3d, cfg, sub, init, lambda r: r.uv,
                       lambda hold, uv, target: _migrate(hold, uv, target, 1e-9))
