"""planning.planar.policy: zeros of the migration rule and their stability."""

import numpy as np
import pytest

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.planning.planar.policy import migration_policy
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.tasks import hypercube


def _p(k):
    return PlanarProblem(make_contour("square"), ContactModel(), hypercube(), 64, k)


def test_one_harmonic_square_has_a_single_attractor_opposite():
    pol = migration_policy(_p(1), 0.0)
    stable = [z for z in pol.zeros if z["kind"] == "stable"]
    unstable = [z for z in pol.zeros if z["kind"] == "unstable"]
    assert [z["u"] for z in stable] == [pytest.approx(4.0, abs=1e-9)]
    assert [z["u"] for z in unstable] == [pytest.approx(0.0, abs=1e-9)]
    assert not any(z["jump"] for z in pol.zeros)


def test_exact_square_attracts_to_edge_midpoints_and_corners_repel():
    pol = migration_policy(_p("exact"), 0.0)
    stable = sorted(z["u"] for z in pol.zeros if z["kind"] == "stable")
    np.testing.assert_allclose(stable, [0, 2, 4, 6], atol=1e-9)
    rep = [z for z in pol.zeros if z["kind"] == "unstable"]
    np.testing.assert_allclose(sorted(z["u"] for z in rep), [1, 3, 5, 7], atol=1e-9)
    assert all(z["jump"] for z in rep)  # discontinuities at the corners


def test_validation():
    with pytest.raises(ValueError, match="points must be"):
        migration_policy(_p(1), 0.0, points=4)
    with pytest.raises(ValueError, match="finite"):
        migration_policy(_p(1), float("nan"))
