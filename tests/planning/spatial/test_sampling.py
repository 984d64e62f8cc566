"""planning.spatial.sampling: random force-closure sets ranked by epsilon."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec
from graspsense.planning.spatial.sampling import sample_grasp
from graspsense.planning.wrench import ferrari_canny


@pytest.fixture(scope="module")
def cube(side_cube):
    return side_cube


def test_keeps_the_best_sufficient_sample(cube):
    s = sample_grasp(cube, 3, samples=60, seed=1)
    assert s.uv is not None and s.sufficient_samples > 0 and s.samples == 60
    assert cube.goal(s.uv)
    assert s.epsilon == pytest.approx(ferrari_canny(cube.generators(s.uv), 1.0))
    assert 0 < s.time_to_first_s <= s.time_s
    # the same seed draws the same sets
    assert np.allclose(sample_grasp(cube, 3, samples=60, seed=1).uv, s.uv)


def test_with_a_hand_the_chosen_set_is_reachable(cube):
    s = sample_grasp(cube, 3, samples=60, seed=2, hand=HandSpec())
    assert s.uv is None or (s.reach is not None and s.reach.reachable)


def test_validation(cube):
    with pytest.raises(ValueError, match="samples must be >= 1"):
        sample_grasp(cube, 3, samples=0)


def test_ranked_samples_keep_force_closure_sets_by_epsilon_whether_or_not_covered(cube):
    # A task fifty times the unit hypercube is out of any three fingertips' reach at unit
    # normal force (no sample covers it), yet force closure does not depend on the task's
    # magnitudes: the sufficient sets are kept all the same, ranked by epsilon.
    from graspsense.planning.spatial.problem import SpatialProblem
    from graspsense.planning.spatial.sampling import ranked_samples
    from graspsense.planning.tasks import hypercube
    from graspsense.planning.wrench import sufficiency

    big = SpatialProblem(cube.triangles, cube.contact, hypercube(6, magnitude=50.0),
                         param=cube.param.name)
    big.v_range = cube.v_range
    goals, _ = ranked_samples(big, 3, 60, np.random.default_rng(3), keep="goal")
    kept, first = ranked_samples(big, 3, 60, np.random.default_rng(3), keep="sufficient")
    assert goals == [] and len(kept) > 0 and first is not None
    eps = [e for e, _ in kept]
    assert eps == sorted(eps, reverse=True)
    for e, uv in kept:
        g = big.generators(uv)
        assert sufficiency(g, big.task).sufficient and not big.goal_of(g)
        assert e == pytest.approx(ferrari_canny(g, 1.0))
    with pytest.raises(ValueError, match="keep must be one of goal, sufficient"):
        ranked_samples(big, 3, 1, np.random.default_rng(0), keep="covered")
