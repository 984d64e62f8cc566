"""Photo-consistency: a point of the surface looks the same from every view that sees it,
a point behind the surface does not."""

import numpy as np
import pytest

from graspsense.perception.hull.photo import MAD_TO_SD, grey_levels, photo_spread, prefer_vision

K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
SLOPE = 2.0  # grey levels per mm of world x: the ramp painted on the table z = 0
ELEV = np.radians(45.0)


def _look_at(eye, target=(0.0, 0.0, 0.0)):
    """X_WC of a camera at eye (3,) looking at target, its image y down."""
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    X = np.eye(4)
    X[:3, :3] = np.c_[x, np.cross(z, x), z]
    X[:3, 3] = eye
    return X


def _views(n=24, radius=0.3):
    az = np.radians(np.arange(n) * 360.0 / n)
    eyes = radius * np.c_[np.cos(ELEV) * np.cos(az), np.cos(ELEV) * np.sin(az),
                          np.full(n, np.sin(ELEV))]
    return [_look_at(e) for e in eyes]


def _render_ramp(X_WC):
    """The table z = 0 painted with grey = 128 + SLOPE * x (x in mm), as seen at every
    pixel centre (the ray through it meets the table), and a full mask."""
    v, u = np.mgrid[0:480, 0:640]
    d_C = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(u.shape)], -1)
    d_W = d_C @ X_WC[:3, :3].T
    t = -X_WC[2, 3] / d_W[..., 2]
    x = X_WC[0, 3] + t * d_W[..., 0]
    return 128.0 + SLOPE * 1e3 * x, np.ones(u.shape, bool)


def test_a_point_on_the_surface_is_consistent_and_one_behind_it_is_not():
    # 24 views 45 degrees up, 15 degrees apart. A point on the table is seen at its own
    # grey level in every view (to the half pixel the projection rounds to, 0.85 mm at
    # most across the ramp here: under 2 levels). A point d = 5 mm under the table,
    # facing up, is seen through it: the ray from the camera at azimuth a meets the
    # table d / tan(45 deg) = d toward the camera, at x + d cos(a). Its grey levels are
    # 128 + SLOPE (x + d cos a), their median absolute deviation SLOPE d times the
    # median of |cos a| over the 24 azimuths, cos 45 deg (by hand: the values 1, 0.97,
    # 0.87 and 0.71 fill the first 14 places), so the spread is
    # 1.4826 * 2 * 5 * 0.7071 = 10.48.
    poses = _views()
    rendered = [_render_ramp(X) for X in poses]
    images, masks = [r[0] for r in rendered], [r[1] for r in rendered]
    pts = np.array([[0.0, 0.0, 0.0], [0.01, -0.005, 0.0], [0.0, 0.0, -0.005]])
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    spread, views = photo_spread(pts, up, K, poses, images, masks)
    assert views.tolist() == [24, 24, 24]
    assert spread[0] < 2.0 and spread[1] < 2.0
    assert spread[2] == pytest.approx(MAD_TO_SD * SLOPE * 5.0 * np.cos(np.radians(45)),
                                      abs=1.5)


def test_occluders_faces_and_silhouettes_decide_which_views_see_a_point():
    poses = _views()
    rendered = [_render_ramp(X) for X in poses]
    images, masks = [r[0] for r in rendered], [r[1] for r in rendered]
    p, up = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    # a roof 2 cm over the point hides it from every view: nothing says it is a surface
    roof = np.array([[[-1.0, -1.0, 0.02], [1.0, -1.0, 0.02], [0.0, 1.0, 0.02]]])
    spread, views = photo_spread(p, up, K, poses, images, masks, occluders=roof)
    assert views.tolist() == [0] and np.isinf(spread[0])
    # a wall at x = 1 cm, 5 cm high: the line of sight to the camera at azimuth a runs
    # out along (cos a, sin a) and up 1 per metre (45 degrees), so it crosses the wall's
    # plane (when cos a > 0) at the height 0.01 / cos a, under the wall's top whenever
    # cos a > 0.2: the 11 cameras at -75..75 degrees are hidden, the 13 others see it
    wall = np.array([[[0.01, -1.0, 0.0], [0.01, 1.0, 0.0], [0.01, 1.0, 0.05]],
                     [[0.01, -1.0, 0.0], [0.01, 1.0, 0.05], [0.01, -1.0, 0.05]]])
    _, views = photo_spread(p, up, K, poses, images, masks, occluders=wall)
    az = np.arange(24) * 15.0
    assert views[0] == int((np.cos(np.radians(az)) <= 0.2).sum()) == 13
    # facing down, no camera sees its front
    _, views = photo_spread(p, -up, K, poses, images, masks)
    assert views.tolist() == [0]
    # outside the silhouettes it is seen by none, and fewer than min_views is infinite
    empty = [np.zeros_like(m) for m in masks]
    assert photo_spread(p, up, K, poses, images, empty)[1].tolist() == [0]
    half = [m if k < 2 else np.zeros_like(m) for k, m in enumerate(masks)]
    spread, views = photo_spread(p, up, K, poses, images, half, min_views=3)
    assert views.tolist() == [2] and np.isinf(spread[0])


