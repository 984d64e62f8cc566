"""perception.hull.silhouettes: masks from the known background, outlines, the visual hull."""

import numpy as np
import pytest

from graspsense.perception.hull.silhouettes import (
    hull_surface_points,
    silhouette,
    silhouette_polygons,
    visual_hull,
)


def test_silhouette_and_outline_of_a_drawn_square():
    bg = np.full((60, 80, 3), 120, np.uint8)
    img = bg.copy()
    img[10:40, 20:50] = (200, 90, 40)
    img[5, 5] = (255, 255, 255)  # a speck the opening removes
    m = silhouette(img, bg)
    assert m.sum() == 30 * 30 and not m[5, 5]
    poly = silhouette_polygons(m)
    np.testing.assert_allclose(poly.min(0), [20, 10])
    np.testing.assert_allclose(poly.max(0), [49, 39])
    assert silhouette_polygons(np.zeros((5, 5), bool)).shape == (0, 2)
    with pytest.raises(ValueError, match="differ in shape"):
        silhouette(img, bg[:10])


def _cube_views():
    # a 4 cm cube at the origin seen by six cameras along the axes, 0.5 m away
    from graspsense.perception.dataset.runs import CameraModel
    from graspsense.sim.camera import look_at

    cam = CameraModel.from_fov(20, 200, 200)
    eyes = 0.5 * np.vstack([np.eye(3), -np.eye(3)])
    poses = [look_at(e, [0, 0, 0], up=(0, 0, 1) if abs(e[2]) < 0.1 else (0, 1, 0))
             for e in eyes]
    corners = np.array([[x, y, z] for x in (-0.02, 0.02) for y in (-0.02, 0.02)
                        for z in (-0.02, 0.02)])
    masks = []
    import cv2

    for X in poses:
        Xc = np.linalg.inv(X)
        px = cam.project(corners @ Xc[:3, :3].T + Xc[:3, 3])
        hull = cv2.convexHull(px.astype(np.float32))
        m = np.zeros((200, 200), np.uint8)
        cv2.fillPoly(m, [np.round(hull).astype(np.int32)], 1)
        masks.append(m.astype(bool))
    return cam, poses, masks


def test_visual_hull_of_a_cube_from_its_six_sides():
    # seen square-on from every face, the hull is the cube (up to a voxel and perspective:
    # the far edge of each silhouette is the near face's, so the hull is slightly larger)
    cam, poses, masks = _cube_views()
    hull = visual_hull(cam.K, poses, masks, [-0.03] * 3, [0.03] * 3, voxel=0.001)
    pts = hull.centres()
    assert np.all(np.abs(pts) <= 0.0231)
    inner = np.array([[x, y, z] for x in (-0.019, 0.019) for y in (-0.019, 0.019)
                      for z in (-0.019, 0.019)])
    assert hull.contains(inner).all()
    vol = hull.occupied.sum() * 1e-9
    assert 0.04**3 <= vol <= 0.046**3
    surf = hull_surface_points(hull)
    assert 0 < len(surf) < hull.occupied.sum()
    with pytest.raises(ValueError, match="too large"):
        visual_hull(cam.K, poses, masks, [-1] * 3, [1] * 3, voxel=1e-4)


def test_on_a_rendered_run(tmp_path):
    from scipy.spatial import cKDTree

    from graspsense.modeling.base.geometry import sample_surface
    from graspsense.perception.dataset.runs import read_background, read_frames, read_ground_truth
    from graspsense.sim.record import render_run

    render_run("lshape", tmp_path / "r", views=12, size=(320, 240), seed=1)
    cam, frames = read_frames(tmp_path / "r")
    gt = read_ground_truth(tmp_path / "r")
    masks = [silhouette(f.image, read_background(tmp_path / "r", f.index)) for f in frames]
    for k, m in enumerate(masks):
        g = gt["mask"](k)
        assert (m & g).sum() / (m | g).sum() > 0.99
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    lo, hi = tris.reshape(-1, 3).min(0) - 0.02, tris.reshape(-1, 3).max(0) + 0.02
    lo[2] = 0.0
    hull = visual_hull(cam.K, [f.X_WC for f in frames], masks, lo, hi, voxel=0.002)
    truth = sample_surface(tris, 5000, np.random.default_rng(0))
    d, _ = cKDTree(hull.centres()).query(truth)
    assert np.mean(d <= 0.002) > 0.99  # the object lies inside every cone
