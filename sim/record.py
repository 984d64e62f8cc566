"""Recording: render an object from a camera path into a run directory.

:func:`render_run` builds the workcell (a grey table top at z = 0 and the object on it,
turned about z by a seeded yaw), renders every view with the CPU renderer, and writes
frames, ``frames.json``, ``transforms.json``, the ground truth (mesh, pose, metric depth,
masks), ``run.json`` and a contact sheet of the frames with the camera path, through the
atomic :class:`perception.dataset.runs.RunWriter`. Optional surface markings paint stripes on the
object (a texture), so that perception meets markings beside creases.
"""

from __future__ import annotations

import platform
import tempfile
from pathlib import Path

import numpy as np

from graspsense.perception.dataset.runs import CameraModel, Frame, RunManifest, RunWriter
from graspsense.sim.camera import orbit, render
from graspsense.sim.engine import SETTINGS, Session
from graspsense.sim.objects import make_object, spawn, spawn_table

__all__ = ["render_run", "orbit_centre", "stripe_texture", "contact_sheet"]


def orbit_centre(triangles) -> np.ndarray:
    """Where :func:`render_run`'s orbit aims (world, m): above the table's centre at half
    the object's height (its triangles (k, 3, 3) as it rests, m)."""
    return np.array([0.0, 0.0, float(np.ptp(np.asarray(triangles)[..., 2])) / 2])


def stripe_texture(session, path: Path, stripes: int = 6) -> int:
    """A white texture with dark vertical stripes; returns its pybullet texture id."""
    import cv2

    img = np.full((256, 256, 3), 235, np.uint8)
    w = 256 // (2 * stripes)
    for k in range(stripes):
        img[:, 2 * k * w: (2 * k + 1) * w] = (40, 40, 150)
    cv2.imwrite(str(path), img)
    return session.call("loadTexture", str(path))


