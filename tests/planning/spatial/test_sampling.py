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
