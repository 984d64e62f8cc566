"""planning.regrasp: the migration rule and the task sequence, by hand."""

import numpy as np
import pytest

from graspsense.planning.regrasp import migrate, serve_tasks


def test_migrate_lifts_the_longest_move_first_and_blocks_the_rest():
    cur = np.array([0.0, 1.0, 2.0])
    tgt = np.array([3.0, 1.5, 2.0])
    # the others hold only while contact 2 stays put
    final, lifts, blocked = migrate(cur, tgt, [0, 1], lambda rest: 2.0 in rest)
    assert [j for j, _, _ in lifts] == [0, 1] and blocked == []
    np.testing.assert_allclose(final, tgt)
    final, lifts, blocked = migrate(cur, tgt, [0, 1], lambda rest: False)
    assert lifts == [] and blocked == [0, 1]
    np.testing.assert_allclose(final, cur)


class _Plan:
    def __init__(self, start, end):
        self.trace = [{"contacts": list(start)}]
        self.end = np.array(end, dtype=float)


class _Problem:
    def __init__(self, task):
        self.task = task

    def evaluate(self, contacts):
        return ("quality", self.task, tuple(contacts))


def test_the_sequence_plans_the_first_task_then_resumes_and_migrates():
    calls = []

    def plan(problem, config, init=None):
        calls.append((config, problem.task, None if init is None else tuple(init)))
        return _Plan([0.0, 1.0] if init is None else init,
                     [0.5, 1.5] if config == "first" else [2.0, 3.0])

    def migrate_to(hold, cur, target):
        calls.append(("migrate", hold.task))
        return target.copy(), ["moved"], []

    stages = serve_tasks(_Problem, ["a", "b"], plan, "first", "resume", None,
                         lambda p: p.end, migrate_to)
    assert calls == [("first", "a", None), ("resume", "b", (0.5, 1.5)), ("migrate", "a")]
    second = stages[1]
    assert second.task == "b" and second.start.tolist() == [0.5, 1.5]
    assert second.final.tolist() == [2.0, 3.0] and second.moves == ["moved"]
    assert second.quality == ("quality", "b", (2.0, 3.0))
    assert stages[0].moves == [] and stages[0].start.tolist() == [0.0, 1.0]
    with pytest.raises(ValueError, match="at least one task"):
        serve_tasks(_Problem, [], plan, "first", "resume", None, lambda p: p.end, migrate_to)
