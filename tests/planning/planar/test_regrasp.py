"""planning.planar.regrasp: task sequences, stable migration, blocked lifts."""

import numpy as np
import pytest

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.planar.regrasp import regrasp
from graspsense.planning.planar.state_machine import PlannerConfig
from graspsense.planning.tasks import deemphasise, parse_task
from graspsense.planning.wrench import sufficiency


def _make(kind):
    sq = make_contour("square")
    return lambda task: PlanarProblem(sq, ContactModel(kind), task)


TASKS = [parse_task("hypercube"), deemphasise("fx", 0.2), parse_task("+mz")]


def test_demo_sequence_with_friction_migrates_stably():
    make = _make("friction")
    stages = regrasp(make, TASKS, PlannerConfig(n_contacts=4))
    assert len(stages) == 3
    for k, st in enumerate(stages):
        assert st.quality.goal
        if k == 0:
            continue
        hold = make(stages[k - 1].task)
        cur = stages[k - 1].final.copy()
        for mv in st.moves:  # replay each lift: the others must hold the previous task
            rest = np.delete(cur, mv.contact)
            assert sufficiency(hold.generators(rest), hold.task).sufficient
            assert cur[mv.contact] == mv.lifted_from
            cur[mv.contact] = mv.placed_at
        np.testing.assert_allclose(cur, st.final)
    assert sum(len(s.moves) for s in stages) >= 1


def test_four_frictionless_contacts_cannot_lift():
    # planar force closure needs four frictionless contacts: removing one never leaves a
    # sufficient grasp, so every wanted move is blocked and the grasp is kept
    make = _make("frictionless")
    stages = regrasp(make, [parse_task("hypercube"), parse_task("+mz")],
                     PlannerConfig(n_contacts=4))
    last = stages[-1]
    if not np.allclose(last.target, last.start):
        assert last.blocked and not last.moves
        np.testing.assert_allclose(last.final, last.start)


def test_needs_a_task():
    with pytest.raises(ValueError, match="at least one task"):
        regrasp(_make("friction"), [])
