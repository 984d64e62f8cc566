"""modeling.spatial.touch: the three touch rules, the miss (carve), and the visual-cone check, on
hand-built cases."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import point_triangle_distance
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.modeling.spatial.touch import (
    PROBE_RADIUS,
    VisualCones,
    integrate_miss,
    integrate_touch,
)

TRI = np.array([[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]], dtype=float)  # normal +z


def test_agreeing_touch_repositions_the_patch():
    m = PatchModel(TRI, 3e-3)
    up = integrate_touch(m, [0.02, 0.02, 0.002], [0, 0, 1], noise=5e-4, rules="literal")
    assert up.kind == "reposition" and up.modified == [0] and not up.added
    np.testing.assert_allclose(m.triangles[0, :, 2], 0.002)  # plane through the touch
    np.testing.assert_allclose(m.triangles[0, :, :2], TRI[0, :, :2])
    assert m.uncertainty[0] == 5e-4 and m.ids.tolist() == [0]


def test_disagreeing_touch_subdivides_at_the_point():
    m = PatchModel(TRI, 3e-3)
    p = np.array([0.03, 0.03, 0.001])
    up = integrate_touch(m, p, [1.0, 0, 0.2])  # ~79 degrees away: a crease runs here
    assert up.kind == "subdivide" and up.removed == [0] and up.added == [1, 2, 3]
    assert len(m) == 3
    # every piece has the touched point as a corner and the area is conserved (in plan)
    assert all(np.any(np.all(np.isclose(t, p), axis=1)) for t in m.triangles)
    assert m.areas.sum() == pytest.approx(0.005, rel=1e-3)


def test_touch_outside_every_prism_starts_a_small_triangle():
    m = PatchModel(TRI, 3e-3)
    p = np.array([0.02, 0.02, 0.05])
    n = np.array([0.0, 1.0, 1.0]) / np.sqrt(2)
    up = integrate_touch(m, p, n, new_size=4e-3, new_tilt_deg=10, noise=5e-4)
    assert up.kind == "new" and up.added == [1]
    row = m.index_of(1)
    np.testing.assert_allclose(m.normals[row], n, atol=1e-12)  # perpendicular to the normal
    np.testing.assert_allclose(m.centroids[row], p, atol=1e-12)
    assert m.provenance[row] == 1 and m.tilt[row] == pytest.approx(np.radians(10))
    # circumradius 4 mm: an equilateral triangle of side 4 sqrt(3) mm
    assert m.areas[row] == pytest.approx(np.sqrt(3) / 4 * (4e-3 * np.sqrt(3)) ** 2)


def test_empty_model_and_bad_input():
    m = PatchModel(np.zeros((0, 3, 3)), np.zeros(0))
    assert integrate_touch(m, [0, 0, 0], [0, 0, 1]).kind == "new"
    with pytest.raises(ValueError, match="non-zero"):
        integrate_touch(m, [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        integrate_touch(m, [np.nan, 0, 0], [0, 0, 1])


def _cones():
    # one camera 1 m above the origin looking down (OpenCV: z forward = world -z)
    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    X = np.eye(4)
    X[:3, :3] = np.diag([1.0, -1.0, -1.0])
    X[:3, 3] = [0, 0, 1.0]
    # silhouette of a 10 cm square at the origin: +-0.05 m at 1 m -> +-25 px
    sil = np.array([[295, 215], [345, 215], [345, 265], [295, 265]], float)
    return VisualCones(K, X[None], [sil])


def test_visual_cones():
    c = _cones()
    inside = c.contains(np.array([[0, 0, 0], [0.04, -0.04, 0.0], [0.2, 0, 0], [0, 0, 2.0]]))
    assert inside.tolist() == [True, True, False, False]  # the last is behind the camera


def test_touch_outside_the_cones_is_flagged_and_kept():
    m = PatchModel(TRI, 3e-3)
    up = integrate_touch(m, [0.2, 0.2, 0.0], [0, 0, 1], cones=_cones())
    assert up.consistent is False and up.kind == "new" and len(m) == 2
    up = integrate_touch(m, [0.02, 0.02, 0.0], [0, 0, 1], cones=_cones())
    assert up.consistent is True


def test_cone_validation():
    with pytest.raises(ValueError, match=r"K must be \(3, 3\)"):
        VisualCones(np.eye(2), np.eye(4)[None], [np.zeros((3, 2))])
    with pytest.raises(ValueError, match="1 silhouettes for 2 views"):
        VisualCones(np.eye(3), np.stack([np.eye(4)] * 2), [np.zeros((3, 2))])


def test_a_miss_carves_the_probes_tube_out_of_the_patches_its_path_crosses():
    # two stacked triangles (legs 10 cm, at z = 0 and z = 0.01) and one beside them: a
    # probe (a 3 mm sphere) from above at x = y = 2 cm that met nothing within 0.5 m
    # crossed both stacked ones. Each is replaced by its pieces outside the tube; the one
    # beside is untouched.
    beside = TRI + [0.3, 0.0, 0.0]
    m = PatchModel(np.concatenate([TRI, TRI + [0, 0, 0.01]]), 5e-3)
    m.add(beside, 1e-3)
    up = integrate_miss(m, [0.02, 0.02, 0.2], [0, 0, -1], 0.5)
    assert up.kind == "carve" and up.removed == [0, 1] and up.carved == [0, 1]
    assert 2 in m.ids and set(up.added) == set(m.ids) - {2}
    pieces = m.triangles[np.isin(m.ids, up.added)]
    assert set(np.round(pieces[:, :, 2], 9).ravel()) == {0.0, 0.01}
    assert np.all(m.uncertainty[np.isin(m.ids, up.added)] == 5e-3)
    # no piece left within the tube; the axis's own point is no longer covered, points
    # a centimetre and more from it still are
    c = pieces.mean(axis=1)
    assert np.all(np.linalg.norm(c[:, :2] - 0.02, axis=1) > PROBE_RADIUS)
    flat = pieces[pieces[:, 0, 2] == 0.0]
    assert point_triangle_distance(np.array([0.02, 0.02, 0.0]), flat).min() > 1e-4
    for far in ([0.03, 0.02, 0.0], [0.08, 0.01, 0.0], [0.01, 0.06, 0.0]):
        assert point_triangle_distance(np.array(far), flat).min() < 1e-12
    # the hole: pieces are at most 3 mm long, removed when their centroid is within 3 mm,
    # so it holds the disc of 1 mm and lies within the disc of 3 + 2 = 5 mm around the
    # axis (a piece's corners are within 2/3 of its 3 mm edges of its centroid)
    area = 0.5 * 0.1 * 0.1
    kept = 0.5 * np.linalg.norm(np.cross(flat[:, 1] - flat[:, 0], flat[:, 2] - flat[:, 0]),
                                axis=1).sum()
    assert area - np.pi * 0.005 ** 2 <= kept <= area - np.pi * 0.001 ** 2
    # the seed's rule (radius None) removes both crossed patches whole
    m = PatchModel(np.concatenate([TRI, TRI + [0, 0, 0.01]]), 5e-3)
    m.add(beside, 1e-3)
    up = integrate_miss(m, [0.02, 0.02, 0.2], [0, 0, -1], 0.5, radius=None)
    assert up.removed == [0, 1] and not up.added and m.ids.tolist() == [2]
    # a shorter travel (0.195 m: it ends above z = 0.005) only carves what it crossed
    m = PatchModel(np.concatenate([TRI, TRI + [0, 0, 0.01]]), 5e-3)
    assert integrate_miss(m, [0.02, 0.02, 0.2], [0, 0, -1], 0.195).removed == [1]
    assert integrate_miss(PatchModel(np.zeros((0, 3, 3)), 0.0), [0, 0, 1], [0, 0, -1],
                          1.0).removed == []


def test_a_miss_that_would_carve_everything_may_be_told_to_keep_the_model():
    # a 2 mm triangle centred on the probe's axis lies wholly inside its 3 mm tube
    tiny = np.array([[[0.019, 0.019, 0.0], [0.021, 0.019, 0.0], [0.02, 0.021, 0.0]]])
    m = PatchModel(tiny, 1e-3)
    up = integrate_miss(m, [0.02, 0.02, 0.2], [0, 0, -1], 0.5, keep_some=True)
    assert up.removed == [] and len(m) == 1
    up = integrate_miss(m, [0.02, 0.02, 0.2], [0, 0, -1], 0.5)
    assert up.removed == [0] and up.added == [] and len(m) == 0


def test_miss_validation():
    m = PatchModel(TRI, 5e-3)
    with pytest.raises(ValueError, match="origin must be finite"):
        integrate_miss(m, [np.nan, 0, 0], [0, 0, -1], 0.5)
    with pytest.raises(ValueError, match="finite non-zero vector"):
        integrate_miss(m, [0, 0, 1], [0, 0, 0], 0.5)
    with pytest.raises(ValueError, match="reach must be positive"):
        integrate_miss(m, [0, 0, 1], [0, 0, -1], 0.0)
    with pytest.raises(ValueError, match="probe radius must be positive or None"):
        integrate_miss(m, [0.02, 0.02, 1], [0, 0, -1], 2.0, radius=0.0)


def test_the_way_to_a_touched_point_carves_what_lies_well_before_it():
    # a phantom 2 cm above TRI (prism 5 mm) and TRI itself (prism 3 mm): a probe from
    # z = 0.1 that touched TRI at z = 0 passed through the phantom 20 mm before the point
    # (> 5 mm + 1 mm): gone; TRI, crossed at the point itself, stays for the touch rules
    m = PatchModel(np.concatenate([TRI, TRI + [0, 0, 0.02]]), np.array([3e-3, 5e-3]))
    up = integrate_miss(m, [0.02, 0.02, 0.1], [0, 0, -1], 1.0, hit_point=[0.02, 0.02, 0.0])
    assert up.removed == [1] and up.carved == [1] and m.ids[0] == 0
    assert np.all(m.triangles[1:, :, 2] == 0.02) and len(up.added) == len(m) - 1
    # a patch only 4 mm before the point is within its own 5 mm uncertainty: it stays
    m = PatchModel(np.concatenate([TRI, TRI + [0, 0, 0.004]]), np.array([3e-3, 5e-3]))
    up = integrate_miss(m, [0.02, 0.02, 0.1], [0, 0, -1], 1.0, hit_point=[0.02, 0.02, 0.0])
    assert up.removed == []


def test_a_tall_prism_across_the_object_is_no_edge_for_the_local_rules():
    """A hull-like patch (normal +z, prism 44 mm) holds in its prism a point 30 mm below
    it on the object's underside, facing -z. The literal rules subdivide the patch
    through that point (two of the pieces then reach 30 mm down); the local rules see no
    edge there, since the touch is 30 mm from the patch's triangle, more than a
    touch-born triangle's 4 mm: the patch stays whole, and the touch makes a new one."""
    p, n = [0.02, 0.02, -0.03], [0, 0, -1]
    literal = integrate_touch(PatchModel(TRI, 0.044), p, n, rules="literal")
    assert literal.kind == "subdivide"
    m = PatchModel(TRI, 0.044)
    up = integrate_touch(m, p, n)
    assert up.kind == "new" and up.removed == [] and len(m) == 2
    np.testing.assert_array_equal(m.triangles[0], TRI[0])
    # within 4 mm of the triangle, across its edge, it is one still (a crease runs there)
    near = integrate_touch(PatchModel(TRI, 0.044), [0.03, 0.03, -0.003], [1.0, 0, 0.2])
    assert near.kind == "subdivide"


