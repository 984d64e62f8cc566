"""perception.contours.apparent: surface points, normals and curvature from apparent contours.

The reference values are analytic. For an ellipsoid ``sum (x_i / a_i)^2 = 1`` seen along a
ray ``c + t p`` that grazes it, the contour point is the ray's closest approach in the
scaled coordinates, ``t = -(S c . S p) / |S p|^2`` with ``S = diag(1 / a_i)``; the outward
normal is ``S^2 r`` normalised; the normal curvature along the unit tangent ``p`` is
``|S p|^2 / |S^2 r|`` (the quadric's ``p^T H p / |grad F|``, ``H = 2 S^2``,
``grad F = 2 S^2 r``). A sphere of radius a: curvature 1 / a everywhere.
"""

import numpy as np
import pytest
from support import SILHOUETTE_K, ellipsoid_mask, orbit_poses

from graspsense.perception.contours.apparent import (
    Outline,
    apparent_contour,
    match_along_epipolar,
    outline_from_mask,
    tangent_planes,
)

K = np.array(SILHOUETTE_K)


def _truth(c, p, axes):
    S = 1 / np.asarray(axes)
    t = -((S * c) * (S * p)).sum(1) / ((S * p) ** 2).sum(1)
    r = c + t[:, None] * p
    g = r * S ** 2
    n = g / np.linalg.norm(g, axis=1, keepdims=True)
    radius = np.linalg.norm(g, axis=1) / ((p * S) ** 2).sum(1)
    return t, n, radius


def _from_masks(axes, views=24):
    poses = orbit_poses(views)
    return poses, [outline_from_mask(ellipsoid_mask(X, axes)) for X in poses]


@pytest.fixture(scope="module")
def sphere():
    return _from_masks((0.04, 0.04, 0.04))


@pytest.fixture(scope="module")
def ellipsoid():
    return _from_masks((0.05, 0.03, 0.04))


def _errors(poses, cp, axes):
    t, n, rho = _truth(poses[cp.view][:3, 3], cp.ray_W, axes)
    depth = np.abs(cp.depth_m - t)
    motion = np.abs(cp.motion_depth_m - t)
    radius = np.abs(cp.radius_m / rho - 1)
    normal = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", cp.n_W, n), -1, 1)))
    return depth, motion, radius, normal


def test_a_sphere_from_its_silhouettes(sphere):
    # 24 views 15 degrees apart on a 0.3 m orbit, 25 degrees up; the ball spans ~160 px
    poses, outlines = sphere
    cp = apparent_contour(K, poses, outlines, 3)
    assert len(cp.depth_m) > 200  # most of the outline (the frontier points left out)
    depth, motion, radius, normal = _errors(poses, cp, (0.04,) * 3)
    assert np.median(depth) < 0.3e-3 and np.percentile(depth, 90) < 0.6e-3
    assert np.median(motion) < 0.4e-3  # lambda = -(c_t . n) / (p_t . n)
    assert np.median(radius) < 0.08 and np.percentile(radius, 90) < 0.2  # 40 mm
    assert np.median(normal) < 1.5
    # the points lie on the sphere, and every one's spread is what the depths disagree by
    d = np.abs(np.linalg.norm(cp.p_W, axis=1) - 0.04)
    assert np.median(d) < 0.3e-3
    assert np.allclose(cp.spread_m, np.abs(cp.depth_m - cp.motion_depth_m))


def test_an_ellipsoid_from_its_silhouettes(ellipsoid):
    # semi-axes 50, 30, 40 mm; of the error left, about 0.3 mm is the 15-degree spacing's
    # (the exact-outline test below), the rest the pixels'
    poses, outlines = ellipsoid
    for view in (0, 5, 11, 17):
        cp = apparent_contour(K, poses, outlines, view)
        depth, motion, radius, normal = _errors(poses, cp, (0.05, 0.03, 0.04))
        assert np.median(depth) < 0.5e-3 and np.percentile(depth, 90) < 0.9e-3
        assert np.median(motion) < 1.0e-3
        assert np.median(radius) < 0.1 and np.percentile(radius, 90) < 0.25
        assert np.median(normal) < 1.0