def test_the_images_keep_a_piece_only_where_they_prefer_it_to_the_hull():
    # The ramped table of the first test: a point z under or over the table (facing up)
    # is seen |z| toward or away from each camera, a spread of 1.4826 * 2 * 0.7071 = 2.10
    # levels per mm (computed at x = 3 mm: 8.5 at 4 mm under, 1.8 at 1 mm over, 4.3 at
    # 2 mm under, 9.9 at 5 mm over). A piece 4 mm under the table with the hull's surface
    # 1 mm over it (5 mm out) looks worse than the hull's point: it goes, from a face
    # sure or not. One 2 mm under with the hull 5 mm over (7 mm out) looks better: it
    # stays, unless its own spread must be at most 3.
    poses = _views()
    rendered = [_render_ramp(X) for X in poses]
    images, masks = [r[0] for r in rendered], [r[1] for r in rendered]
    pts = np.array([[0.003, 0.0, -0.004], [0.003, 0.0, -0.002]])
    up = np.tile([0.0, 0.0, 1.0], (2, 1))
    depths = np.array([0.005, 0.007])
    for sure in (False, True):
        keep = prefer_vision(pts, up, depths, np.array([sure, sure]), K, poses, images, masks)
        assert keep.tolist() == [False, True]
    keep = prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, masks,
                         limit=np.array([np.inf, 3.0]))
    assert keep.tolist() == [False, False]
    # 1 mm under the table (2.2 levels) with the hull 1 mm over it (1.8): the hull's point
    # looks a little more consistent, by less than the margin of a grey level. A piece of
    # no known face goes; one of an unambiguous face stays (at margin 0 it too goes).
    near = np.array([[0.003, 0.0, -0.001]] * 2)
    keep = prefer_vision(near, up, np.full(2, 0.002), np.array([False, True]), K, poses,
                         images, masks)
    assert keep.tolist() == [False, True]
    keep = prefer_vision(near, up, np.full(2, 0.002), np.array([False, True]), K, poses,
                         images, masks, margin=0.0)
    assert keep.tolist() == [False, False]
    # On a flat grey table both places look the same (spread 0): the tie keeps a piece of
    # an unambiguous face and gives a plane proposed through a curved surface to the hull
    flat = [np.full_like(im, 100.0) for im in images]
    keep = prefer_vision(pts, up, depths, np.array([True, False]), K, poses, flat, masks)
    assert keep.tolist() == [True, False]
    # seen in four views only, the images cannot judge them: kept, unless held to a limit
    four = [m if k < 4 else np.zeros_like(m) for k, m in enumerate(masks)]
    keep = prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, four)
    assert keep.tolist() == [True, True]
    keep = prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, four,
                         limit=np.array([np.inf, 3.0]))
    assert keep.tolist() == [True, False]
    # left out of the comparison, a piece faces only the limit: the first stays
    keep = prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, masks,
                         limit=np.array([np.inf, 3.0]), compare=np.zeros(2, bool))
    assert keep.tolist() == [True, False]
    with pytest.raises(ValueError, match=r"depths, sure and compare must have shape \(2,\) "
                                         r"like points, got \(1,\), \(2,\) and \(2,\)"):
        prefer_vision(pts, up, depths[:1], np.zeros(2, bool), K, poses, images, masks)
    with pytest.raises(ValueError, match=r"got \(2,\), \(2,\) and \(3,\)"):
        prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, masks,
                      compare=np.ones(3, bool))
    with pytest.raises(ValueError, match="margin must be >= 0 grey levels, got -1.0"):
        prefer_vision(pts, up, depths, np.zeros(2, bool), K, poses, images, masks,
                      margin=-1.0)


def test_photo_spread_and_grey_levels_validate_their_inputs():
    poses = _views(2)
    images = [np.zeros((480, 640, 3), np.uint8)] * 2
    masks = [np.ones((480, 640), bool)] * 2
    p, n = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match=r"points and normals must both have shape \(n, 3\)"):
        photo_spread(np.zeros((1, 2)), n, K, poses, images, masks)
    with pytest.raises(ValueError, match="expected one image and one mask per pose, got 2 "
                                         "poses, 1 images and 2 masks"):
        photo_spread(p, n, K, poses, images[:1], masks)
    with pytest.raises(ValueError, match="min_views must be at least 1, got 0"):
        photo_spread(p, n, K, poses, images, masks, min_views=0)
    with pytest.raises(ValueError, match=r"view 0: image \(480, 640\) and mask \(4, 4\)"):
        photo_spread(p, n, K, poses, images, [np.ones((4, 4), bool)] * 2)
    with pytest.raises(ValueError, match=r"image 0: expected shape \(H, W, 3\) or \(H, W\), "
                                         r"got \(4,\)"):
        grey_levels([np.zeros(4)])
    g = grey_levels([np.full((2, 2, 3), [30, 60, 90], np.uint8)])[0]
    assert g.dtype == np.float64 and np.all(g == 60.0)
