"""modeling.base.geometry: triangles, sampling, distances, frames and ear clipping.

Reference values by hand: a right triangle with legs 1 has area 1/2 and normal +z; a
point 2 above its interior is 2 from it, a point beside a corner is as far as that
corner; an L with arms 2 x 1 and 1 x 1 has area 3.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.base.geometry import (
    closest_point_on_triangles,
    point_triangle_distance,
    points_triangle_distances,
    polygon_signed_area,
    sample_surface,
    split_long_edges,
    tangent_basis,
    triangle_areas,
    triangle_normals,
    triangulate_polygon,
)

TRI = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
L_POLY = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)


def test_normals_and_areas_by_hand():
    assert triangle_normals(TRI).tolist() == [[0.0, 0.0, 1.0]]
    assert triangle_areas(TRI).tolist() == [0.5]


def test_point_triangle_distance_by_hand():
    assert point_triangle_distance(np.array([0.25, 0.25, 2.0]), TRI)[0] == pytest.approx(2.0)
    assert point_triangle_distance(np.array([-1.0, 0, 0]), TRI)[0] == pytest.approx(1.0)
    # beside the hypotenuse: the foot on the edge x + y = 1 at (0.5, 0.5)
    d = point_triangle_distance(np.array([1.0, 1.0, 0.0]), TRI)[0]
    assert d == pytest.approx(np.sqrt(0.5))


def test_points_triangle_distances_by_hand_and_as_one_point_each():
    # the three places above at once, against a second triangle 3 above: (k=3, n=2), the
    # first column 2, 1 and sqrt(1/2) as by hand, the second the hypotenuse of that and 3
    two = np.concatenate([TRI, TRI + [0, 0, 3.0]])
    pts = np.array([[0.25, 0.25, 2.0], [-1.0, 0, 0], [1.0, 1.0, 0.0]])
    d = points_triangle_distances(pts, two)
    assert d.shape == (3, 2)
    np.testing.assert_allclose(d[:, 0], [2.0, 1.0, np.sqrt(0.5)])
    np.testing.assert_allclose(d[:, 1], [1.0, np.sqrt(10.0), np.sqrt(9.5)])
    rng = np.random.default_rng(3)
    tris, many = rng.normal(size=(20, 3, 3)), rng.normal(size=(7, 3))
    np.testing.assert_allclose(points_triangle_distances(many, tris),
                               [point_triangle_distance(p, tris) for p in many])


def test_closest_point_on_triangles_by_hand():
    # the same three places as above: over the interior (its foot), beside a corner (the
    # corner), beside the hypotenuse (its foot (0.5, 0.5)); with a second triangle 3
    # above, the point 2 above the first still picks the first (index 0)
    two = np.concatenate([TRI, TRI + [0, 0, 3.0]])
    q, k = closest_point_on_triangles(np.array([0.25, 0.25, 1.0]), two)
    np.testing.assert_allclose(q, [0.25, 0.25, 0.0])
    assert k == 0
    q, k = closest_point_on_triangles(np.array([0.25, 0.25, 2.5]), two)
    np.testing.assert_allclose(q, [0.25, 0.25, 3.0])
    assert k == 1
    np.testing.assert_allclose(closest_point_on_triangles(np.array([-1.0, -1, 0]), TRI)[0],
                               [0, 0, 0])
    np.testing.assert_allclose(closest_point_on_triangles(np.array([1.0, 1, 0]), TRI)[0],
                               [0.5, 0.5, 0])
    with pytest.raises(ValueError, match="at least one triangle"):
        closest_point_on_triangles(np.zeros(3), np.zeros((0, 3, 3)))
    # a triangle of no area (three points on the x axis) has only its edges: (0.5, 1, 0)
    # is 1 from it, at (0.5, 0, 0) (its zero normal once made every point 0 from it)
    flat = np.array([[[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]])
    assert point_triangle_distance(np.array([0.5, 1.0, 0.0]), flat)[0] == pytest.approx(1.0)
    np.testing.assert_allclose(closest_point_on_triangles(np.array([0.5, 1.0, 0]), flat)[0],
                               [0.5, 0, 0])


@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_closest_point_is_as_far_as_the_distance(xyz):
    p = np.array(xyz)
    q, _ = closest_point_on_triangles(p, TRI)
    assert np.linalg.norm(p - q) == pytest.approx(point_triangle_distance(p, TRI)[0],
                                                  abs=1e-12)


def test_sampling_is_seeded_uniform_and_on_the_surface(rng):
    big = np.array([[[0.0, 0, 0], [3, 0, 0], [0, 1, 0]], [[0.0, 0, 1], [1, 0, 1], [0, 1, 1]]])
    p, k = sample_surface(big, 20000, rng, return_index=True)
    assert p.shape == (20000, 3) and k.shape == (20000,)
    # three quarters of the area (1.5 of 2) is the first triangle
    assert np.mean(k == 0) == pytest.approx(0.75, abs=0.02)
    assert np.allclose(p[:, 2], np.where(k == 0, 0.0, 1.0), atol=1e-12)
    again = sample_surface(big, 20000, np.random.default_rng(12345))
    assert np.array_equal(p, again)
    with pytest.raises(ValueError, match="zero area"):
        sample_surface(np.zeros((1, 3, 3)), 5, rng)


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-3))
def test_tangent_basis_is_right_handed(v):
    n = np.asarray(v) / np.linalg.norm(v)
    t1, t2 = tangent_basis(n)
    frame = np.stack([t1, t2, n])
    assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)


@pytest.mark.parametrize("flip", [False, True])
def test_ear_clipping_of_a_concave_outline_either_way_round(flip):
    poly = L_POLY[::-1] if flip else L_POLY
    t = triangulate_polygon(poly)
    assert t.shape == (4, 3)
    areas = [polygon_signed_area(poly[k]) for k in t]
    assert all(a > 0 for a in areas)  # counterclockwise, whichever way it came
    assert sum(areas) == pytest.approx(3.0)
    assert polygon_signed_area(L_POLY) == pytest.approx(3.0)


def test_ear_clipping_refuses_or_returns_what_it_found():
    with pytest.raises(ValueError, match="at least 3 corners"):
        triangulate_polygon(L_POLY[:2])
    assert triangulate_polygon(L_POLY[:2], strict=False).shape == (0, 3)
    flat = np.array([[0, 0], [1, 0], [2, 0], [3, 0]], dtype=float)  # no corner is an ear
    with pytest.raises(ValueError, match="could not be triangulated"):
        triangulate_polygon(flat)
    assert triangulate_polygon(flat, strict=False).shape == (0, 3)


def test_edge_pairs_of_two_cubes_sharing_a_face():
    """Two unit cubes side by side, centred on x = 0 and x = 1, each of 12 triangles
    and 18 edges (12 sides, 6 face diagonals). By hand: the 4 sides of the square they
    share each border four triangles (three neighbouring pairs each, not manifold), so
    of the 2 x 18 - 4 = 32 distinct edges 28 border exactly two."""
    from graspsense.modeling.base.geometry import edge_pairs
    from graspsense.modeling.meshes import box_mesh

    t = np.concatenate([box_mesh((1.0, 1.0, 1.0)), box_mesh((1.0, 1.0, 1.0)) + [1, 0, 0]])
    v, edges, a, b, manifold = edge_pairs(t)
    assert int(manifold.sum()) == 28 and len(edges) == 28 + 4 * 3
    assert (a < b).all() and edges.shape == (40, 2)
    shared = np.unique(edges[~manifold], axis=0)
    assert len(shared) == 4 and np.allclose(v[shared][..., 0], 0.5)  # on the plane x = 0.5


@given(st.floats(0.05, 2.0), st.integers(0, 2 ** 31 - 1))
def test_split_long_edges_covers_the_same_surface_with_short_edges(max_edge, seed):
    # pieces tile their parents: the area of each parent is kept, every edge is at most
    # max_edge, and every piece lies in its parent's plane, facing the same way
    T = np.random.default_rng(seed).normal(size=(3, 3, 3))
    P, parent = split_long_edges(T, max_edge)
    assert np.all(np.linalg.norm(P - np.roll(P, -1, axis=1), axis=2) <= max_edge + 1e-12)
    assert np.allclose(np.bincount(parent, triangle_areas(P), 3), triangle_areas(T))
    assert np.allclose(triangle_normals(P), triangle_normals(T)[parent])


def test_split_long_edges_by_hand_and_validation():
    # the unit right triangle has edges 1, sqrt 2, 1: one round at 0.8 gives four pieces
    # of edges 0.5, 0.71, 0.5, all of parent 0
    P, parent = split_long_edges(TRI, 0.8)
    assert len(P) == 4 and parent.tolist() == [0, 0, 0, 0]
    assert np.allclose(triangle_areas(P), 0.125)
    with pytest.raises(ValueError, match="max_edge must be positive"):
        split_long_edges(TRI, 0.0)


def test_surface_quadrature_integrates_each_triangle_on_its_own():
    from graspsense.modeling.base.geometry import surface_quadrature

    # a 2 x 1 cm right triangle (area 1 cm^2) and a 1 cm^2 square as two triangles: at
    # 1e6 points per m^2 each triangle gets ceil(area x 1e6) points: 100, 50 and 50
    tri = np.array([[[0.0, 0, 0], [0.02, 0, 0], [0, 0.01, 0]]])
    sq = np.array([[[0.1, 0, 0], [0.11, 0, 0], [0.11, 0.01, 0]],
                   [[0.1, 0, 0], [0.11, 0.01, 0], [0.1, 0.01, 0]]])
    pts, w = surface_quadrature(np.r_[tri, sq], 1e6)
    assert pts.shape == (200, 3) and w.shape == (200,)
    assert w.sum() == pytest.approx(2e-4) and np.allclose(w, 1e-6)
    # every point on its triangle (barycentric coordinates in [0, 1])
    x, y = pts[:100, 0], pts[:100, 1]
    assert np.all((x >= 0) & (y >= 0) & (x / 0.02 + y / 0.01 <= 1 + 1e-12))
    # the centroid integral: the weighted mean of x over the right triangle is 2/3 cm (a
    # third of the way along its 2 cm leg), to the sequence's evenness: 5% at 100 points,
    # 0.5% at 1,000
    assert w[:100] @ x / w[:100].sum() == pytest.approx(0.02 / 3, rel=0.06)
    fine, wf = surface_quadrature(tri, 1e7)
    assert len(fine) == 1000 and wf @ fine[:, 0] / wf.sum() == pytest.approx(0.02 / 3,
                                                                             rel=0.006)
    # a triangle's points do not depend on the others: drop the square, keep its points
    alone, _ = surface_quadrature(tri, 1e6)
    np.testing.assert_array_equal(alone, pts[:100])
    # a sliver gets one point with its whole area
    sliver = np.array([[[0.0, 0, 0], [1e-4, 0, 0], [0, 1e-4, 0]]])
    p1, w1 = surface_quadrature(sliver, 1e6)
    assert len(p1) == 1 and w1[0] == pytest.approx(5e-9)
    with pytest.raises(ValueError, match="density must be a positive number of points"):
        surface_quadrature(tri, 0.0)


def test_nearest_segment_by_hand():
    from graspsense.modeling.base.geometry import nearest_segment_distance, segment_columns

    segs = np.array([[[-1, 0, 0], [1, 0, 0]], [[0, 0, 5], [0, 0, 5]]], float)  # a point too
    p = np.array([[0, 0, 1.0],   # above the middle of the first: 1
                  [3, 0, 0],     # beyond its end (1, 0, 0): 2
                  [0, 1, 4.0],   # nearest the degenerate one at (0, 0, 5): sqrt(2)
                  [0.5, 0, 0]])  # on it: 0
    np.testing.assert_allclose(nearest_segment_distance(p, segment_columns(segs)),
                               [1, 2, np.sqrt(2), 0], atol=1e-15)
    assert np.isinf(nearest_segment_distance(p, segment_columns(np.zeros((0, 2, 3))))).all()
