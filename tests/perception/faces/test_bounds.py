"""perception.faces.bounds: the small polygon steps of bounding a face, by hand."""

import numpy as np

from graspsense.perception.faces.bounds import convex_hull, simplify, snap

SQUARE = np.array([[0, 0], [0.04, 0], [0.04, 0.04], [0, 0.04]], dtype=float)


def test_convex_hull_keeps_the_corners_as_given():
    pts = np.r_[SQUARE, [[0.02, 0.02], [0.01, 0.03]]]
    h = convex_hull(pts)
    assert sorted(map(tuple, h)) == sorted(map(tuple, SQUARE))
    assert h.dtype == np.float64


def test_simplify_merges_near_vertices_and_drops_collinear_ones():
    poly = np.array([[0, 0], [0.02, 0.0], [0.04, 0], [0.04, 0.04], [0.04, 0.04 + 1e-4],
                     [0, 0.04]], dtype=float)
    out = simplify(poly)
    assert len(out) == 4
    assert sorted(map(tuple, np.round(out, 9))) == sorted(map(tuple, SQUARE))


def test_snap_moves_only_points_within_reach():
    pts = np.array([[0.001, 0.0], [0.02, 0.02]])
    out = snap(pts, SQUARE, reach=0.002)
    assert out[0].tolist() == [0.0, 0.0] and out[1].tolist() == [0.02, 0.02]
    assert snap(pts, np.zeros((0, 2)), 0.002) is pts
