"""planning.planar.pregrasp: the hand frame moves, the contacts ride with it."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support import square_problem

from graspsense.planning.planar.pregrasp import PlanarHand, pregrasp


def test_pregrasp_lowers_the_error_and_keeps_contacts_on_the_surface():
    p = square_problem(1)
    hand = PlanarHand(3, reach=4.0)
    pose0 = np.array([0.3, -0.2, 0.4])
    u0 = hand.contacts(p, pose0)
    r = pregrasp(p, hand, pose0)
    assert r.steps > 0
    model = p.model()
    assert p.objective(model, r.us) < p.objective(model, u0)
    np.testing.assert_allclose(r.us, hand.contacts(p, r.pose))


@given(st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-7, 7)),
                min_size=1, max_size=6))
def test_many_hand_poses_in_one_cast_equal_one_pose_at_a_time(poses):
    # Pregrasp's finite differences cast the rays of six hand poses at once
    p = square_problem()
    hand = PlanarHand(4, reach=3.0)
    poses.append((3.0, 3.0, 0.0))  # a pose whose fingers miss the square: NaN rows
    many = hand.contacts_at(p, poses)
    assert many.shape == (len(poses), 4)
    for row, pose in zip(many, poses, strict=True):
        one = hand.contacts(p, pose)
        if one is None:
            assert np.isnan(row).any()
        else:
            np.testing.assert_array_equal(row, one)
    assert np.isnan(many[-1]).any()


def test_pregrasp_rejects_a_pose_that_misses():
    p = square_problem()
    with pytest.raises(ValueError, match="misses"):
        pregrasp(p, PlanarHand(3, reach=4.0), [10.0, 10.0, 0.0])
