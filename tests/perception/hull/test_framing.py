"""perception.hull.framing: the orbit placed from a first look's silhouettes."""

import numpy as np
import pytest

from graspsense.perception.hull.framing import frame_object

W, H = 160, 120
F = 150.0
K = np.array([[F, 0, W / 2], [0, F, H / 2], [0, 0, 1.0]])


def _look_at(eye, target):
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    X = np.eye(4)
    X[:3, 0], X[:3, 1], X[:3, 2], X[:3, 3] = x, np.cross(z, x), z, eye
    return X


def _sphere_look(r, dist=0.35, views=8):
    """Eight views 45 degrees apart at 25 degrees up and one from 75 degrees up, all aimed
    4 cm above the origin, of a ball of radius r resting on the table (centre (0, 0, r)):
    the poses and the exact silhouettes (a pixel is the ball's when its ray passes within
    r of the centre)."""
    c = np.array([0.0, 0.0, r])
    aim = np.array([0.0, 0.0, 0.04])
    eyes = [aim + dist * np.array([np.cos(np.radians(25)) * np.cos(a),
                                   np.cos(np.radians(25)) * np.sin(a), np.sin(np.radians(25))])
            for a in np.radians(np.arange(views) * 360 / views)]
    eyes.append(aim + dist * np.array([np.cos(np.radians(75)), 0, np.sin(np.radians(75))]))
    u, v = np.meshgrid(np.arange(W) + 0.0, np.arange(H) + 0.0)
    rays_C = np.stack([(u - W / 2) / F, (v - H / 2) / F, np.ones_like(u)], -1)
    poses, masks = [], []
    for e in eyes:
        X = _look_at(e, aim)
        d = rays_C @ X[:3, :3].T
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        w = c - e
        along = d @ w
        masks.append(np.linalg.norm(w - along[..., None] * d, axis=-1) <= r)
        poses.append(X)
    return poses, masks


@pytest.mark.parametrize("diameter", [0.03, 0.20])
def test_framing_a_ball_of_3_and_20_cm(diameter):
    # The look's hull holds the ball, so its centre is the ball's (within a voxel and the
    # 8-view hull's excess) and its size between the diameter and the octagon's corner
    # distance, 1/cos(22.5 deg) = 1.082 times more, plus two 4 mm voxels. From the framed
    # radius R the ball's outline spans 2 f r / sqrt(R^2 - r^2) pixels: at most fill = 0.5
    # of the 120-pixel side (the size only over-estimates), and not much less.
    r = diameter / 2
    poses, masks = _sphere_look(r, dist=0.35 if diameter < 0.1 else 0.7)
    fr = frame_object(K, poses, masks, fill=0.5)
    assert not fr.cut
    assert np.allclose(fr.centre_W, [0, 0, r], atol=0.004 + 0.1 * r)
    assert diameter <= fr.size_m <= 1.082 * diameter + 0.008
    assert fr.radius == pytest.approx(fr.size_m * F / (0.5 * H))
    span = 2 * F * r / np.sqrt(fr.radius ** 2 - r ** 2) / H
    assert 0.5 / 1.3 <= span <= 0.5 + 1e-9


def test_a_silhouette_on_the_border_is_cut_and_bad_input_is_refused():
    # a 20 cm ball from 0.35 m fills more than the 120-pixel side: the border cuts it
    poses, masks = _sphere_look(0.10, dist=0.35)
    assert frame_object(K, poses, masks).cut
    with pytest.raises(ValueError, match=r"fill must be a share of the frame in \(0, 1\]"):
        frame_object(K, poses, masks, fill=0.0)
    with pytest.raises(ValueError, match="one mask per pose and at least one, got 9 poses "
                                         "and 8 masks"):
        frame_object(K, poses, masks[:-1])
    empty = [np.zeros((H, W), bool)] * len(poses)
    with pytest.raises(ValueError, match="leave nothing of the work box"):
        frame_object(K, poses, empty)