def test_the_local_rules_do_not_tent_a_patch_steeper_than_the_touch_turns():
    """A 4 mm hull-like triangle (normal +z, prism 6 mm) and a touch 1.4 mm above it near
    its edge from (0, 0) to (4, 0) mm, its normal 25 degrees off (no agreement at 20).
    Split there, the piece on that edge would have the normal of (4, 0, 0) x (2, 0.2, 1.4)
    = (0, -5.6, 0.8): 82 degrees from the patch's, more than the touch's 25. The literal
    rules split it; the local ones leave it and start a touch-born triangle."""
    tri = np.array([[[0, 0, 0], [0.004, 0, 0], [0, 0.004, 0]]], dtype=float)
    p = [0.002, 0.0002, 0.0014]
    n = [0, np.sin(np.radians(25)), np.cos(np.radians(25))]
    assert integrate_touch(PatchModel(tri, 6e-3), p, n, rules="literal").kind == "subdivide"
    m = PatchModel(tri, 6e-3)
    up = integrate_touch(m, p, n)
    assert up.kind == "new" and up.removed == [] and len(m) == 2
    np.testing.assert_array_equal(m.triangles[0], tri[0])


def test_the_local_rules_fuse_an_agreeing_touch_and_unknown_rules_are_refused():
    # the square's patch is 1 mm above the touch (its prism 3 mm): the local estimate
    # takes it, subdividing the patch around the touch (modeling.spatial.surface_estimate)
    m = PatchModel(TRI, 3e-3)
    up = integrate_touch(m, [0.02, 0.02, -0.001], [0, 0, 1])
    assert up.kind == "local" and up.removed == [0] and len(up.added) == len(m) > 1
    assert not up.modified and np.min(m.triangles[:, :, 2]) < -0.0008
    # a disagreeing normal still subdivides at the point; nothing near makes a new one
    assert integrate_touch(PatchModel(TRI, 3e-3), [0.03, 0.03, 0.001],
                           [1.0, 0, 0.2]).kind == "subdivide"
    assert integrate_touch(PatchModel(TRI, 3e-3), [0.5, 0.5, 0.0], [0, 0, 1]).kind == "new"
    with pytest.raises(ValueError, match="unknown touch rules 'gp'; expected one of local, "
                                         "literal"):
        integrate_touch(PatchModel(TRI, 3e-3), [0, 0, 0], [0, 0, 1], rules="gp")
