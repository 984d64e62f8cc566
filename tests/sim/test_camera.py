"""sim.camera: poses, projection agreement with the renderer, metric depth."""

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.perception.dataset.runs import CameraModel
from graspsense.sim.camera import look_at, orbit, poses_from_file, render
from graspsense.sim.engine import Session
from graspsense.sim.objects import make_object, spawn


def test_look_at_axes():
    X = look_at([1.0, 0, 0], [0, 0, 0])
    # looking along -x with z up: right is +y, down is -z (OpenCV axes)
    np.testing.assert_allclose(X[:3, 2], [-1, 0, 0])
    np.testing.assert_allclose(X[:3, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(X[:3, 1], [0, 0, -1], atol=1e-12)
    top = look_at([0, 0, 1.0], [0, 0, 0])
    assert np.linalg.det(top[:3, :3]) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="coincides"):
        look_at([0, 0, 0], [0, 0, 0])


def test_orbit_and_pose_files(tmp_path):
    X = orbit([0, 0, 0.03], 0.4, 6, (10, 40))
    assert X.shape == (12, 4, 4)
    np.testing.assert_allclose(np.linalg.norm(X[:, :3, 3] - [0, 0, 0.03], axis=1), 0.4)
    p = tmp_path / "poses.json"
    p.write_text('{"poses": [{"eye": [0.3, 0, 0.1], "target": [0, 0, 0]}]}')
    assert poses_from_file(p).shape == (1, 4, 4)
    p.write_text('{"poses": [[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]}')
    with pytest.raises(ValueError, match="not rigid"):
        poses_from_file(p)
    with pytest.raises(ValueError, match="cannot read poses file"):
        poses_from_file(tmp_path / "none.json")
    with pytest.raises(ValueError, match="radius > 0"):
        orbit([0, 0, 0], 0.0, 3)


def _projected_mask(tris, cam, X_WC):
    X_CW = np.linalg.inv(X_WC)
    pc = tris.reshape(-1, 3) @ X_CW[:3, :3].T + X_CW[:3, 3]
    px = cam.project(pc).reshape(-1, 3, 2)
    m = np.zeros((cam.height, cam.width), np.uint8)
    for tri in px:
        cv2.fillPoly(m, [np.round(tri * 8).astype(np.int32)], 1, shift=3)
    return m > 0


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["lshape", "cylinder", "ngon:6", "duck"])
def test_projected_mesh_reproduces_the_rendered_mask(obj):
    # the recorded K and X_WC must be the renderer's camera exactly: IoU > 0.97 per frame
    cam = CameraModel.from_fov(45, 640, 480)
    spec = make_object(obj)
    with Session() as s:
        body = spawn(s, spec, fixed=True)
        for X in orbit([0, 0, 0.03], 0.35, 4, (15, 50), start_deg=10):
            mask = render(s, cam, X).mask(body)
            proj = _projected_mask(spec.triangles, cam, X)
            iou = (mask & proj).sum() / (mask | proj).sum()
            assert iou > 0.97, (obj, iou)


def _ray_mesh(o, d, tris):
    """Nearest hit distance of one ray with triangles (Moller-Trumbore)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-15
    inv = 1 / np.where(ok, det, 1)
    s = o - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.min(np.where(hit, t, np.inf))


def test_depth_is_metric_z_depth_of_the_true_mesh():
    cam = CameraModel.from_fov(45, 320, 240)
    spec = make_object("lshape")
    X = orbit([0, 0, 0.03], 0.35, 1, (30,), start_deg=20)[0]
    with Session() as s:
        body = spawn(s, spec, fixed=True)
        r = render(s, cam, X)
    mask = r.mask(body)
    ys, xs = np.nonzero(mask)
    rng = np.random.default_rng(0)
    Kinv = np.linalg.inv(cam.K)
    errs = []
    for k in rng.choice(len(xs), 60, replace=False):
        ray_c = Kinv @ [xs[k], ys[k], 1.0]  # z component 1: distance t is z-depth
        d_w = X[:3, :3] @ ray_c
        t = _ray_mesh(X[:3, 3], d_w, spec.triangles)
        if np.isfinite(t):
            errs.append(abs(t - r.depth[ys[k], xs[k]]))
    assert len(errs) > 40
    # pixels at silhouettes can land on the other side of an edge: the median is tight
    assert np.median(errs) < 1e-4 and np.mean(np.array(errs) < 1e-3) > 0.9


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"poses": [{"eye": [0.3, 0, 0.2], "target": [0, 0, 0.03]},
                                   np.eye(4).tolist()]}))
def test_mutated_poses_files_give_poses_or_one_valueerror(tmp_path_factory, raw):
    survives(poses_from_file, tmp_path_factory.mktemp("p") / "poses.json", raw)
