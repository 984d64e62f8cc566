"""planning.machine: the state machines' shared stop test and state loop."""

import pytest

from graspsense.planning.machine import Machine, StateMachineError


class _Toy(Machine):
    """Counts down from A to B to DONE, remembering what it considered."""

    def __init__(self, stop_at_goal):
        self.cfg = type("Cfg", (), {"stop_at_goal": stop_at_goal})()
        self.p = type("P", (), {"goal": staticmethod(lambda c: c == "goal")})()
        self.state, self.seen, self.visited = "A", [], []

    def _consider(self, contacts):
        self.seen.append(contacts)

    def _a(self):
        self.visited.append("A")
        self.state = "B"

    def _b(self):
        self.visited.append("B")
        self.state = "DONE"


def test_states_run_until_done_and_the_stop_test_follows_the_setting():
    m = _Toy(stop_at_goal=True)
    m._run_states()
    assert m.visited == ["A", "B"] and m.state == "DONE"
    assert m._stop("goal") and m.seen == ["goal"]
    assert not m._stop("not yet") and m.seen == ["goal"]
    assert not _Toy(stop_at_goal=False)._stop("goal")


def test_the_error_is_a_runtime_error():
    with pytest.raises(RuntimeError, match="broken"):
        raise StateMachineError("broken")
