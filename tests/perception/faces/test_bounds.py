"""perception.faces.bounds: the small polygon steps of bounding a face, by hand."""

import numpy as np
import pytest

from graspsense.perception.faces.bounds import (
    chain_loop,
    convex_hull,
    face_triangles,
    loop_inside,
    simplify,
    snap,
)
from graspsense.perception.faces.planes import Face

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


L_OUTLINE = np.array([[0, 0], [0.1, 0], [0.1, 0.05], [0.05, 0.05], [0.05, 0.1], [0, 0.1]])


def _edges(poly):
    return np.stack([poly, np.roll(poly, -1, axis=0)], axis=1)


def test_chain_loop_closes_a_concave_outline_from_shuffled_reversed_segments():
    rng = np.random.default_rng(3)
    seg = _edges(L_OUTLINE)[rng.permutation(6)]
    seg[::2] = seg[::2, ::-1]  # half of them run the other way
    seg = seg + rng.uniform(-5e-4, 5e-4, seg.shape)  # ends 1 mm apart at most: one corner
    loop = chain_loop(np.r_[seg, seg[:2]], reach=2e-3)  # two edges seen twice: one each
    assert loop is not None and len(loop) == 6
    # the same corners, in the outline's cyclic order one way or the other
    k = int(np.argmin(np.linalg.norm(loop - L_OUTLINE[0], axis=1)))
    loop = np.roll(loop, -k, axis=0)
    if np.linalg.norm(loop[1] - L_OUTLINE[1]) > 1e-3:
        loop = np.r_[loop[:1], loop[1:][::-1]]
    np.testing.assert_allclose(loop, L_OUTLINE, atol=5e-4)


def test_chain_loop_refuses_what_is_no_simple_loop():
    edges = _edges(L_OUTLINE)
    assert chain_loop(edges[:5], 2e-3) is None  # a gap: one edge unseen
    inside = np.array([[[0.01, 0.01], [0.03, 0.03]]])
    assert chain_loop(np.r_[edges, inside], 2e-3) is None  # a line inside the face
    # two separate squares: every corner has two ends, but they are two cycles
    sq = np.array([[0, 0], [0.01, 0], [0.01, 0.01], [0, 0.01]])
    assert chain_loop(np.r_[_edges(sq), _edges(sq + 0.05)], 2e-3) is None
    # a bow tie: a cycle whose edges cross
    bow = np.array([[0, 0], [0.04, 0.04], [0.04, 0], [0, 0.04]])
    assert chain_loop(_edges(bow), 2e-3) is None
    assert chain_loop(edges[:2], 2e-3) is None  # fewer than three segments
    assert chain_loop(np.array([[[0, 0], [1e-4, 0]]] * 3), 2e-3) is None  # all one corner


def test_loop_inside_is_the_share_of_the_raster_in_the_hull():
    o, e1, e2 = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    # the hull: x <= 0.05. The 4 x 4 cm square from x = 0.03 has half its area inside
    share = loop_inside(SQUARE + [0.03, 0.0], o, e1, e2, lambda q: q[:, 0] <= 0.05, 1e-3)
    assert share == pytest.approx(0.5, abs=0.05)
    assert loop_inside(SQUARE, o, e1, e2, lambda q: q[:, 0] <= 1.0, 1e-3) == 1.0


def test_face_triangles_leave_out_what_has_no_area():
    # The table's face of random:212 as perception closed it: an outline whose snapped
    # corners coincided (two equal vertices in a row), which triangulated into a triangle
    # of zero area that the patch model refuses. A square (4 cm, on z = 0, seen from
    # below: normal -z) with its third corner repeated and a collinear midpoint: its
    # triangles cover the square's 16 cm2, each of non-zero area, each counterclockwise
    # seen from outside (the winding's normal is the face's).
    sq = np.c_[SQUARE, np.zeros(4)][::-1]  # clockwise seen from above: -z outward
    poly = np.array([sq[0], [0.02, 0.04, 0.0], sq[1], sq[2], sq[2], sq[3]])
    face = Face(np.array([0.0, 0.0, -1.0, 0.0]), poly, [], 0.0, seen=False)
    tris = face_triangles(face)
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    assert np.all(np.linalg.norm(cross, axis=1) > 1e-12)
    assert np.all(cross @ [0.0, 0.0, -1.0] > 0)
    assert 0.5 * np.linalg.norm(cross, axis=1).sum() == pytest.approx(0.04 ** 2)
