"""modeling.planar.contours: shapes, arc-length coordinate, normals, validation, ray casting."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import mutated_json, survives

from graspsense.modeling.base.geometry import polygon_signed_area
from graspsense.modeling.planar.contours import (
    EllipseContour,
    PolygonContour,
    check_polygon,
    load_polygon_file,
    make_contour,
)


def test_square_reference_point_normals_and_corners(square):
    # docs/design.md: side 2, centred, u = 0 at (1, 0), counterclockwise, L = 8.
    assert square.length == 8.0
    g = square.evaluate([0.0, 2.0, 4.0, 6.0])
    np.testing.assert_allclose(g.points, [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    # inward normals point at the centre from each edge midpoint
    np.testing.assert_allclose(g.normals, -g.points, atol=1e-15)
    np.testing.assert_allclose(g.tangents, [[0, 1], [-1, 0], [0, -1], [1, 0]], atol=1e-15)
    np.testing.assert_allclose(square.corners_u, [1, 3, 5, 7])


def test_corner_sample_belongs_to_the_edge_that_begins_there(square):
    # u = 1 is the corner (1, 1); the +y edge (inward normal (0, -1)) begins there.
    g = square.evaluate([1.0, 1.0 - 1e-6])
    np.testing.assert_allclose(g.points[0], [1, 1])
    np.testing.assert_allclose(g.normals[0], [0, -1])
    np.testing.assert_allclose(g.normals[1], [-1, 0])


@pytest.mark.parametrize("n", [3, 5, 6, 8])
def test_ngon_length_vertex_and_centroid(n):
    c = make_contour(f"ngon:{n}")
    # side of a regular n-gon of circumradius 1 is 2 sin(pi / n)
    assert c.length == pytest.approx(2 * n * np.sin(np.pi / n))
    np.testing.assert_allclose(c.evaluate([0.0]).points[0], [1, 0], atol=1e-15)
    np.testing.assert_allclose(c.centroid, [0, 0], atol=1e-15)
    np.testing.assert_allclose(c.corners_u, np.arange(n) * c.length / n, atol=1e-12)


def test_lshape_and_triangle_dimensions():
    l_shape = make_contour("lshape")
    # perimeter 2+1+1+1+1+2 = 8, area 4 - 1 = 3, centroid by composite areas:
    # (2*1*(1, 0.5) + 1*1*(0.5, 1.5)) / 3 = (2.5/3, 2.5/3)
    assert l_shape.length == pytest.approx(8.0)
    assert polygon_signed_area(l_shape.vertices) == pytest.approx(3.0)
    np.testing.assert_allclose(l_shape.centroid, [5 / 6, 5 / 6])
    tri = make_contour("triangle")
    assert tri.length == pytest.approx(4 + 2 * np.sqrt(2))
    np.testing.assert_allclose(tri.centroid, [-1 / 3, -1 / 3])


def test_circle_is_exact():
    c = make_contour("circle")
    u = np.linspace(0, 2 * np.pi, 9)
    g = c.evaluate(u)
    np.testing.assert_allclose(g.points, np.c_[np.cos(u), np.sin(u)], atol=1e-12)
    np.testing.assert_allclose(g.normals, -g.points, atol=1e-12)
    np.testing.assert_allclose(g.curvature, 1.0)


def test_ellipse_perimeter_matches_elliptic_integral():
    from scipy.special import ellipe

    c = make_contour("ellipse:2,1")
    # L = 4 a E(m), m = 1 - b^2 / a^2 (scipy's parameter convention)
    assert c.length == pytest.approx(4 * 2 * ellipe(0.75), rel=1e-7)
    np.testing.assert_allclose(c.evaluate([0.0]).points[0], [2, 0], atol=1e-12)
    # a quarter of the perimeter lands on the minor axis by symmetry
    np.testing.assert_allclose(c.evaluate([c.length / 4]).points[0], [0, 1], atol=1e-6)
    # curvature at the end of the major axis is a / b^2 = 2, of the minor b / a^2 = 0.25
    np.testing.assert_allclose(c.evaluate([0.0, c.length / 4]).curvature, [2, 0.25], rtol=1e-6)


@given(st.floats(0, 20, allow_nan=False))
def test_ellipse_is_unit_speed_in_u(u):
    c = EllipseContour(2.0, 1.0)
    h = 1e-5
    p = c.evaluate([u - h, u + h]).points
    assert np.linalg.norm(p[1] - p[0]) / (2 * h) == pytest.approx(1.0, abs=1e-7)


@given(st.floats(-50, 50, allow_nan=False))
def test_wrap_is_periodic(u):
    c = make_contour("lshape")
    a, b = c.evaluate([u]), c.evaluate([u + c.length])
    np.testing.assert_allclose(a.points, b.points, atol=1e-9)


def test_ray_hits_and_misses(square):
    assert square.ray_hit([5, 0.5], [-1, 0]) == pytest.approx(0.5)
    assert square.ray_hit([5, 5], [1, 0]) is None
    c = make_contour("circle")
    assert c.ray_hit([0, 0], [0, 1]) == pytest.approx(np.pi / 2, abs=1e-6)
    e = make_contour("ellipse:2,1")
    assert e.ray_hit([0, 3], [0, -1]) == pytest.approx(e.length / 4, abs=1e-5)


def test_clockwise_polygon_is_normalised_keeping_first_vertex(tmp_path):
    cw = [[0, 0], [0, 1], [1, 1], [1, 0]]
    p = tmp_path / "cw.json"
    p.write_text(json.dumps({"vertices": cw}))
    v = load_polygon_file(p)
    assert polygon_signed_area(v) > 0
    np.testing.assert_allclose(v[0], [0, 0])
    c = make_contour("polygon", p)
    assert c.length == pytest.approx(4.0)


@pytest.mark.parametrize(
    "verts, match",
    [
        ([[0, 0], [1, 0]], r"shape \(n, 2\)"),
        ([[0, 0], [1, 0], [np.nan, 1]], "finite"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "zero length"),
        ([[0, 0], [1, 0], [2, 0]], "zero area"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
    ],
)
def test_bad_polygons_are_rejected(verts, match):
    with pytest.raises(ValueError, match=match):
        check_polygon(verts)
    with pytest.raises(ValueError, match=match):
        PolygonContour(verts)


def test_polygon_file_errors(tmp_path):
    with pytest.raises(ValueError, match="cannot read vertices file"):
        load_polygon_file(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_polygon_file(bad)
    nokey = tmp_path / "nokey.json"
    nokey.write_text('{"points": []}')
    with pytest.raises(ValueError, match='"vertices" list'):
        load_polygon_file(nokey)
    bowtie = tmp_path / "bowtie.json"
    bowtie.write_text('{"vertices": [[0,0],[1,1],[1,0],[0,1]]}')
    with pytest.raises(ValueError, match="bowtie.json: self-intersecting"):
        load_polygon_file(bowtie)


@pytest.mark.parametrize(
    "shape, match",
    [
        ("blob", "unknown shape"),
        ("ngon:2", r"N in \[3, 1000\]"),
        ("ngon:inf", "must be finite numbers"),
        ("ngon:100000", r"N in \[3, 1000\]"),
        ("ngon:2.5", "whole number"),
        ("ngon:x", "not a number list"),
        ("ellipse:1", "needs 2 number"),
        ("ellipse:0,1", "positive"),
        ("polygon", "needs --vertices"),
    ],
)
def test_bad_shape_names(shape, match):
    with pytest.raises(ValueError, match=match):
        make_contour(shape)


def test_bad_surface_coordinates(square):
    with pytest.raises(ValueError, match="finite"):
        square.evaluate([np.inf])
    with pytest.raises(ValueError, match="1-D"):
        square.evaluate(np.zeros((2, 2)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}))
def test_mutated_vertices_files_give_a_polygon_or_one_valueerror(tmp_path_factory, raw):
    from graspsense.modeling.planar.contours import load_polygon_file

    survives(load_polygon_file, tmp_path_factory.mktemp("v") / "v.json", raw)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), min_size=3, max_size=9))
def test_vectorised_crossing_test_agrees_with_the_pairwise_one(pts):
    """_first_crossing (blocks of edge pairs at once) finds the same first crossing pair
    as the pairwise _segments_cross loop it replaced, on small integer polygons (many
    collinear and touching cases)."""
    from graspsense.modeling.planar.contours import _first_crossing, _segments_cross

    v = np.array(pts, dtype=float)
    n = len(v)
    want = None
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                want = (i, j)
                break
        if want:
            break
    assert _first_crossing(v, rows=2) == want


def test_a_3000_vertex_polygon_is_checked():
    """The fuzzing issue's case: the self-intersection test on a 3,000-vertex star (4.5
    million edge pairs) runs vectorised (the old pairwise loop took 43 s; measured here in
    about 0.3 s), and still finds a crossing in one."""
    a = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    r = 1 + 0.3 * np.sin(7 * a)
    v = np.c_[r * np.cos(a), r * np.sin(a)]
    assert len(check_polygon(v)) == 3000
    v[[1000, 2000]] = v[[2000, 1000]]  # two far vertices swapped: edges now cross
    with pytest.raises(ValueError, match="self-intersecting polygon: edges 999 and"):
        check_polygon(v)


@pytest.mark.parametrize("seed", range(12))
def test_random_polygons_are_seeded_simple_and_convex_on_even_seeds(seed):
    """4 to 9 vertices, the farthest 1 from the centroid; even seeds convex (every turn
    to the left, counterclockwise), the same polygon for the same seed."""
    from graspsense.modeling.planar.contours import make_contour, random_polygon

    c = random_polygon(seed)
    v = c.vertices
    assert 4 <= len(v) <= 9 and c.name == f"randpoly:{seed}"
    assert np.linalg.norm(v - c.centroid, axis=1).max() == pytest.approx(1.0)
    e = np.roll(v, -1, axis=0) - v
    turns = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if seed % 2 == 0:
        assert (turns > 0).all()
    np.testing.assert_array_equal(make_contour(f"randpoly:{seed}").vertices, v)


def test_random_polygons_include_non_convex_ones():
    from graspsense.modeling.planar.contours import random_polygon

    def reflex(c):
        e = np.roll(c.vertices, -1, axis=0) - c.vertices
        nxt = np.roll(e, -1, axis=0)
        return int(((e[:, 0] * nxt[:, 1] - e[:, 1] * nxt[:, 0]) < 0).sum())

    assert sum(reflex(random_polygon(s)) > 0 for s in range(1, 40, 2)) >= 10


def test_bad_random_polygon_spec():
    from graspsense.modeling.planar.contours import make_contour

    with pytest.raises(ValueError, match="randpoly:SEED needs a whole number"):
        make_contour("randpoly:x")
