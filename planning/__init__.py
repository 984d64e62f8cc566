"""Planning: wrench-space tasks, the grip transform, grasp errors and quality, the planar
behaviours (Contact Geometry, Pregrasp), their state machine, A* as the baseline,
regrasp, figures, benchmarks and the ``graspsense`` command line (docs/design.md sections 5
and 7).

planning takes models, never pixels.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "explore": "graspsense.planning.loop.explore",
    "replay": "graspsense.planning.loop.explore",
    "plan_grasp_3d": "graspsense.planning.spatial.state_machine",
    "plan_spatial_grasp": "graspsense.planning.spatial.grasp",
    "AStarResult": "graspsense.planning.planar.astar",
    "astar_plan": "graspsense.planning.planar.astar",
    "SELECTION_RULES": "graspsense.planning.planar.behaviours",
    "CGResult": "graspsense.planning.planar.behaviours",
    "PlanarHand": "graspsense.planning.planar.pregrasp",
    "PregraspResult": "graspsense.planning.planar.pregrasp",
    "Subtask": "graspsense.planning.planar.behaviours",
    "assign_subtasks": "graspsense.planning.planar.behaviours",
    "contact_geometry": "graspsense.planning.planar.behaviours",
    "migration_field": "graspsense.planning.planar.behaviours",
    "pregrasp": "graspsense.planning.planar.pregrasp",
    "Policy": "graspsense.planning.planar.policy",
    "migration_policy": "graspsense.planning.planar.policy",
    "Constraints": "graspsense.planning.planar.problem",
    "PlanarProblem": "graspsense.planning.planar.problem",
    "parse_arcs": "graspsense.planning.planar.problem",
    "Move": "graspsense.planning.regrasp",
    "RegraspStage": "graspsense.planning.regrasp",
    "regrasp": "graspsense.planning.planar.regrasp",
    "EVENTS": "graspsense.planning.planar.state_machine",
    "STATES": "graspsense.planning.planar.state_machine",
    "PlannerConfig": "graspsense.planning.planar.state_machine",
    "PlanResult": "graspsense.planning.planar.state_machine",
    "StateMachineError": "graspsense.planning.machine",
    "plan_grasp": "graspsense.planning.planar.state_machine",
    "AXES_2D": "graspsense.planning.tasks",
    "AXES_3D": "graspsense.planning.tasks",
    "Task": "graspsense.planning.tasks",
    "deemphasise": "graspsense.planning.tasks",
    "hypercube": "graspsense.planning.tasks",
    "parse_task": "graspsense.planning.tasks",
    "GraspQuality": "graspsense.planning.wrench",
    "Sufficiency": "graspsense.planning.wrench",
    "error2": "graspsense.planning.wrench",
    "error_sum": "graspsense.planning.wrench",
    "error_vectors": "graspsense.planning.wrench",
    "evaluate_grasp": "graspsense.planning.wrench",
    "extents": "graspsense.planning.wrench",
    "ferrari_canny": "graspsense.planning.wrench",
    "grip_transform_2d": "graspsense.planning.wrench",
    "is_covered": "graspsense.planning.wrench",
    "min_normal_force": "graspsense.planning.wrench",
    "residual2": "graspsense.planning.wrench",
    "sufficiency": "graspsense.planning.wrench",
    "task_errors": "graspsense.planning.wrench",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
