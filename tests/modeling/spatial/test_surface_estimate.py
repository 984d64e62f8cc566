"""modeling.spatial.surface_estimate: one touch on a plane, on a sphere and at a crease
moves the estimate toward the truth within its window and nowhere else; the posterior
spread against hand-computed values; the work a touch costs does not grow with the model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.modeling.base.geometry import triangle_areas
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.modeling.spatial.surface_estimate import (
    SIGMAS,
    LocalEstimate,
    fuse_touch,
    kernel,
    posterior_std,
    subdivide_near,
)

# every patch at 5 mm, one Gaussian (no "right or off" mixture): the textbook update
EST = LocalEstimate(length=0.005, window=2.5, facet=0.0, right=0.0)


def _square(z=0.0, half=0.05, provenance=2):
    """A 10 cm square (two triangles) at height z, normal +z, prism height 2 mm."""
    a = half
    t = np.array([[[-a, -a, z], [a, -a, z], [a, a, z]], [[-a, -a, z], [a, a, z], [-a, a, z]]])
    return PatchModel(t, 2e-3, provenance=provenance)


def test_posterior_spread_by_hand():
    # s = s_p = 1 mm, sigma_t = 0.25 mm: at the touch (rho = 1) the variance is
    # 1 - 1 / (1 + 0.0625) = 0.0625 / 1.0625 mm^2, 0.24254 mm; one length scale away
    # (rho = exp(-1/2)) it is 1 - exp(-1) / 1.0625 = 0.65376 mm^2, 0.80855 mm
    assert posterior_std(1e-3, 1e-3, 2.5e-4, 1.0) == pytest.approx(2.4254e-4, rel=1e-4)
    assert posterior_std(1e-3, 1e-3, 2.5e-4, np.exp(-0.5)) == pytest.approx(8.0855e-4,
                                                                            rel=1e-4)
    assert posterior_std(1e-3, 1e-3, 2.5e-4, 0.0) == pytest.approx(1e-3)  # nothing said
    assert kernel(0.005, 0.005) == pytest.approx(np.exp(-0.5))


def test_one_touch_on_a_plane_moves_the_window_toward_the_truth_and_nothing_else():
    """The square sits 1 mm above the true plane z = 0; a touch at the origin. The gain is
    s^2 / (s^2 + sigma_t^2) with s = 1 mm (h = 2 mm) and sigma_t = 0.25 mm (noise 0.5 mm):
    1 / 1.0625; a corner at distance d across the normal moves down by
    gain * 1 mm * exp(-d^2 / (2 l^2))."""
    m = _square(z=1e-3)
    far_before = m.copy()
    out = fuse_touch(m, [0.0, 0.0, 0.0], [0, 0, 1.0], noise=5e-4, estimate=EST)
    assert out["residual_m"] == pytest.approx(-1e-3)
    corners = m.triangles.reshape(-1, 3)
    d = np.linalg.norm(corners[:, :2], axis=1)  # across the normal
    expected = 1e-3 - (1 / 1.0625) * 1e-3 * np.exp(-0.5 * (d / 0.005) ** 2)
    np.testing.assert_allclose(corners[:, 2], expected, atol=1e-12)
    # toward the truth everywhere, never past it; beyond the window no change to speak of
    assert np.all(corners[:, 2] >= 0) and np.all(corners[:, 2] <= 1e-3 + 1e-15)
    assert np.all(np.abs(corners[d > 0.0125, 2] - 1e-3) < 1e-3 * np.exp(-0.5 * 2.5**2) + 1e-12)
    # the square's plan is tiled exactly by the pieces (corners move only along z)
    flat = m.triangles.copy()
    flat[:, :, 2] = 0.0
    assert triangle_areas(flat).sum() == pytest.approx(
        triangle_areas(far_before.triangles).sum(), rel=1e-12)
    # pieces in the window are small, those far out are as large as the window allows
    longest = np.max(np.linalg.norm(m.triangles - np.roll(m.triangles, 1, axis=1), axis=2),
                     axis=1)
    centroid_d = np.linalg.norm(m.triangles.mean(axis=1), axis=1)
    assert np.all(longest[centroid_d < 0.005] <= EST.piece_m + 1e-12)


def test_the_prisms_shrink_near_the_touch_only():
    m = _square(z=1e-3)
    fuse_touch(m, [0.0, 0.0, 0.0], [0, 0, 1.0], noise=5e-4, estimate=EST)
    c = np.linalg.norm(m.triangles.mean(axis=1), axis=1)
    # each piece: SIGMAS x the posterior spread at its corner farthest from the touch
    far = np.max(np.linalg.norm(m.triangles[:, :, :2], axis=2), axis=1)
    want = SIGMAS * posterior_std(1e-3, 1e-3, 2.5e-4, kernel(far, 0.005))
    np.testing.assert_allclose(m.uncertainty, want, rtol=1e-12)
    assert m.uncertainty[np.argmin(c)] < 1e-3 < 2e-3  # near the touch: below the prior
    assert np.all(m.uncertainty <= 2e-3 + 1e-15)  # nowhere above it
    assert np.all(m.uncertainty[c > 0.03] > 0.99 * 2e-3)


@pytest.mark.parametrize("z, p_right, gain", [
    # the square 1 mm above the true plane (h = 2 mm: s_p = 1 mm), sigma_t = 0.25 mm,
    # a = min(0.5 mm, h) / 2 = 0.25 mm: variances a^2 + sigma_t^2 = 0.125 mm^2 and
    # s_p^2 + sigma_t^2 = 1.0625 mm^2. With r = -1 mm the log ratio off / right is
    # -(1 / 1.0625 - 1 / 0.125) / 2 - ln(1.0625 / 0.125) / 2 = 2.459378, P = 0.078757,
    # and the gain P 0.5 + (1 - P) / 1.0625 = 0.906431 (the Gaussian's: 0.941176)
    (1e-3, 0.078757, 0.906431),
    # 0.2 mm above: (0.04 / 0.125 - 0.04 / 1.0625) / 2 - 1.070033 = -0.928857,
    # P = 0.716846, gain 0.624921: a residual near the probe's noise moves the plane less
    (2e-4, 0.716846, 0.624921),
])
def test_right_or_off_by_hand(z, p_right, gain):
    m = _square(z=z)
    fuse_touch(m, [0.0, 0.0, 0.0], [0, 0, 1.0], noise=5e-4,
               estimate=LocalEstimate(length=0.005, window=2.5, facet=0.0))
    corners = m.triangles.reshape(-1, 3)
    d = np.linalg.norm(corners[:, :2], axis=1)
    # (to 1 nm: the hand values carry six digits)
    np.testing.assert_allclose(corners[:, 2], z - gain * z * np.exp(-0.5 * (d / 0.005) ** 2),
                               rtol=0, atol=1e-9)
    # the spread: the off posterior's at the farthest corner, plus P (1 - P) times the
    # two means' difference (g_a - g_s) r rho at the nearest, squared; at most the prior
    dist = np.linalg.norm(m.triangles[:, :, :2], axis=2)
    apart = (0.5 - 1 / 1.0625) * z * kernel(dist.min(axis=1), 0.005)
    want = SIGMAS * np.minimum(np.sqrt(posterior_std(1e-3, 1e-3, 2.5e-4, kernel(
        dist.max(axis=1), 0.005)) ** 2 + p_right * (1 - p_right) * apart**2), 1e-3)
    np.testing.assert_allclose(m.uncertainty, want, rtol=2e-5)
    assert np.all(m.uncertainty <= 2e-3 + 1e-12)


def _touched_hull_sphere():
    """Hull triangles of a sphere of radius 41 mm (an icosphere, 2 mm prisms) touched at
    the top of the true sphere of 40 mm: ``(model after, model before, point, normal,
    fuse_touch's answer)``."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3, radius=0.041)
    tris = np.asarray(ico.vertices)[np.asarray(ico.faces)]
    m = PatchModel(tris, 2e-3, provenance="hull")
    before = m.copy()
    p, n = np.array([0.0, 0.0, 0.04]), np.array([0.0, 0.0, 1.0])
    return m, before, p, n, fuse_touch(m, p, n, noise=5e-4, estimate=EST)


def test_one_touch_on_a_sphere_moves_toward_it_within_the_window_only():
    """Hull-like triangles of a sphere of radius 41 mm over a true sphere of 40 mm: a touch
    on the truth at the top pulls the triangles near it toward the truth; the rest stay."""
    m, before, p, n, out = _touched_hull_sphere()
    assert out is not None and out["removed"]
    err_before = np.abs(np.linalg.norm(before.triangles, axis=2) - 0.04)
    err_after = np.abs(np.linalg.norm(m.triangles, axis=2) - 0.04)
    # the untouched patches are the same, ids and corners
    kept = np.isin(m.ids, before.ids)
    np.testing.assert_array_equal(m.triangles[kept], before.triangles[np.isin(before.ids,
                                                                              m.ids)])
    assert set(out["removed"]) == set(before.ids) - set(m.ids[kept])
    # every corner that moved is nearer the true sphere, and most near the touch
    moved = np.linalg.norm(m.triangles[~kept].reshape(-1, 3) - p, axis=1)
    e_new = err_after[~kept].reshape(-1)
    near = moved < 0.004
    assert np.mean(e_new[near]) < 0.5 * np.mean(err_before)
    assert np.max(e_new) <= np.max(err_before) + 1e-9
    assert np.all(np.linalg.norm(m.triangles[~kept].mean(axis=1) - p, axis=1) < 0.03)


def test_hull_pieces_share_the_residual_measured_at_the_touch():
    """The hull's triangles over a sphere are one surface: every corner in the window
    moves along the touch normal by gain * r * rho(d), r the residual at the touch
    (-1 mm here: hull radius 41 mm, truth 40 mm) and d the corner's distance from the
    touch across the normal (unchanged by a move along it). gain = s^2 / (s^2 + sigma_t^2)
    with s = max(h, |r|) / 2 = 1 mm and sigma_t = 0.25 mm: 1 / 1.0625. Undoing that move
    puts each corner back on the hull as it was, to rounding; with each triangle's own
    plane carried to the touch (up to 1.8 mm at 11 degrees from the top) it would not."""
    from graspsense.modeling.base.geometry import point_triangle_distance

    m, before, p, n, out = _touched_hull_sphere()
    r = out["residual_m"]
    assert r == pytest.approx(-1e-3, abs=1e-4)
    new = m.triangles[~np.isin(m.ids, before.ids)].reshape(-1, 3)
    d = np.linalg.norm(new[:, :2], axis=1)
    back = new - ((1 / 1.0625) * r * kernel(d, 0.005))[:, None] * n
    gap = np.array([point_triangle_distance(c, before.triangles).min() for c in back])
    assert gap.max() < 1e-12
    # vision's facets are separate estimates: beside the facet touched (1 mm too high)
    # a second one 2 mm too high, in the window, moves by its own plane's -2 mm
    a = np.array([[[-0.01, -0.01, 1e-3], [0.0, -0.01, 1e-3], [0.0, 0.01, 1e-3]]])
    b = np.array([[[0.0, -0.01, 2e-3], [0.01, -0.01, 2e-3], [0.0, 0.01, 2e-3]]])
    v = PatchModel(np.concatenate([a, b]), 2e-3, provenance="vision")
    out = fuse_touch(v, [-0.003, 0.0, 0.0], n, noise=5e-4, estimate=EST)
    assert out["residual_m"] == pytest.approx(-1e-3)
    c = v.triangles.reshape(-1, 3)
    on_b = c[:, 0] > 1e-9
    shift = (1 / 1.0625) * -2e-3 * kernel(np.linalg.norm(c[on_b, :2] - [-0.003, 0], axis=1),
                                          0.005)
    np.testing.assert_allclose(c[on_b, 2], 2e-3 + shift, atol=1e-12)


def test_a_tilted_facet_beside_the_touch_sees_it_through_its_tilt():
    """Beside the facet touched (1 mm too high, the truth at z = 0), a vision facet tilted
    15 degrees (a curved surface's next facet) passes, carried to the touch, at
    r_b = 3 mm tan 15 - 1 mm = -0.196 mm from it. That is its own residual, but seen
    through its tilt: from the touch 3.162 mm away (to its edge at (0, 0, 1 mm)), it may
    be off there by 3.162 mm x tan 15 = 0.847 mm, which adds to the touch's noise of
    0.25 mm: sigma_b^2 = 0.0625 + 0.718 mm^2. Its gain is then s^2 / (s^2 + sigma_b^2)
    with s = max(h, |r_b|) / 2 = 1 mm: 0.562, where the touch's noise alone gives
    1 / 1.0625. So its corners move along n by 0.562 r_b rho(d); undoing that leaves every
    corner on its plane, to rounding."""
    t = np.tan(np.radians(15.0))
    a = np.array([[[-0.01, -0.01, 1e-3], [0.0, -0.01, 1e-3], [0.0, 0.01, 1e-3]]])
    b = np.array([[[0.0, -0.01, 1e-3], [0.01, -0.01, 1e-3 + 0.01 * t], [0.0, 0.01, 1e-3]]])
    v = PatchModel(np.concatenate([a, b]), 2e-3, provenance="vision")
    p, n = np.array([-0.003, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    out = fuse_touch(v, p, n, noise=5e-4, estimate=EST)
    assert out["residual_m"] == pytest.approx(-1e-3)  # measured on the facet touched
    r_b = 0.003 * t - 1e-3
    sig2 = 0.25e-3**2 + (np.hypot(0.003, 0.001) * t) ** 2
    gain = 1e-6 / (1e-6 + sig2)
    assert r_b == pytest.approx(-1.96e-4, abs=1e-6) and gain == pytest.approx(0.562, abs=1e-3)
    c = v.triangles.reshape(-1, 3)
    on_b = c[:, 0] > 1e-9
    shift = gain * r_b * kernel(np.linalg.norm(c[on_b, :2] - p[:2], axis=1), 0.005)
    np.testing.assert_allclose(c[on_b, 2] - shift, 1e-3 + t * c[on_b, 0], atol=1e-12)
    assert shift.min() < -8e-5  # it moved: 0.085 mm at its corner nearest the touch


def test_hull_pieces_under_a_vision_facet_take_the_residual_on_the_hull():
    """A vision facet 1 mm above the truth (z = 0) lies over the hull's square at 2.5 mm,
    both crossed by the touch's line at the origin. The touch is measured on the facet
    (r = -1 mm, the nearer crossing), but the hull is its own layer: its pieces move by
    the residual on the hull, -2.5 mm. Its gain: s^2 / (s^2 + sigma_t^2) with s =
    max(h, |r|) / 2 = 1.25 mm and sigma_t = 0.25 mm, 1.5625 / 1.625 = 0.961538. Moved by
    the facet's -1 mm instead (gain 1 / 1.0625 with s = 1 mm), the hull would stay
    2.5 - 0.941 = 1.56 mm above the touch."""
    facet = np.array([[[-0.01, -0.01, 1e-3], [0.01, -0.01, 1e-3], [0.0, 0.01, 1e-3]]])
    hull = _square(z=2.5e-3).triangles
    m = PatchModel(np.concatenate([facet, hull]), 2e-3, provenance=[0, 2, 2])
    out = fuse_touch(m, [0.0, 0.0, 0.0], [0, 0, 1.0], noise=5e-4, estimate=EST)
    assert out["residual_m"] == pytest.approx(-1e-3)  # measured on the facet, the nearer
    c = m.triangles[m.provenance == 2].reshape(-1, 3)
    d = np.linalg.norm(c[:, :2], axis=1)
    gain = 1.5625 / 1.625
    np.testing.assert_allclose(c[:, 2], 2.5e-3 - gain * 2.5e-3 * kernel(d, 0.005),
                               atol=1e-12)
    assert c[:, 2].min() < 1e-4  # the hull at the touch: nearly on the truth
    # the facet took its own residual: its gain 1 / 1.0625 of -1 mm
    v = m.triangles[m.provenance == 0].reshape(-1, 3)
    np.testing.assert_allclose(
        v[:, 2], 1e-3 - (1 / 1.0625) * 1e-3 * kernel(np.linalg.norm(v[:, :2], axis=1),
                                                      0.005), atol=1e-12)


def _rect(x0, x1, z, half=0.01):
    """The rectangle x0..x1 by -half..half (m) at height z as two triangles, normal +z."""
    return np.array([[[x0, -half, z], [x1, -half, z], [x1, half, z]],
                     [[x0, -half, z], [x1, half, z], [x0, half, z]]])


def test_a_touch_over_a_seam_is_measured_on_the_surface_beside_it_not_the_one_behind():
    """The hull's sheet at z = 0 has a seam 1 mm wide along x = 0 (pieces that moved
    apart), and a second sheet lies 12 mm behind it; every prism is 10 mm. A touch
    0.3 mm above the seam's middle: its line along the normal passes through the seam and
    crosses only the sheet behind, 12.3 mm away, while the sheet beside it is
    sqrt(0.5^2 + 0.3^2) = 0.58 mm away. That crossing is another surface, so the residual
    is the nearest piece's plane's, 0.3 mm, and the sheet moves up by gain * 0.3 mm *
    rho(d), gain = s^2 / (s^2 + sigma_t^2) with s = 10 mm / 2 and sigma_t = 0.25 mm:
    25 / 25.0625. Measured on the sheet behind, the residual was 12.3 mm, and the sheet
    rose up to 12 mm past the touch (random:391 seed 0 of a development draw: a window
    of right hull pieces pushed 12 mm out, the whole model 13% worse)."""
    sheet = np.concatenate([_rect(-0.01, -5e-4, 0.0), _rect(5e-4, 0.01, 0.0)])
    behind = _rect(-0.01, 0.01, -0.012)
    m = PatchModel(np.concatenate([sheet, behind]), 0.01, provenance="hull")
    p = np.array([0.0, 0.0, 3e-4])
    out = fuse_touch(m, p, [0.0, 0.0, 1.0], noise=5e-4, estimate=EST)
    assert out["residual_m"] == pytest.approx(3e-4, abs=1e-12)
    c = m.triangles.reshape(-1, 3)
    top = c[:, 2] > -0.006
    d = np.linalg.norm(c[top, :2], axis=1)
    np.testing.assert_allclose(c[top, 2], (25 / 25.0625) * 3e-4 * kernel(d, 0.005),
                               atol=1e-12)
    assert c[:, 2].max() <= p[2]  # nothing past the touch


def test_one_touch_beside_a_crease_moves_its_face_and_not_the_other():
    """Two faces of a box edge: the top (normal +z) 1 mm too high, the side (normal +x)
    right; a touch on the true top 3 mm from the edge moves the top only."""
    top = np.array([[[-0.04, -0.04, 1e-3], [0.0, -0.04, 1e-3], [0.0, 0.04, 1e-3]],
                    [[-0.04, -0.04, 1e-3], [0.0, 0.04, 1e-3], [-0.04, 0.04, 1e-3]]])
    side = np.array([[[0.0, -0.04, -0.04], [0.0, 0.04, -0.04], [0.0, 0.04, 1e-3]],
                     [[0.0, -0.04, -0.04], [0.0, 0.04, 1e-3], [0.0, -0.04, 1e-3]]])
    m = PatchModel(np.concatenate([top, side]), 2e-3, provenance="hull")
    side_ids = m.ids[2:].tolist()
    out = fuse_touch(m, [-0.003, 0.0, 0.0], [0, 0, 1.0], noise=5e-4, estimate=EST)
    assert out["removed"] == [0]  # the other top triangle is 15 mm off, past the window
    rows = [m.index_of(i) for i in side_ids]
    np.testing.assert_array_equal(m.triangles[rows], side)  # the other face: as it was
    moved = m.triangles[~np.isin(m.ids, side_ids)]
    assert np.all(moved[:, :, 2] <= 1e-3 + 1e-15) and np.all(moved[:, :, 2] >= 0)
    assert np.min(moved[:, :, 2]) < 2e-4  # at the touch nearly at the truth


def test_a_touch_off_every_patch_or_far_beyond_its_prism_is_left_to_other_rules():
    m = _square(z=0.0)
    assert fuse_touch(m, [0, 0, 0.01], [0, 0, 1.0], estimate=EST) is None  # 10 mm > 2 h
    assert fuse_touch(m, [0, 0, 0.0], [1.0, 0, 0], estimate=EST) is None  # normal disagrees
    assert fuse_touch(PatchModel(np.zeros((0, 3, 3)), 1e-3), [0, 0, 0], [0, 0, 1.0]) is None
    assert len(m) == 2


def test_the_work_of_a_touch_does_not_grow_with_the_model():
    """A touch on one square among 10 or 1,000 far-away squares: the same pieces come and
    go, and every far patch is untouched (the time per touch is in ``bench model``)."""
    def model(k):
        far = [_square(z=0.0, half=0.01).triangles + [0.5 + 0.03 * i, 0, 0] for i in range(k)]
        return PatchModel(np.concatenate([_square(z=1e-3).triangles, *far]), 2e-3,
                          provenance="hull")

    got = []
    for k in (10, 1000):
        m = model(k)
        far_before = m.triangles[2:].copy()
        out = fuse_touch(m, [0.0, 0.0, 0.0], [0, 0, 1.0], estimate=EST)
        np.testing.assert_array_equal(m.triangles[:2 * k], far_before)  # far: unchanged
        got.append((out["removed"], len(out["added"])))
    assert got[0] == got[1]


@settings(max_examples=25, deadline=None)
@given(st.floats(-0.04, 0.04), st.floats(-0.04, 0.04), st.floats(-2e-3, 2e-3))
def test_a_touch_never_pushes_the_surface_past_it(x, y, off):
    """Whatever the touch's place and the square's offset (within its prism), each corner
    moves toward the touch's plane and stops short of it."""
    m = _square(z=off)
    fuse_touch(m, [x, y, 0.0], [0, 0, 1.0], noise=5e-4, estimate=EST)
    z = m.triangles[:, :, 2]
    lo, hi = min(off, 0.0), max(off, 0.0)
    assert np.all(z >= lo - 1e-12) and np.all(z <= hi + 1e-12)


def test_subdivide_near_tiles_the_triangle():
    tri = np.array([[0.0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]])
    pieces = subdivide_near(tri, np.array([0.01, 0.01, 0.0]), 0.01, 0.004)
    assert triangle_areas(pieces).sum() == pytest.approx(0.005)
    from graspsense.modeling.base.geometry import point_triangle_distance

    near = point_triangle_distance(np.array([0.01, 0.01, 0.0]), pieces) <= 0.01
    longest = np.max(np.linalg.norm(pieces - np.roll(pieces, 1, axis=1), axis=2), axis=1)
    assert np.all(longest[near] <= 0.004 + 1e-12) and np.any(longest[~near] > 0.004)
    assert len(subdivide_near(tri, np.zeros(3), 0.01, 1e-5, max_pieces=64)) <= 64


@pytest.mark.parametrize("kw, match", [
    ({"length": 0.0}, "LocalEstimate.length must be a positive number, got 0.0"),
    ({"window": -1.0}, "LocalEstimate.window must be a positive number"),
    ({"piece": 0.0}, "LocalEstimate.piece must be a positive number or None"),
    ({"facet": -1.0}, "LocalEstimate.facet must be a number >= 0"),
    ({"gate": 0.0}, "LocalEstimate.gate must be a positive number"),
    ({"max_pieces": 2}, "LocalEstimate.max_pieces must be a whole number >= 4"),
    ({"right": 1.0}, r"LocalEstimate.right must be a probability in \[0, 1\), got 1.0"),
    ({"right": -0.1}, r"LocalEstimate.right must be a probability in \[0, 1\)"),
    ({"right_height": 0.0}, "LocalEstimate.right_height must be a positive number, got 0.0"),
])
def test_settings_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        LocalEstimate(**kw)