def _exact_outline(X, axes, k=2880):
    """The ellipsoid's outline projected from its contour generator, so no pixel's rounding
    enters. In the scaled coordinates ``x / a_i`` the ellipsoid is the unit ball and the
    camera at ``c' = c / a_i`` (distance d) sees it graze along the circle of points
    ``r'`` with ``|r'| = 1`` and ``r' . c' = 1``: centre ``c' / d^2``, radius
    ``sqrt(1 - 1 / d^2)``."""
    A = np.asarray(axes, dtype=float)
    c = X[:3, 3] / A
    d = np.linalg.norm(c)
    e1 = np.cross(c, [0, 0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c / d, e1)
    s = 2 * np.pi * np.arange(k) / k
    r = (c / d ** 2 + np.sqrt(1 - 1 / d ** 2) * (np.cos(s)[:, None] * e1
                                                + np.sin(s)[:, None] * e2)) * A
    pc = (r - X[:3, 3]) @ X[:3, :3]
    px = (pc @ K.T)[:, :2] / (pc @ K.T)[:, 2:]
    t = np.roll(px, -1, 0) - np.roll(px, 1, 0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    out = np.c_[t[:, 1], -t[:, 0]]
    out *= np.sign(np.einsum("ij,ij->i", out, px - px.mean(0)))[:, None]
    return Outline(px, t, out)


def test_three_tangent_planes_of_a_sphere_fix_its_surface():
    # Every tangent plane of a ball lies a from its centre: from exact outlines the
    # circle puts every point on the ball (to rounding) and the radius is a to the
    # interpolation between outline samples (down to 10 degrees from the frontier, where
    # the epipolar plane nears the tangent plane and the radius R / cos(phi) blows up).
    poses = orbit_poses(24)
    outlines = [_exact_outline(X, (0.04,) * 3) for X in poses]
    cp = apparent_contour(K, poses, outlines, 0, min_crossing_deg=10.0)
    assert np.allclose(cp.radius_m, 0.04, rtol=1e-3)
    assert np.allclose(np.linalg.norm(cp.p_W, axis=1), 0.04, atol=1e-8)


def test_on_an_ellipsoid_the_error_falls_as_the_square_of_the_view_spacing():
    # Exact outlines: what is left is the discretisation, second order in the spacing for
    # both depths (central differences; the circle through three tangent lines). Halving
    # the spacing divides the median depth error by about 4 (3.6-4.1 measured).
    axes = (0.05, 0.03, 0.04)
    med = {}
    for views in (48, 96):
        poses = orbit_poses(views)
        v = views // 8
        outlines = [_exact_outline(X, axes) for X in poses]
        cp = apparent_contour(K, poses, outlines, v)
        depth, motion, radius, _ = _errors(poses, cp, axes)
        med[views] = (np.median(depth), np.median(motion), np.median(radius))
    for a, b in zip(med[48], med[96], strict=True):
        assert 3.0 < a / b < 5.0
    assert med[96][0] < 0.03e-3 and med[96][2] < 0.01


def test_outline_of_a_disc_is_sub_pixel_and_points_outward():
    # a disc of radius 60.3 px centred at (100.2, 80.7): the traced outline moved out by
    # half a pixel lies on the circle within a fraction of a pixel, its normals radial
    v, u = np.mgrid[0:160, 0:200]
    m = (u - 100.2) ** 2 + (v - 80.7) ** 2 <= 60.3 ** 2
    o = outline_from_mask(m)
    rad = np.linalg.norm(o.points_px - [100.2, 80.7], axis=1)
    assert abs(np.median(rad) - 60.3) < 0.15
    radial = (o.points_px - [100.2, 80.7]) / rad[:, None]
    assert np.all(np.einsum("ij,ij->i", o.outward_px, radial) > 0.95)
    assert np.allclose(np.linalg.norm(o.tangents_px, axis=1), 1.0)
    assert np.allclose(np.einsum("ij,ij->i", o.tangents_px, o.outward_px), 0, atol=1e-9)


def test_tangent_planes_contain_the_ray_and_face_away_from_the_object(sphere):
    poses, outlines = sphere
    o = outlines[0]
    p, n = tangent_planes(K, poses[0], o.points_px, o.tangents_px, o.outward_px)
    assert np.allclose(np.einsum("ij,ij->i", p, n), 0, atol=1e-9)
    # the ball's centre (the origin) lies behind every plane: n . (0 - c) < 0
    assert np.all(n @ (-poses[0][:3, 3]) < 0)


def test_a_match_lies_in_the_epipolar_plane(sphere):
    poses, outlines = sphere
    o = outlines[4]
    p, n = tangent_planes(K, poses[4], o.points_px, o.tangents_px, o.outward_px)
    q, nq, crossing = match_along_epipolar(K, poses[4], p, n, poses[5], outlines[5])
    ok = np.isfinite(q).all(1)
    assert ok.mean() > 0.9
    e = np.cross(p, poses[5][:3, 3] - poses[4][:3, 3])
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    assert np.abs(np.einsum("ij,ij->i", e[ok], q[ok])).max() < 1e-9
    assert np.all(np.einsum("ij,ij->i", n[ok], nq[ok]) > 0.9)  # the facing side
    assert np.all((crossing[ok] >= 0) & (crossing[ok] <= 1 + 1e-12))


def test_validation(sphere):
    poses, outlines = sphere
    with pytest.raises(ValueError, match=r"shape \(n, 4, 4\)"):
        apparent_contour(K, poses[:, :3], outlines, 0)
    with pytest.raises(ValueError, match="at least 3 views"):
        apparent_contour(K, poses[:2], outlines[:2], 0)
    with pytest.raises(ValueError, match="one per view"):
        apparent_contour(K, poses, outlines[:5], 0)
    with pytest.raises(ValueError, match="view must be in 0..23"):
        apparent_contour(K, poses, outlines, 24)
    with pytest.raises(ValueError, match="spacing must be 1..11"):
        apparent_contour(K, poses, outlines, 0, spacing=12)
    with pytest.raises(ValueError, match="K"):
        apparent_contour(np.eye(2), poses, outlines, 0)
    with pytest.raises(ValueError, match="must be 2-D"):
        outline_from_mask(np.zeros(5, bool))
    with pytest.raises(ValueError, match="no region"):
        outline_from_mask(np.zeros((5, 5), bool))
    with pytest.raises(ValueError, match="at least 8 needed"):
        outline_from_mask(np.pad(np.ones((1, 1), bool), 2))
