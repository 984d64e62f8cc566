"""Spatial grasp planning: the problem on a triangle surface, Contact Geometry over (u, v),
the hand's reach and refinements (manipulability, PKA), the state machine, A* and the
sampling baseline, regrasp, figures and the grasp benchmark.

Entry points: :func:`plan_grasp_3d` (the state machine on a problem),
:func:`plan_spatial_grasp` (a grasp for a hand, by the behaviours or A*), with
:class:`SpatialScenario` to build the problem from a mesh.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "AStar3DResult": "graspsense.planning.spatial.astar",
    "astar_plan_3d": "graspsense.planning.spatial.astar",
    "SpatialGrasp": "graspsense.planning.spatial.grasp",
    "plan_spatial_grasp": "graspsense.planning.spatial.grasp",
    "SpatialProblem": "graspsense.planning.spatial.problem",
    "sample_grasp": "graspsense.planning.spatial.sampling",
    "SpatialScenario": "graspsense.planning.spatial.scenario",
    "Plan3DResult": "graspsense.planning.spatial.state_machine",
    "Planner3DConfig": "graspsense.planning.spatial.state_machine",
    "plan_grasp_3d": "graspsense.planning.spatial.state_machine",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
