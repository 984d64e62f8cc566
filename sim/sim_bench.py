"""``graspsense bench sim``: render time per frame and probes per second.

Rendering: the L-shape prism on the table, 8 orbit views, at 320 x 240 and 640 x 480
(median per frame, CPU renderer). Probing: 200 rays at random points of the object from
outside, in both modes (probes per second). Trials: a force-closure grasp of the cube,
seconds of wall time per physics trial (palm placement and IK included).
"""

from __future__ import annotations

import time

import numpy as np

from perception.runs import CameraModel

from .camera import orbit, render
from .engine import Session
from .objects import make_object, spawn
from .probe import probe

__all__ = ["bench_sim"]


def bench_sim(progress=None) -> dict:
    out = {"benchmark": "sim", "render": [], "probe": []}
    spec = make_object("lshape")
    with Session() as s:
        body = spawn(s, spec, fixed=True)
        poses = orbit([0, 0, 0.03], 0.35, 8, (25,))
        for w, h in ((320, 240), (640, 480)):
            cam = CameraModel.from_fov(45, w, h)
            render(s, cam, poses[0])  # warm-up
            t = []
            for X in poses:
                t0 = time.perf_counter()
                render(s, cam, X)
                t.append(time.perf_counter() - t0)
            out["render"].append({"size": [w, h], "s_per_frame": float(np.median(t))})
            if progress:
                progress(f"bench sim: render {w}x{h}: {np.median(t) * 1e3:.1f} ms/frame")
        rng = np.random.default_rng(0)
        targets = spec.triangles.reshape(-1, 3)[rng.integers(0, spec.triangles.size // 3, 200)]
        targets = targets * 0.9 + [0, 0, 0.003]
        dirs = rng.normal(size=(200, 3))
        dirs[:, 2] = np.abs(dirs[:, 2])
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        for mode in ("ray", "contact"):
            n = 200 if mode == "ray" else 40
            hits = 0
            t0 = time.perf_counter()
            for k in range(n):
                r = probe(s, body, targets[k] + 0.3 * dirs[k], targets[k], mode=mode)
                hits += int(r.hit)
            dt = time.perf_counter() - t0
            out["probe"].append({"mode": mode, "probes": n, "hits": hits,
                                 "probes_per_s": n / dt})
            if progress:
                progress(f"bench sim: probe {mode}: {n / dt:.0f} probes/s")
    from .trial import run_trial

    p = np.array([[0.03, 0, 0.03], [-0.03, 0.012, 0.03], [-0.03, -0.012, 0.03]])
    n = np.array([[-1.0, 0, 0], [1, 0, 0], [1, 0, 0]])
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = run_trial("cube", p, n)
        walls.append(time.perf_counter() - t0)
    out["trial"] = {"object": "cube", "trials": 3, "held": bool(r.held),
                    "s_per_trial": float(np.median(walls)), "simulated_s": r.sim_time_s}
    if progress:
        progress(f"bench sim: trial: {np.median(walls):.2f} s per trial")
    return out
