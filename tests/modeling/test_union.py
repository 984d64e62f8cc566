"""modeling.union: the convex shells of a soup, and the outer surface of their union, on
boxes whose union's area and volume are known by hand."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import triangle_areas
from graspsense.modeling.meshes import box_mesh, prism_mesh
from graspsense.modeling.planar.contours import make_contour
from graspsense.modeling.union import convex_parts, union_surface


def _volume(t):
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6)


CUBE = box_mesh((0.02, 0.02, 0.02))  # x, y in +-1 cm, z in 0..2 cm


def test_overlapping_cubes():
    """Two 2 cm cubes, the second 1 cm along x: a 3 x 2 x 2 cm box, area
    2 (3 x 2) + 2 (3 x 2) + 2 (2 x 2) = 32 cm^2, volume 12 cm^3. The faces flush with
    each other (top, bottom, front, back) are kept once. (Cuts sit within the union's
    tolerance, 1e-4 of its size, of the planes: hence 5e-4 relative.)"""
    parts, convex = convex_parts(np.r_[CUBE, CUBE + [0.01, 0, 0]])
    assert len(parts) == 2 and convex
    u = union_surface(parts)
    assert triangle_areas(u).sum() == pytest.approx(32e-4, rel=5e-4)
    assert _volume(u) == pytest.approx(12e-6, rel=5e-4)


def test_touching_boxes_lose_the_wall_between_them():
    """The cube and a 2 x 3 x 3 cm box against its +x face (x 1..3 cm, y +-1.5 cm,
    z -0.5..2.5 cm), no corner shared: the cube's 4 cm^2 face and the same patch of the
    box's are inside. Area 24 - 4 + 42 - 4 = 58 cm^2, volume 8 + 18 = 26 cm^3."""
    other = box_mesh((0.02, 0.03, 0.03)) + [0.02, 0, -0.005]
    parts, convex = convex_parts(np.r_[CUBE, other])
    assert len(parts) == 2 and convex
    u = union_surface(parts)
    assert triangle_areas(u).sum() == pytest.approx(58e-4, rel=5e-4)
    assert _volume(u) == pytest.approx(26e-6, rel=5e-4)


def test_one_shell_or_apart_is_unchanged():
    parts, convex = convex_parts(CUBE)
    assert len(parts) == 1 and convex
    apart = np.r_[CUBE, CUBE + [0.05, 0, 0]]
    parts, convex = convex_parts(apart)
    u = union_surface(parts)
    assert len(parts) == 2 and triangle_areas(u).sum() == pytest.approx(48e-4)


@pytest.mark.parametrize("offset", [(0.02, 0.02, 0.02), (0.02, 0.02, 0.0)],
                         ids=["a corner", "an edge"])
def test_shells_that_meet_at_a_corner_or_an_edge_are_two_convex_parts(offset):
    """Two 2 cm cubes that meet at one corner, or along one 2 cm edge, share corners but
    no face: two convex shells (joined by their shared corners they made one shell that
    is not convex), and their union is both cubes whole: 48 cm^2, 16 cm^3."""
    parts, convex = convex_parts(np.r_[CUBE, CUBE + offset])
    assert len(parts) == 2 and convex
    assert [len(p) for p in parts] == [len(CUBE), len(CUBE)]
    u = union_surface(parts)
    assert triangle_areas(u).sum() == pytest.approx(48e-4, rel=5e-4)
    assert _volume(u) == pytest.approx(16e-6, rel=5e-4)


def test_a_concave_or_open_shell_is_not_convex():
    lshape = prism_mesh(make_contour("lshape"), 0.05, 0.06)
    assert convex_parts(lshape)[1] is False
    assert convex_parts(CUBE[:-1])[1] is False  # a face missing: open
