"""One way to build a spatial grasp problem: a typed scenario.

A :class:`SpatialScenario` holds everything but the surface: the contact model, the task,
the surface coordinates, the force model's resolution, and where contacts may sit (the
sides only, a margin from creases for a fingertip of the hand's radius). Its
:meth:`~SpatialScenario.problem` returns a :class:`SpatialProblem` that is complete: the
sides' band of ``v`` (which depends on the surface's coordinates, so it can only be known
once they are made) is set before it is returned, not by the caller afterwards.

The command line's ``grasp``, the grasp benchmark and the exploration agent each build
their problems through here.
"""

from __future__ import annotations

from dataclasses import dataclass

from graspsense.planning.spatial.problem import SpatialProblem

__all__ = ["SpatialScenario"]


@dataclass(frozen=True)
class SpatialScenario:
    """What a spatial problem is, but for its surface.

    Attributes
    ----------
    contact : str
        ``frictionless``, ``friction`` or ``soft``.
    mu : float
        Friction coefficient.
    task : str
        A 6-D task spec (:func:`graspsense.planning.tasks.parse_task`).
    param : str
        ``prism`` or ``spherical`` surface coordinates.
    sides_only : bool
        Contacts only on the sides (between a prism's caps, within 50 degrees of the
        equator for spherical coordinates), as for a hand that closes from around.
    edge_margin : float
        Least distance (m) of a contact from a valley (a fingertip's radius; from a
        ridge a quarter of it).
    approach : float
        How far (m) along the outward normal from its contact a fingertip's centre
        starts closing: that point too must clear the support (the problem's
        ``min_height``), or the table stops the finger before it touches.
    grid, harmonics : (int, int)
        The force model's cells and final harmonics.
    """

    contact: str = "friction"
    mu: float = 0.5
    task: str = "hypercube"
    param: str = "prism"
    sides_only: bool = True
    edge_margin: float = 0.0
    approach: float = 0.0
    grid: tuple = (64, 32)
    harmonics: tuple = (8, 8)

    @classmethod
    def for_hand(cls, hand, **kw) -> SpatialScenario:
        """The scenario for a hand's fingertips: the valley margin its tip's radius, the
        approach from the trial's standoff (``modeling.hand.APPROACH_STANDOFF``)."""
        from graspsense.modeling.hand import APPROACH_STANDOFF

        return cls(edge_margin=hand.tip_radius,
                   approach=hand.tip_radius + APPROACH_STANDOFF, **kw)

    def problem(self, triangles, ids=None) -> SpatialProblem:
        """The problem on ``triangles`` (n, 3, 3) (object frame, m), with the triangles'
        stable ``ids`` (n,) when they are a patch model's."""
        from graspsense.modeling.spatial.contacts import ContactModel3D
        from graspsense.planning.tasks import parse_task

        P = SpatialProblem(triangles, ContactModel3D(self.contact, mu=self.mu),
                           parse_task(self.task, dim=6), param=self.param, grid=self.grid,
                           harmonics=self.harmonics, edge_margin=self.edge_margin, ids=ids,
                           approach=self.approach)
        if self.sides_only:
            P.v_range = P.side_band()
        return P
