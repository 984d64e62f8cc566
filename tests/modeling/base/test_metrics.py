"""modeling.base.metrics: the one Chamfer distance and F-score, against exact values.

Two unit squares 1 cm apart: every sample of one is exactly 1 cm from the other (its
foot lies inside it), so the Chamfer distance is 2 cm and the F-score is 1 at any
threshold above 1 cm and 0 below (thresholds 0.8 and 1.6 cm: 1% and 2% of 0.8 m).
"""

import numpy as np
import pytest

from graspsense.modeling.base.metrics import (
    fscore,
    mesh_distance,
    object_diagonal,
    surface_metrics,
)

SQUARE = np.array([[[0.0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0.0, 0, 0], [1, 1, 0], [0, 1, 0]]])


def test_two_parallel_squares():
    m = surface_metrics(SQUARE + [0, 0, 0.01], SQUARE, n=4000, seed=0, diagonal=0.8)
    assert m["chamfer_m"] == pytest.approx(0.02, abs=1e-6)
    assert m["accuracy_m"] == pytest.approx(0.01, abs=1e-6)
    assert m["fscore_2pct"] == 1.0 and m["fscore_1pct"] == 0.0
    same = surface_metrics(SQUARE, SQUARE, n=2000, seed=1)
    assert same["chamfer_m"] < 1e-6 and same["fscore_1pct"] == 1.0


def test_quadrature_gives_the_same_exact_values_and_ignores_subdivision():
    # the two squares again, the reconstruction integrated instead of drawn: 2 cm, and F
    # 1 at 2% (1.6 cm), 0 at 1%, exactly as above
    m = surface_metrics(SQUARE + [0, 0, 0.01], SQUARE, n=4000, seed=0, diagonal=0.8,
                        quadrature=True)
    assert m["chamfer_m"] == pytest.approx(0.02, abs=1e-9)
    assert m["fscore_2pct"] == 1.0 and m["fscore_1pct"] == 0.0
    # A tilted square z = 0.05 x against the flat one, and the same surface with one
    # triangle split in four: the mean distance is 0.05 * 1/2 = 0.025 exactly (x uniform
    # over the square). Integrated at 500 points per square metre, both come within 2% of
    # it and within 0.5% of each other: the split changes the points, not the integral
    # (drawn afresh at seeds 0-2 the two differ by 2.4-10%)
    tilt = SQUARE.copy()
    tilt[..., 2] = 0.05 * tilt[..., 0]
    a, b, c = tilt[0]
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    split = np.concatenate([tilt[1:], [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]])
    quad = [surface_metrics(x, SQUARE, n=500, seed=3, quadrature=True)["accuracy_m"]
            for x in (tilt, split)]
    assert quad == pytest.approx([0.025, 0.025], rel=0.02)
    assert quad[1] == pytest.approx(quad[0], rel=0.005)
    with pytest.raises(ValueError, match="quadrature needs a triangle mesh"):
        surface_metrics(np.zeros((5, 3)), SQUARE, quadrature=True)


def test_points_are_reached_by_their_nearest_point_and_empty_is_infinite():
    pts = np.c_[np.random.default_rng(2).random((3000, 2)), np.zeros(3000)]
    m = surface_metrics(pts, SQUARE, n=3000)
    assert m["accuracy_m"] < 1e-6 and m["completeness_m"] < 0.02
    assert surface_metrics(np.zeros((0, 3)), SQUARE)["chamfer_m"] == np.inf


def test_distances_and_diagonal_by_hand():
    d = mesh_distance(np.array([[0.5, 0.5, 2.0], [2.0, 0.5, 0.0]]), SQUARE)
    assert d == pytest.approx([2.0, 1.0], abs=1e-6)
    assert np.isinf(mesh_distance(np.zeros((1, 3)), np.zeros((0, 3, 3)))).all()
    assert object_diagonal(SQUARE) == pytest.approx(np.sqrt(2))
    assert fscore(np.array([0.0, 1.0]), np.array([0.0]), 0.5) == pytest.approx(2 / 3)


def test_finite_median_leaves_out_what_is_not_a_number():
    from graspsense.modeling.base.metrics import finite_median

    # by hand: the finite values 1, 3, 4 -> 3; None and infinities are runs that found
    # nothing; an empty or all-missing list has no median
    assert finite_median([4, None, 1, float("inf"), 3, float("nan")]) == 3.0
    assert finite_median([1, 2]) == 1.5 and isinstance(finite_median([2]), float)
    assert finite_median([]) is None and finite_median([None, float("-inf")]) is None
