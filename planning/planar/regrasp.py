"""Regrasp: serve a sequence of tasks by migrating contacts while the grasp stays stable.

docs/design.md section 7. For each new task the state machine re-enters with the current
contacts as its start and plans the grasp the new task wants (the target). Contacts then
migrate to their targets one at a time, and a contact may lift only when the contacts
left behind are still sufficient for the task being held (the previous one). When no
remaining contact may lift, the migration is *blocked* and says so; the grasp keeps the
contacts it has.
"""

from __future__ import annotations

import numpy as np

from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.planar.state_machine import PlannerConfig, plan_grasp
from graspsense.planning.regrasp import Move, RegraspStage, migrate, serve_tasks
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import sufficiency

__all__ = ["regrasp"]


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
    # each task's target is the planner's converged grasp, not merely the first goal
    cfg = PlannerConfig(**{**(config or PlannerConfig()).__dict__, "stop_at_goal": False})
    # re-entry: the contacts already sit on the features the last task wanted, so plan at
    # the final resolution instead of climbing from the 1-harmonic model
    sub = PlannerConfig(**{**cfg.__dict__, "use_pregrasp": False, "graduated": False})
    return serve_tasks(make_problem, tasks, plan_grasp, cfg, sub, init, lambda r: r.us,
                       lambda hold, us, target: _migrate(hold, us, target,
                                                         1e-9 * hold.length))
