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


def test_ranked_samples_keep_goals_by_epsilon_and_force_closure_is_not_enough(cube):
    # A task fifty times the unit hypercube is out of any three fingertips' reach at unit
    # normal force, so no sample is a goal, though force closure does not depend on the
    # task's magnitudes and the same draws hold sufficient sets (rank_sufficient keeps
    # them); at the unit task the goals come back ranked by epsilon.
    from graspsense.planning.spatial.problem import SpatialProblem
    from graspsense.planning.spatial.sampling import rank_sufficient, ranked_samples
    from graspsense.planning.tasks import hypercube

    big = SpatialProblem(cube.triangles, cube.contact, hypercube(6, magnitude=50.0),
                         param=cube.param.name)
    big.v_range = cube.v_range
    goals, first = ranked_samples(big, 3, 60, np.random.default_rng(3))
    assert goals == [] and first is None
    drawn = np.random.default_rng(3)
    sets = np.array([[big.sample(drawn, j) for j in range(3)] for _ in range(60)])
    assert len(rank_sufficient(big, sets)) > 0
    goals, first = ranked_samples(cube, 3, 60, np.random.default_rng(3))
    assert len(goals) > 0 and first is not None
    eps = [e for e, _ in goals]
    assert eps == sorted(eps, reverse=True)
    for e, uv in goals:
        assert cube.goal(uv) and e == pytest.approx(ferrari_canny(cube.generators(uv), 1.0))


def test_uniform_sets_are_accessible_and_spread_over_the_surface(cube):
    # every contact of every set where ranked_samples could have drawn it; on the cube's
    # side band (access everywhere but near the edges) the 200 sets come in one batch,
    # and the azimuths spread over all four faces: each quarter of the turn holds about a
    # quarter of them (binomial(600, 1/4): 150 +- 11, so 100 is over 4 deviations off)
    from graspsense.planning.spatial.sampling import uniform_sets

    sets = uniform_sets(cube, 3, 200, np.random.default_rng(4))
    assert sets.shape == (200, 3, 2)
    for j in range(3):
        assert cube.accessible(sets[:, j], [j] * 200).all()
    quarter = np.floor(cube.wrap(sets.reshape(-1, 2))[:, 0] / (np.pi / 2)).astype(int)
    assert np.all(np.bincount(quarter, minlength=4) > 100)
    again = uniform_sets(cube, 3, 200, np.random.default_rng(4))
    np.testing.assert_array_equal(again, sets)  # seeded: the same draws
    with pytest.raises(ValueError, match="count and n_contacts must be >= 1"):
        uniform_sets(cube, 3, 0, np.random.default_rng(0))


def test_hand_shaped_sets_are_a_turn_over_the_fingers_apart_at_one_height(cube):
    # by construction: contact i at u0 + 2 pi i / 3 within 0.1 rad, every height within 2%
    # of the period of one v; only sets whose every contact is accessible come back
    from graspsense.planning.spatial.sampling import hand_shaped_sets

    sets = hand_shaped_sets(cube, 3, 3, 100, np.random.default_rng(5))
    assert 0 < len(sets) <= 100 and sets.shape[1:] == (3, 2)
    assert cube.accessible(sets.reshape(-1, 2), [0, 1, 2] * len(sets)).all()
    pu, pv = cube.periods
    step = (sets[:, 1:, 0] - sets[:, :-1, 0]) % pu  # the turn from one contact to the next
    assert np.all(np.abs(step - 2 * np.pi / 3) <= 0.2 + 1e-9)
    assert np.all(np.ptp(sets[:, :, 1], axis=1) <= 0.04 * pv + 1e-9)
    with pytest.raises(ValueError, match="count, n_contacts and fingers must be >= 1"):
        hand_shaped_sets(cube, 3, 0, 10, np.random.default_rng(0))


def test_rank_sufficient_keeps_force_closure_by_epsilon(cube):
    from graspsense.planning.spatial.sampling import rank_sufficient, uniform_sets
    from graspsense.planning.wrench import sufficiency

    sets = uniform_sets(cube, 3, 40, np.random.default_rng(6))
    ranked = rank_sufficient(cube, sets)
    kept = {uv.tobytes() for _, uv in ranked}
    for uv in sets:  # exactly the sufficient ones, each with its own epsilon
        g = cube.generators(uv)
        assert (uv.tobytes() in kept) == bool(len(g) and sufficiency(g, cube.task).sufficient)
    eps = [e for e, _ in ranked]
    assert eps == sorted(eps, reverse=True) and len(ranked) > 0
    for e, uv in ranked:
        assert e == pytest.approx(ferrari_canny(cube.generators(uv), 1.0))
    assert rank_sufficient(cube, np.zeros((0, 3, 2))) == []
