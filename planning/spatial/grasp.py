"""A spatial grasp planned once on a model, by the behaviours or by A*: what ``graspsense
grasp`` plans and draws before the physics trial.

:func:`plan_spatial_grasp` runs the spatial state machine
(:func:`~graspsense.planning.spatial.state_machine.plan_grasp_3d`) or A* from seeded
starts (:func:`~graspsense.planning.spatial.astar.astar_plan_3d`), and returns a
:class:`SpatialGrasp`: the contacts on the surface, their quality, the hand's reach (the
behaviours place the palm themselves; after A* the reach is solved for its contacts), the
trace and each contact's path. :func:`grasp_figures` draws it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.spatial.problem import SpatialProblem, SurfaceHits

__all__ = ["SpatialGrasp", "plan_spatial_grasp", "grasp_figures", "METHODS"]

METHODS = ("behaviours", "astar")


@dataclass
class SpatialGrasp:
    """A planned spatial grasp.

    Attributes
    ----------
    method : str
        ``behaviours`` or ``astar``.
    uv : ndarray, shape (k, 2)
        The contacts' surface coordinates.
    hits : SurfaceHits
        Where they lie (object frame) and their inward normals.
    quality : GraspQuality
    reach : Reach or None
        The palm pose and finger joints; None when a contact missed the surface.
    trace : list of dict
        The planner's steps (A*: one summary entry).
    paths : list
        Each contact's surface coordinates along the search.
    hand_index : float or None
        The hand's manipulability index (behaviours only).
    hand_index_trace : list
        Along the Manipulability behaviour's moves.
    plan_s : float
        Planning time (s).
    """

    __repr__ = short_repr

    method: str
    uv: np.ndarray
    hits: SurfaceHits
    quality: object
    reach: object
    trace: list
    paths: list
    hand_index: float | None
    hand_index_trace: list
    plan_s: float

    @property
    def points(self) -> np.ndarray:
        return self.hits.points

    @property
    def normals(self) -> np.ndarray:
        return self.hits.normals


def plan_spatial_grasp(P: SpatialProblem, hand, method: str = "behaviours", seed: int = 0,
                       refine: str = "manipulability",
                       time_limit: float = 60.0) -> SpatialGrasp:
    """Plan a grasp with ``hand`` (a HandSpec, one finger a contact) on ``P``.

    Raises
    ------
    ValueError
        An unknown method.
    """
    from graspsense.planning.spatial.reach import reach
    from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

    if method not in METHODS:
        raise ValueError(f"unknown method '{method}'; expected one of {', '.join(METHODS)}")
    t0 = time.perf_counter()
    if method == "behaviours":
        cfg = Planner3DConfig(n_contacts=hand.fingers, seed=seed, hand=hand, refine=refine)
        plan = plan_grasp_3d(P, cfg)
        uv, r, trace, paths = plan.uv, plan.reach, plan.trace, plan.paths
        hidx, htrace = plan.hand_index, plan.hand_index_trace
    else:
        from graspsense.planning.spatial.astar import astar_plan_3d

        rng = np.random.default_rng(seed)
        start = np.array([P.sample(rng, j) for j in range(hand.fingers)])
        a = astar_plan_3d(P, start, time_limit=time_limit)
        uv, r = a.uv, None
        trace = [{"method": "astar", "found": a.found, "reason": a.reason,
                  "expansions": a.expansions, "cost_m": a.cost, "t": a.time_s}]
        paths = [[tuple(x), tuple(y)] for x, y in zip(start.tolist(), uv.tolist(),
                                                       strict=True)]
        hidx, htrace = None, []
    plan_s = time.perf_counter() - t0
    h = P.surface(uv)
    if r is None and h.valid.all():
        r = reach(h.points, h.normals, hand, triangles=P.triangles)
    return SpatialGrasp(method, uv, h, P.evaluate(uv), r, trace, paths, hidx, htrace, plan_s)


def grasp_figures(P: SpatialProblem, g: SpatialGrasp, hand, fig_dir, title: str) -> list:
    """The grasp's contacts, its wrench space, the palm pose (when the hand's reach was
    solved) and the hand index along the refinement, as PNGs in ``fig_dir``."""
    from pathlib import Path

    from graspsense.planning.spatial.figures import (
        contacts_figure,
        hand_figure,
        hand_index_figure,
        wrench_figure,
    )

    fig_dir = Path(fig_dir)
    q, r = g.quality, g.reach
    made = [contacts_figure(P, g, fig_dir / "contacts.png",
                            f"{title}: {'sufficient' if q.sufficient else 'not sufficient'}"),
            wrench_figure(q, P.task, fig_dir / "wrench.png")]
    if r is not None:
        made.append(hand_figure(P, g.points, g.normals, r.X_OH, hand, r.joints,
                                fig_dir / "hand.png",
                                f"palm pose ({'reachable' if r.reachable else 'unreachable'})"))
    if g.hand_index_trace:
        made.append(hand_index_figure(g.hand_index_trace, fig_dir / "hand_index.png"))
    return made
