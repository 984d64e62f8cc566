"""What the planar and the spatial state machines share (docs/design.md section 7): the
error a broken pre- or postcondition raises, stopping at a first goal when asked, and
running the states until DONE or FAILED.

Each machine (:mod:`graspsense.planning.planar.state_machine`,
:mod:`graspsense.planning.spatial.state_machine`) has its own states, transitions and
checks; it runs state ``NAME`` by calling its method ``_name``.
"""

from __future__ import annotations

__all__ = ["StateMachineError", "Machine"]


class StateMachineError(RuntimeError):
    """A pre- or postcondition of a state failed: a bug in the planner, not bad input."""


class Machine:
    """The common part of a state machine over a problem ``p`` with settings ``cfg``.

    A subclass sets ``p``, ``cfg`` and ``state``, and defines ``_consider(contacts)``
    (remember a grasp and return its quality) and a method per state.
    """

    def _stop(self, contacts) -> bool:
        """Contact Geometry's stop test: with ``stop_at_goal``, a goal grasp ends the run
        (and is remembered)."""
        if self.cfg.stop_at_goal and self.p.goal(contacts):
            self._consider(contacts)
            return True
        return False

    def _run_states(self) -> None:
        while self.state not in ("DONE", "FAILED"):
            getattr(self, "_" + self.state.lower())()
