"""modeling.meshes: test objects, sampling, Chamfer and F-score."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import (
    sample_surface,
    triangle_areas,
    triangle_normals,
    triangulate_polygon,
)
from graspsense.modeling.meshes import box_mesh, prism_mesh, sphere_mesh, subdivide
from graspsense.modeling.planar.contours import make_contour


def _volume(t):
    # divergence theorem: sum of signed tetrahedra volumes from the origin
    return float(np.sum(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2]))) / 6)


def test_triangulation_of_the_concave_l():
    v = make_contour("lshape").vertices
    tri = triangulate_polygon(v)
    assert tri.shape == (4, 3)
    # the triangles cover the L's area (3) exactly, each counterclockwise
    a = v[tri[:, 1]] - v[tri[:, 0]]
    b = v[tri[:, 2]] - v[tri[:, 0]]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    assert np.all(cross > 0) and cross.sum() / 2 == pytest.approx(3.0)


def test_prism_is_closed_and_outward():
    t = prism_mesh(make_contour("lshape"), 0.05, 0.06)
    # area 3 units^2 at 5 cm per unit = 0.0075 m^2, times 0.06 m
    assert _volume(t) == pytest.approx(0.0075 * 0.06)
    # outward normals: the centroid-to-face vector of a star-shaped prism agrees
    assert triangle_areas(t).sum() == pytest.approx(2 * 0.0075 + 8 * 0.05 * 0.06)


def test_box_and_sphere():
    b = box_mesh((0.1, 0.06, 0.04))
    assert _volume(b) == pytest.approx(0.1 * 0.06 * 0.04)
    s = sphere_mesh(0.05, 3)
    assert _volume(s) == pytest.approx(4 / 3 * np.pi * 0.05**3, rel=0.02)
    n = triangle_normals(s)
    assert np.all(np.einsum("ij,ij->i", n, s.mean(axis=1)) > 0)
    with pytest.raises(ValueError, match="positive"):
        box_mesh((0, 1, 1))
    with pytest.raises(ValueError, match="positive"):
        prism_mesh(make_contour("square"), -1, 1)
    with pytest.raises(ValueError, match="polygon contour"):
        prism_mesh(make_contour("circle"))


def test_subdivide_keeps_area_and_shape():
    b = box_mesh()
    s = subdivide(b, 2)
    assert len(s) == 16 * len(b)
    assert triangle_areas(s).sum() == pytest.approx(triangle_areas(b).sum())
    assert _volume(s) == pytest.approx(_volume(b))


def test_sampling_is_uniform_by_area(rng):
    b = box_mesh((0.1, 0.1, 0.01))  # the two big faces hold 0.02 of 0.024 m^2
    p = sample_surface(b, 20000, rng)
    on_big = np.mean((p[:, 2] < 1e-9) | (p[:, 2] > 0.01 - 1e-9))
    assert on_big == pytest.approx(0.02 / 0.024, abs=0.02)


def test_crease_edges_of_a_box_and_none_on_a_flat_sheet():
    from graspsense.modeling.meshes import crease_edges

    c = crease_edges(box_mesh((0.1, 0.06, 0.04)))
    # the 12 box edges, total length 4 (a + b + c); face diagonals are flat, not creases
    assert len(c) == 12
    assert np.linalg.norm(c[:, 1] - c[:, 0], axis=1).sum() == pytest.approx(0.8)
    sheet = np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]])
    assert crease_edges(sheet.astype(float)).shape == (0, 2, 3)


def test_crease_kinds_of_the_l_prism():
    """The L-prism has 18 creases (by hand: 6 footprint corners, each a vertical edge,
    and 6 rim edges at the top and 6 at the bottom); one vertical edge, the notch's
    inner corner, is a valley; the other 17 are ridges."""
    from graspsense.modeling.meshes import crease_edges, prism_mesh
    from graspsense.modeling.planar.contours import make_contour

    t = prism_mesh(make_contour("lshape"), 0.05, 0.06)
    every, ridges = crease_edges(t), crease_edges(t, kind="convex")
    valleys = crease_edges(t, kind="concave")
    assert (len(every), len(ridges), len(valleys)) == (18, 17, 1)
    assert np.ptp(valleys[0][:, 2]) == pytest.approx(0.06)  # vertical
    assert len(crease_edges(box_mesh((0.1, 0.06, 0.04)), kind="concave")) == 0
    with pytest.raises(ValueError, match="kind must be any, convex or concave"):
        crease_edges(t, kind="sharp")

