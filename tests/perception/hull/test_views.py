"""perception.hull.views: the extent of a ray inside a hull by hand, and the next-best
views' gains on a box whose top is uncertain.

The hull is a 4 cm voxel cube (2 mm voxels, centres from -19 to 19 mm across and 1 to
39 mm up: it fills [-20, 20] x [-20, 20] x [0, 40] mm), so every extent is a chord of
that box, to within a voxel.
"""

import numpy as np
import pytest

from graspsense.perception.hull.silhouettes import VoxelHull
from graspsense.perception.hull.views import ViewChoice, next_best_views, ray_extents

VOX = 0.002


def _cube():
    """Voxel centres at -19 mm + 2 mm k across and 1 mm + 2 mm k up, all occupied, in a
    grid one voxel wider on every side."""
    occ = np.zeros((22, 22, 22), bool)
    occ[1:21, 1:21, 1:21] = True
    return VoxelHull(np.array([-0.021, -0.021, -0.001]), VOX, occ)


def test_ray_extents_are_chords_of_the_box():
    hull = _cube()
    centre = np.array([[0.0, 0.0, 0.02]])
    eyes = np.array([[0.5, 0.0, 0.02], [0.5, 0.5, 0.02], [0.0, 0.0, 0.5]])
    e = ray_extents(hull, centre, eyes)
    assert e.shape == (3, 1)
    # along x: the box's half width, 20 mm; along the diagonal 20 sqrt(2) = 28.3 mm; from
    # above, 20 mm down to the floor (and 20 up to the top): within a voxel each
    np.testing.assert_allclose(e[:, 0], [0.02, 0.02 * np.sqrt(2), 0.02], atol=VOX)
    # a point 1 mm above the top: a ray grazing it stays out (0); from above it runs 41 mm
    # down through the box (the steps are whole voxels: 40 mm)
    above = np.array([[0.0, 0.0, 0.041]])
    e = ray_extents(hull, above, np.array([[0.5, 0.0, 0.041], [0.0, 0.0, 0.5]]))
    np.testing.assert_allclose(e[:, 0], [0.0, 0.04], atol=VOX)
    # the search stops at reach
    assert ray_extents(hull, centre, eyes[:1], reach=0.01)[0, 0] == pytest.approx(0.01)


def _top(z=0.041, x0=-0.01):
    """Two 1 cm^2 right triangles 1 mm above the cube's top, side by side."""
    a = np.array([[x0, -0.01, z], [x0 + 0.01, -0.01, z], [x0, 0.0, z]])
    return np.stack([a, a + [0.01, 0.01, 0.0]])


def test_the_view_that_grazes_the_uncertain_top_is_chosen_first():
    hull = _cube()
    tris = _top()
    bound = np.array([0.01, 0.01])  # a roof the first views left: 10 mm
    eyes = np.array([[0.0, 0.0, 0.5],  # from above: the ray runs 40 mm inside, no gain
                     [0.5, 0.0, 0.041],  # level with the top: it grazes, extent 0
                     [0.0, 0.5, 0.041]])
    ch = next_best_views(hull, tris, bound, eyes, 2)
    assert isinstance(ch, ViewChoice)
    # each grazing view would bound both triangles at a voxel: the gain is their area
    # (2 x 0.5 cm^2) x (10 mm - 2 mm) = 8e-7 m^3; the second grazing view adds nothing
    # (the optimistic update already took the bound to a voxel), nor does the view from
    # above, so the tie goes to the lower index
    assert ch.chosen.tolist() == [1, 0]
    np.testing.assert_allclose(ch.gains, [8e-7, 0.0], atol=1e-12)
    assert ch.volume_before_m3 == pytest.approx(1e-6)
    assert ch.volume_after_m3 == pytest.approx(2e-7)
    assert ch.to_json()["chosen"] == [1, 0]
    # a bound already under a voxel leaves nothing to gain anywhere
    low = next_best_views(hull, tris, np.array([1e-3, 1e-3]), eyes, 1)
    assert low.gains.tolist() == [0.0] and low.volume_after_m3 == low.volume_before_m3


@pytest.mark.parametrize("kw, match", [
    ({"triangles": np.zeros((2, 3))}, r"triangles: expected an array of shape \(n, 3, 3\)"),
    ({"bound": np.zeros(3)}, r"bound: expected an array of shape \(2,\)"),
    ({"bound": np.array([0.01, -1e-3])}, "bound: expected prism heights >= 0 m"),
    ({"eyes": np.zeros((2, 2))}, r"eyes: expected an array of shape \(n, 3\)"),
    ({"k": 0}, "k must be a whole number from 1 to the 3 candidates, got 0"),
    ({"k": 4}, "k must be a whole number from 1 to the 3 candidates, got 4"),
    ({"k": 1.5}, "k must be a whole number from 1 to the 3 candidates, got 1.5"),
])
def test_next_best_views_refuses_bad_input(kw, match):
    args = {"triangles": _top(), "bound": np.array([0.01, 0.01]),
            "eyes": np.array([[0.0, 0.0, 0.5], [0.5, 0.0, 0.041], [0.0, 0.5, 0.041]]),
            "k": 1} | kw
    with pytest.raises(ValueError, match=match):
        next_best_views(_cube(), args["triangles"], args["bound"], args["eyes"], args["k"])
