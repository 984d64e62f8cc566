"""``graspsense bench sim``: render time per frame and probes per second.

Rendering: the L-shape prism on the table, 8 orbit views, at 320 x 240 and 640 x 480
(median per frame, CPU renderer). Probing: 200 rays at random points of the object from
outside, in both modes (probes per second). Trials: a force-closure grasp of the cube,
seconds of wall time per physics trial (palm placement and IK included), and the
hand-derived good and bad grasps of :data:`HAND_GRASPS` through the trial: how many held.
"""

from __future__ import annotations

import time

import numpy as np

from graspsense.perception.dataset.runs import CameraModel
from graspsense.sim.camera import orbit, render
from graspsense.sim.engine import Session
from graspsense.sim.objects import make_object, spawn
from graspsense.sim.probe import probe

__all__ = ["bench_sim", "HAND_GRASPS", "grasp_discrimination"]


def _faces(points, outward):
    return np.array(points, float), -np.array(outward, float)


def _ring(r, z, degrees):
    a = np.radians(degrees)
    p = np.c_[r * np.cos(a), r * np.sin(a), np.full(len(a), z)]
    return p, -np.c_[np.cos(a), np.sin(a), np.zeros(len(a))]


_AP = 0.05 * np.cos(np.pi / 6)  # apothem of the hexagonal prism
_HEX30 = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6), 0.0])
_HEXT = np.array([-np.sin(np.pi / 6), np.cos(np.pi / 6), 0.0])

#: Hand-derived grasps (object frame, base at z = 0; inward normals), "good" = force
#: closure with friction (opposing contacts, or three faces at 120 degrees), "bad" = every
#: finger on one side, or two on a face and the third on an adjacent face or the top.
HAND_GRASPS = [
    ("cube", "good", *_faces([[0.03, 0, 0.03], [-0.03, 0.012, 0.03], [-0.03, -0.012, 0.03]],
                             [[1, 0, 0], [-1, 0, 0], [-1, 0, 0]])),
    ("cube", "bad", *_faces([[0.03, -0.015, 0.03], [0.03, 0, 0.03], [0.03, 0.015, 0.03]],
                            [[1, 0, 0]] * 3)),
    ("cube", "bad", *_faces([[0.03, -0.012, 0.03], [0.03, 0.012, 0.03], [0, 0.03, 0.03]],
                            [[1, 0, 0], [1, 0, 0], [0, 1, 0]])),
    ("box:0.1,0.06,0.04", "good", *_faces([[0, 0.03, 0.02], [0.015, -0.03, 0.02],
                                           [-0.015, -0.03, 0.02]],
                                          [[0, 1, 0], [0, -1, 0], [0, -1, 0]])),
    ("box:0.1,0.06,0.04", "good", *_faces([[0.05, 0, 0.02], [-0.0289, 0.03, 0.02],
                                           [-0.0289, -0.03, 0.02]],
                                          [[1, 0, 0], [0, 1, 0], [0, -1, 0]])),
    ("box:0.1,0.06,0.04", "bad", *_faces([[-0.02, 0.03, 0.02], [0, 0.03, 0.02],
                                          [0.02, 0.03, 0.02]], [[0, 1, 0]] * 3)),
    ("box:0.1,0.06,0.04", "bad", *_faces([[0.015, 0.03, 0.02], [-0.015, 0.03, 0.02],
                                          [0, -0.03, 0.04]],
                                         [[0, 1, 0], [0, 1, 0], [0, 0, 1]])),
    ("square", "good", *_faces([[0.05, 0, 0.03], [-0.0289, 0.05, 0.03], [-0.0289, -0.05, 0.03]],
                               [[1, 0, 0], [0, 1, 0], [0, -1, 0]])),
    ("square", "bad", *_faces([[0.05, -0.02, 0.03], [0.05, 0, 0.03], [0.05, 0.02, 0.03]],
                              [[1, 0, 0]] * 3)),
    ("ngon:6", "good", *_ring(_AP, 0.03, [90, 210, 330])),
    ("ngon:6", "bad", np.array([_AP * _HEX30 + d * _HEXT + [0, 0, 0.03]
                                for d in (-0.015, 0, 0.015)]), np.tile(-_HEX30, (3, 1))),
    ("cylinder", "good", *_ring(0.04, 0.04, [0, 120, 240])),
    ("cylinder", "bad", *_ring(0.04, 0.04, [-20, 0, 20])),
]


def grasp_discrimination(progress=None) -> dict:
    """Run every hand-derived grasp through the physics trial; count what held."""
    from graspsense.sim.trial import UnreachableGrasp, run_trial

    rows = []
    for obj, kind, p, n in HAND_GRASPS:
        try:
            r = run_trial(obj, p, n)
            rows.append({"object": obj, "kind": kind, "held": r.held,
                         "max_displacement_m": r.max_displacement_m,
                         "max_rotation_deg": r.max_rotation_deg})
        except UnreachableGrasp as exc:
            rows.append({"object": obj, "kind": kind, "held": None, "error": str(exc)})
        if progress:
            progress(f"bench sim: trial {obj} {kind}: {rows[-1].get('held')}")
    good = [r for r in rows if r["kind"] == "good" and r["held"] is not None]
    bad = [r for r in rows if r["kind"] == "bad" and r["held"] is not None]
    return {"good_held": sum(r["held"] for r in good), "good_tried": len(good),
            "bad_held": sum(r["held"] for r in bad), "bad_tried": len(bad),
            "unreachable": sum(r["held"] is None for r in rows), "trials": rows}


def bench_sim(progress=None, discrimination: bool = True) -> dict:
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
    from graspsense.sim.trial import run_trial

    obj, _, p, n = HAND_GRASPS[3]  # the box: one finger against two on the long faces
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = run_trial(obj, p, n)
        walls.append(time.perf_counter() - t0)
    out["trial"] = {"object": obj, "trials": 3, "held": bool(r.held),
                    "s_per_trial": float(np.median(walls)), "simulated_s": r.sim_time_s}
    if progress:
        progress(f"bench sim: trial: {np.median(walls):.2f} s per trial")
    if discrimination:
        out["discrimination"] = grasp_discrimination(progress)
    return out
