"""The closed loop: the exploration agent, its worlds (the live workcell, a recorded run),
the run recorder, explore and replay, the report and the viewer, sweeps and the loop
benchmark.

Entry points: :func:`explore` (the main job), :func:`replay`, :func:`sweep`, and
:func:`load_scene` with :func:`write_view_html` to look at a run.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "AgentConfig": "graspsense.planning.loop.agent",
    "Divergence": "graspsense.planning.loop.agent",
    "ExploreResult": "graspsense.planning.loop.agent",
    "explore_loop": "graspsense.planning.loop.agent",
    "DEFAULT_OBJECT": "graspsense.planning.loop.explore",
    "explore": "graspsense.planning.loop.explore",
    "replay": "graspsense.planning.loop.explore",
    "run_name": "graspsense.planning.loop.explore",
    "headline": "graspsense.planning.loop.report",
    "write_report": "graspsense.planning.loop.report",
    "run_one": "graspsense.planning.loop.sweep",
    "sweep": "graspsense.planning.loop.sweep",
    "ViewScene": "graspsense.planning.loop.viewer",
    "load_scene": "graspsense.planning.loop.viewer",
    "write_view_html": "graspsense.planning.loop.viewer",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
