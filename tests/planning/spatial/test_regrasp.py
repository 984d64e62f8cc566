"""planning.spatial.regrasp: a contact lifts only when the rest hold the previous task."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.regrasp import regrasp_3d
from graspsense.planning.spatial.state_machine import Planner3DConfig
from graspsense.planning.tasks import Task, hypercube, parse_task


def _maker(kind):
    def make(task):
        P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D(kind, mu=0.8), task)
        P.v_range = P.side_band()
        return P
    return make


def test_three_point_contacts_cannot_lift_one_in_six_d():
    # two point contacts with friction are rank 5 at most: never sufficient, so nothing
    # may lift and a change of grasp is reported as blocked
    st = regrasp_3d(_maker("friction"), [hypercube(6), parse_task("fz,mx", dim=6)],
                    Planner3DConfig(seed=0, n_contacts=3))
    assert len(st) == 2 and st[0].quality.sufficient
    second = st[1]
    assert second.moves == []
    np.testing.assert_allclose(second.final, second.start)
    moved = [j for j in range(3) if np.max(np.abs(second.target[j] - second.start[j])) > 1e-9]
    assert second.blocked == moved


def test_four_soft_contacts_migrate_one_at_a_time_while_the_rest_hold():
    make = _maker("soft")
    # the hypercube grasp of this seed reaches 3.5 along +mz (and serves +fz as it is, so
    # that would move nothing): a +mz task of 4 needs a change of grasp
    mz4 = Task(np.eye(6)[[5]], [4.0], [0.0], name="+mz x4")
    first = regrasp_3d(make, [hypercube(6)], Planner3DConfig(seed=1, n_contacts=4))[0]
    assert not make(mz4).evaluate(first.final, with_efficiency=False).covered
    st = regrasp_3d(make, [hypercube(6), mz4], Planner3DConfig(seed=1, n_contacts=4))
    hold = make(hypercube(6))
    assert len(st[1].moves) >= 1 and st[1].blocked == [] and st[1].quality.covered
    cur = st[1].start.copy()
    for m in st[1].moves:  # every lift left a sufficient grasp for the held task
        rest = np.delete(cur, m.contact, axis=0)
        assert hold.evaluate(rest, with_efficiency=False).sufficient
        cur[m.contact] = m.placed_at
    np.testing.assert_allclose(cur, st[1].final)


def test_validation():
    with pytest.raises(ValueError, match="at least one task"):
        regrasp_3d(_maker("friction"), [])