def contact_sheet(frames, poses, center, path, cols: int = 6) -> Path:
    """Thumbnails of the frames and a top view of the camera path, as one PNG."""
    from graspsense.modeling.base.plots import pyplot, save_png

    plt = pyplot()
    n = len(frames)
    rows = int(np.ceil(n / cols))
    fig = plt.figure(figsize=(2.2 * cols + 4, 1.8 * rows + 0.5))
    gs = fig.add_gridspec(rows, cols + 2)
    for k, img in enumerate(frames):
        ax = fig.add_subplot(gs[k // cols, k % cols])
        ax.imshow(img)
        ax.set_title(f"{k}", fontsize=7)
        ax.axis("off")
    ax = fig.add_subplot(gs[:, cols:])
    eye = np.array([X[:3, 3] for X in poses])
    ax.plot(eye[:, 0], eye[:, 1], "o-", ms=3, lw=0.8)
    for k, X in enumerate(poses):
        z = X[:3, 2]
        ax.arrow(X[0, 3], X[1, 3], 0.03 * z[0], 0.03 * z[1], head_width=0.006, color="C3")
        ax.text(X[0, 3], X[1, 3], str(k), fontsize=6)
    ax.plot(center[0], center[1], "k+")
    ax.set_aspect("equal")
    ax.set_title("camera path (top view)", fontsize=8)
    return save_png(fig, path, dpi=80)


def _survey(s, body, verts_W, touches: int, height: float, rng, mode, noise) -> list:
    """``touches`` seeded probes: rays from random directions above the table toward
    random points near the object's vertices ``verts_W`` (n, 3), m, world frame."""
    from graspsense.sim.probe import probe

    recorded = []
    for k in range(touches):
        target = verts_W[rng.integers(len(verts_W))] * 0.8 + [0, 0, 0.2 * height]
        d = rng.normal(size=3)
        d[2] = abs(d[2]) + 0.2
        d /= np.linalg.norm(d)
        recorded.append(probe(s, body, target + 0.3 * d, target, mode=mode, noise=noise,
                              rng=rng, t=float(k), reason="survey"))
    return recorded


def render_run(obj: str, out, views: int = 12, radius: float = 0.35, elevations=(25.0,),
               size=(640, 480), fov: float = 45.0, markings: bool = False, seed: int = 0,
               poses=None, progress=None, touches: int = 0, probe_mode: str = "contact",
               probe_noise=None, force: bool = False, inside: bool = False) -> dict:
    """Render ``obj`` from an orbit (or the given poses) into the run directory ``out``,
    and record ``touches`` seeded probes (rays from random directions above the table
    toward random points of the object) into ``touches.jsonl``.

    ``out`` is built atomically by :class:`~graspsense.perception.dataset.runs.RunWriter`
    (an earlier render there is replaced only with ``force``, anything else there is
    refused), or written straight into when ``inside`` (an empty folder an enclosing
    atomic build owns).

    Returns
    -------
    dict
        Summary: frames, object, seed, camera, time per frame.
    """
    import time

    spec = make_object(obj)
    cam = CameraModel.from_fov(fov, int(size[0]), int(size[1]))
    rng = np.random.default_rng(seed)
    yaw = float(rng.uniform(-np.pi, np.pi))
    X_WO = np.eye(4)
    X_WO[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    center = orbit_centre(spec.triangles)
    X_all = np.asarray(poses) if poses is not None else orbit(center, radius, views,
                                                              elevations)
    # a camera inside the object would see nothing but its inside
    verts = spec.triangles.reshape(-1, 3) @ X_WO[:3, :3].T
    lo, hi = verts.min(0), verts.max(0)
    for k, X in enumerate(X_all):
        e = X[:3, 3]
        if np.all(e >= lo - 1e-9) and np.all(e <= hi + 1e-9):
            raise ValueError(f"camera {k} at {np.round(e, 3).tolist()} is inside the object")
    times = []
    with (Session() as s, RunWriter(out, force=force, inside=inside) as w,
          tempfile.TemporaryDirectory() as tmpd):
        spawn_table(s)
        tex = stripe_texture(s, Path(tmpd) / "stripes.png") if markings else None
        body = spawn(s, spec, X_WO, fixed=True, texture=tex)
        images = []
        for k, X in enumerate(X_all):
            t0 = time.perf_counter()
            r = render(s, cam, X)
            times.append(time.perf_counter() - t0)
            w.add_frame(cam, Frame(k, r.rgb, X, float(k)), depth=r.depth, mask=r.mask(body))
            images.append(r.rgb)
            if progress:
                progress(f"render: frame {k + 1}/{len(X_all)}")
        if touches:
            w.write_touches(_survey(s, body, spec.triangles.reshape(-1, 3) @ X_WO[:3, :3].T,
                                    int(touches), 2 * center[2],  # the height
                                    rng, probe_mode, probe_noise))
        # the known background: every view again without the object
        s.call("removeBody", body)
        for k, X in enumerate(X_all):
            w.add_background(k, render(s, cam, X).rgb)
        w.write_ground_truth(spec.triangles, X_WO)
        contact_sheet(images, X_all, center, w.path / "figures" / "contact_sheet.png")
        summary = {"object": obj, "object_extent_m": spec.extent_m.tolist(), "seed": seed,
                   "frames": len(X_all), "touches": int(touches),
                   "size": [cam.width, cam.height], "fov_deg": fov, "markings": markings,
                   "render_s_per_frame": float(np.median(times))}
        from importlib.metadata import version

        w.write_manifest(RunManifest(obj, seed, {
            "views": views, "radius": radius, "elevations": list(elevations),
            "size": list(size), "fov": fov, "markings": markings, "sim": SETTINGS},
            {"python": platform.python_version(), "numpy": np.__version__,
             "pybullet": version("pybullet")},
            {"render_s_per_frame": summary["render_s_per_frame"]}))
    summary["out"] = str(out)
    if w.built is not None:
        summary["previous"] = None if w.built.previous is None else str(w.built.previous)
        summary["removed"] = [str(p) for p in w.built.removed]
    return summary
