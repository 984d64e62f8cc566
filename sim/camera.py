"""Cameras on a known path, and the renderer (pybullet's CPU TinyRenderer).

Poses are ``X_WC`` with OpenCV camera axes (x right, y down, z forward). pybullet wants an
OpenGL view matrix (camera looking along -z, y up) and projection matrix; both are built
here from ``X_WC`` and ``K``, so that the rendered image is exactly the pinhole image of
``K`` (checked by projecting the true mesh onto the rendered mask). Depth comes back as
metric z-depth along the optical axis (m); the mask is the object's segmentation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import read_json
from graspsense.perception.dataset.runs import CameraModel, check_pose

__all__ = ["look_at", "orbit", "poses_from_file", "Render", "render", "NEAR", "FAR"]

NEAR, FAR = 0.01, 5.0


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``X_WC`` of a camera at ``eye`` looking at ``target`` (OpenCV axes)."""
    eye = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye
    n = np.linalg.norm(z)
    if n < 1e-12:
        raise ValueError("camera position coincides with its target")
    z /= n
    up = np.asarray(up, dtype=np.float64)
    if abs(z @ up) > 1 - 1e-9:  # looking straight up or down
        up = np.array([0.0, 1.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    X = np.eye(4)
    X[:3, 0], X[:3, 1], X[:3, 2], X[:3, 3] = x, y, z, eye
    return X


def orbit(center, radius: float, views: int, elevations_deg=(20.0,), start_deg: float = 0.0):
    """Camera poses (k, 4, 4) on circles around ``center``: ``views`` per elevation."""
    if views < 1 or not radius > 0:
        raise ValueError(f"an orbit needs views >= 1 and radius > 0, got {views}, {radius}")
    c = np.asarray(center, dtype=np.float64)
    out = []
    for el in elevations_deg:
        e = np.radians(el)
        for k in range(int(views)):
            a = np.radians(start_deg) + 2 * np.pi * k / views
            eye = c + radius * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
            out.append(look_at(eye, c))
    return np.array(out)


def poses_from_file(path) -> np.ndarray:
    """Camera poses from ``{"poses": [4x4, ...]}`` or ``{"poses": [{"eye", "target"}]}``."""
    from graspsense.modeling.base.checks import check_array
    from graspsense.modeling.base.limits import OPTIONS

    path = Path(path)
    d = read_json(path, "poses")
    if not isinstance(d, dict) or not isinstance(d.get("poses"), list) or not d["poses"]:
        raise ValueError(f'poses file {path} needs a non-empty "poses" list')
    if len(d["poses"]) > OPTIONS["views"][1]:
        raise ValueError(f"poses file {path}: {len(d['poses'])} poses, more than the "
                         f"{OPTIONS['views'][1]} views allowed (graspsense.modeling.base.limits)")
    out = []
    for k, item in enumerate(d["poses"]):
        where = f"{path}: poses[{k}]"
        if isinstance(item, dict):
            if "eye" not in item or "target" not in item:
                raise ValueError(f"{where}: needs 'eye' and 'target'")
            eye = check_array(item["eye"], f"{where}.eye (3 numbers, m)", (3,))
            target = check_array(item["target"], f"{where}.target (3 numbers, m)", (3,))
            if max(np.abs(eye).max(), np.abs(target).max()) > 100:
                raise ValueError(f"{where}: eye and target must lie within 100 m of the "
                                 "workcell")
            try:
                out.append(look_at(eye, target))
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from exc
        else:
            out.append(check_pose(item, where))
    return np.array(out)


def _gl_matrices(cam: CameraModel, X_WC: np.ndarray):
    X_gl = X_WC @ np.diag([1.0, -1.0, -1.0, 1.0])
    view = np.linalg.inv(X_gl)
    K, W, H = cam.K, cam.width, cam.height
    n, f = NEAR, FAR
    # TinyRenderer samples pixel (x, y) at whole screen coordinates counted from the
    # bottom row, i.e. at (x, y + 1) from the top: OpenCV's whole-pixel centres need cy + 1
    # (measured: with this, depth at a pixel is the depth along that pixel's K ray)
    cx, cy = K[0, 2], K[1, 2] + 1.0
    P = np.array([
        [2 * K[0, 0] / W, 0, 1 - 2 * cx / W, 0],
        [0, 2 * K[1, 1] / H, 2 * cy / H - 1, 0],
        [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
        [0, 0, -1, 0]])
    return view.T.reshape(-1).tolist(), P.T.reshape(-1).tolist()


@dataclass
class Render:
    """One rendered view.

    Attributes
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    depth : ndarray, shape (H, W), float64
        Metric z-depth (m); ``FAR`` where nothing is hit.
    segmentation : ndarray, shape (H, W), int
        Body id per pixel (-1 for background).
    """

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray

    def mask(self, body: int) -> np.ndarray:
        return self.segmentation == body


def render(session, cam: CameraModel, X_WC, light_dir=(0.4, -0.3, 1.0)) -> Render:
    """Render RGB, metric depth and segmentation with the CPU renderer."""
    X = check_pose(X_WC, "X_WC")
    view, proj = _gl_matrices(cam, X)
    _, _, rgba, zbuf, seg = session.call(
        "getCameraImage", cam.width, cam.height, viewMatrix=view, projectionMatrix=proj,
        renderer=session.p.ER_TINY_RENDERER, lightDirection=list(light_dir), shadow=0)
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)
    zb = np.asarray(zbuf, dtype=np.float64).reshape(cam.height, cam.width)
    depth = FAR * NEAR / (FAR - (FAR - NEAR) * zb)
    seg = np.asarray(seg, dtype=np.int64).reshape(cam.height, cam.width)
    return Render(np.ascontiguousarray(rgba[..., :3]), depth, seg)
