"""Planning: wrench-space tasks, the grip transform, grasp errors and quality, the planar
behaviours (Contact Geometry, Pregrasp), their state machine, A* as the baseline,
regrasp, figures, benchmarks and the ``graspsense`` command line (DESIGN.md sections 5
and 7).

planning takes models, never pixels.
"""

from .astar import AStarResult, astar_plan
from .behaviours import (
    SELECTION_RULES,
    CGResult,
    PlanarHand,
    PregraspResult,
    Subtask,
    assign_subtasks,
    contact_geometry,
    migration_field,
    pregrasp,
)
from .policy import Policy, migration_policy
from .problem import Constraints, PlanarProblem, parse_arcs
from .regrasp import Move, RegraspStage, regrasp
from .state_machine import EVENTS, STATES, PlannerConfig, PlanResult, StateMachineError, plan_grasp
from .tasks import AXES_2D, AXES_3D, Task, deemphasise, hypercube, parse_task
from .wrench import (
    GraspQuality,
    Sufficiency,
    error2,
    error_sum,
    error_vectors,
    evaluate_grasp,
    extents,
    ferrari_canny,
    grip_transform_2d,
    is_covered,
    min_normal_force,
    residual2,
    sufficiency,
    task_errors,
)

__all__ = [
    "AStarResult", "astar_plan", "SELECTION_RULES", "CGResult", "PlanarHand", "PregraspResult",
    "Subtask", "assign_subtasks", "contact_geometry", "migration_field", "pregrasp", "Policy",
    "migration_policy", "Constraints", "PlanarProblem", "parse_arcs", "Move", "RegraspStage",
    "regrasp", "EVENTS", "STATES", "PlannerConfig", "PlanResult", "StateMachineError",
    "plan_grasp", "AXES_2D", "AXES_3D", "Task", "deemphasise", "hypercube", "parse_task",
    "GraspQuality", "Sufficiency", "error2", "error_sum", "error_vectors", "evaluate_grasp",
    "extents", "ferrari_canny", "grip_transform_2d", "is_covered", "min_normal_force",
    "residual2", "sufficiency", "task_errors",
]
