"""The agent's worlds: the live pybullet workcell and a recorded run (replay), and
perception of a run into the agent's observation (the patch model and visual cones).

This module and :mod:`graspsense.planning.loop.explore` are where the closed loop imports
the simulator and perception; the agent itself sees patch models, touches and trial
results only.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from graspsense.planning.loop.agent import Divergence, Observation
from graspsense.planning.loop.recorder import same_numbers

__all__ = ["perceive_model", "framed_poses", "nbv_poses", "NBV_ELEVATIONS", "LiveWorld",
           "RecordedWorld"]

#: The candidate next-best views' elevations (degrees): 12 azimuths on each circle.
NBV_ELEVATIONS = (5.0, 15.0, 30.0, 45.0, 60.0, 75.0)

def perceive_model(run_dir, progress=None, hole_fill: bool = True, contours: bool = True):
    """Perceive a run (:func:`perception.pipeline.perceive`) and return ``(Observation,
    result)``: the patch model (world frame) with the visual cones, and perception's full
    result. The model is perception's fusion of vision with the visual hull
    (:mod:`perception.hull.fuse`), with the contour generators' strips when ``contours``;
    with ``hole_fill`` False, or without a hull, vision's patches alone."""
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.touch import VisualCones
    from graspsense.perception.hull.silhouettes import silhouette_polygons
    from graspsense.perception.pipeline import perceive

    t0 = time.perf_counter()
    res = perceive(run_dir, progress=progress, contours=contours)
    fused = res.model if hole_fill else None
    mesh = fused if fused is not None else res.patches
    model = None
    if mesh is not None and len(mesh):
        prov = np.where(fused.from_hull, 2, 0) if fused is not None else 0
        model = PatchModel(mesh.triangles, mesh.uncertainty, mesh.normals, provenance=prov)
    from_hull = int(fused.from_hull.sum()) if fused is not None else 0
    from_contours = int(fused.from_contours.sum()) if fused is not None else 0
    cones = None
    if res.masks:
        polys = [silhouette_polygons(m) for m in res.masks]
        if all(len(p) >= 3 for p in polys):
            cones = VisualCones(res.camera.K, np.array([f.X_WC for f in res.frames]), polys)
    info = {"frames": len(res.frames), "lines3d": len(res.lines),
            "faces": 0 if res.patches is None else len(res.patches.faces),
            "vision_patches": 0 if model is None else len(model) - from_hull - from_contours,
            "contour_patches": from_contours,
            "hull_patches": from_hull,
            "vision_dropped": 0 if fused is None else fused.vision_dropped,
            "warnings": res.warnings,
            "timings": dict(res.timings, total_s=time.perf_counter() - t0)}
    if progress:
        progress(f"model: {info['vision_patches']} vision patches, {from_contours} from the "
                 f"contour generators, {from_hull} from the hull")
    return Observation(model, cones, info), res


def framed_poses(obj: str, views: int, elevations=(25.0,), size=(640, 480),
                 fov: float = 45.0, seed: int = 0, fill: float = 0.5, tries: int = 3):
    """A camera path that frames ``obj`` (active vision, :mod:`perception.hull.framing`).

    A first look of nine views, eight 45 degrees apart on the default orbit (0.35 m out at
    the first elevation, aimed 4 cm above the table's centre; four would leave the hull
    the object's bounding box along their axes) and one from 75 degrees up (it bounds the
    top, which views from low elevations leave a roof over), is rendered and framed, and
    the orbit of ``views`` per elevation placed at the radius and centre the framing
    gives.
    A look whose silhouettes the frame's border cut is taken again from twice as far
    (``tries`` looks at most).

    Returns
    -------
    poses : ndarray, shape (views * len(elevations), 4, 4)
        ``X_WC`` of the framed orbit.
    framing : Framing
        What the last look said.
    """
    import tempfile

    from graspsense.perception.dataset.runs import read_background, read_frames
    from graspsense.perception.hull.framing import frame_object
    from graspsense.perception.hull.silhouettes import silhouette
    from graspsense.sim.camera import orbit
    from graspsense.sim.record import render_run

    dist = 0.35
    for _ in range(max(int(tries), 1)):
        look_poses = np.concatenate([orbit([0.0, 0.0, 0.04], dist, 8, elevations[:1]),
                                     orbit([0.0, 0.0, 0.04], dist, 1, (75.0,), 45.0)])
        with tempfile.TemporaryDirectory() as tmp:
            look = Path(tmp) / "look"
            render_run(obj, look, poses=look_poses, size=size, fov=fov, seed=seed)
            cam, frames = read_frames(look)
            masks = [silhouette(f.image, read_background(look, f.index)) for f in frames]
        framing = frame_object(cam.K, [f.X_WC for f in frames], masks, fill)
        if not framing.cut:
            break
        dist *= 2
    return orbit(framing.centre_W, framing.radius, views, elevations), framing


def nbv_poses(obj: str, views: int, extra: int, elevations=(25.0,), size=(640, 480),
              fov: float = 45.0, seed: int = 0, radius: float = 0.35,
              markings: bool = False, progress=None):
    """A camera path of ``views`` per elevation whose last ``extra`` views are next-best
    views (:mod:`perception.hull.views`), against the fixed orbit at the same budget.

    The first ``views x len(elevations) - extra`` views are the default orbit (as
    ``sim render`` places it, ``radius`` out), shared evenly over the circles; they are
    rendered and perceived, and the ``extra`` views whose silhouettes would bound the
    model's uncertain volume most are chosen from candidates at the same distance: 12
    azimuths on each of the :data:`NBV_ELEVATIONS` circles, offset by 15 degrees, none
    within 10 degrees of a first view. The chosen views follow the first in order of
    elevation and azimuth, so that neighbours in the sequence are neighbours in space.
    The first views are rendered as the path will be (``size``, ``fov``, ``seed``,
    ``markings``).

    Returns
    -------
    poses : ndarray, shape (views * len(elevations), 4, 4)
        ``X_WC`` of the path.
    choice : ViewChoice
        What was chosen, and the predicted uncertain volume before and after.
    """
    import tempfile

    from graspsense.perception.hull.views import next_best_views
    from graspsense.perception.pipeline import perceive
    from graspsense.sim.camera import orbit
    from graspsense.sim.objects import make_object
    from graspsense.sim.record import orbit_centre, render_run

    total = int(views) * len(elevations)
    if int(extra) != extra or not 1 <= extra < total or (total - extra) % len(elevations):
        raise ValueError(f"next-best views: expected a whole number from 1 to {total - 1} "
                         f"that leaves the first views shared evenly over "
                         f"{len(elevations)} circle(s), got {extra}")
    centre = orbit_centre(make_object(obj).triangles)  # where render_run aims
    base = orbit(centre, radius, (total - extra) // len(elevations), elevations)
    cand = orbit(centre, radius, 12, NBV_ELEVATIONS, start_deg=15.0)
    u_base = base[:, :3, 3] - centre
    u_cand = cand[:, :3, 3] - centre
    cos = (u_cand / np.linalg.norm(u_cand, axis=1, keepdims=True)) @ (
        u_base / np.linalg.norm(u_base, axis=1, keepdims=True)).T
    cand = cand[cos.max(axis=1) < np.cos(np.radians(10.0))]
    with tempfile.TemporaryDirectory() as tmp:
        first = Path(tmp) / "first"
        render_run(obj, first, poses=base, size=size, fov=fov, seed=seed,
                   markings=markings)
        res = perceive(first)
    if res.model is None:
        raise ValueError(f"next-best views: the first {len(base)} views of {obj} gave no "
                         "visual hull to choose by")
    choice = next_best_views(res.hull, res.model.triangles, res.model.uncertainty,
                             cand[:, :3, 3], int(extra))
    picked = cand[choice.chosen]
    rel = picked[:, :3, 3] - centre
    el = np.round(np.degrees(np.arcsin(rel[:, 2] / np.linalg.norm(rel, axis=1))), 3)
    az = np.arctan2(rel[:, 1], rel[:, 0]) % (2 * np.pi)
    if progress:
        progress(f"next-best views of {obj}: {len(picked)} views, predicted uncertain "
                 f"volume {choice.volume_before_m3 * 1e6:.2f} -> "
                 f"{choice.volume_after_m3 * 1e6:.2f} cm^3")
    return np.concatenate([base, picked[np.lexsort((az, el))]]), choice


class LiveWorld:
    """The pybullet workcell as the agent's world: renders the camera path into
    ``run_dir``, probes the (fixed) object with the tactile probe, runs the physics trial
    (module :mod:`sim.trial`) at the pose the object was rendered in."""

    def __init__(self, obj: str, run_dir: Path, views: int = 12, seed: int = 0,
                 size=(640, 480), probe_mode: str = "contact", probe_noise=None,
                 progress=None, probe_reach: float = 0.5, frame: float | None = None,
                 contours: bool = True):
        from graspsense.sim.objects import make_object

        self.frame, self.framing = frame, None
        self.contours = bool(contours)

        self.obj, self.spec = obj, make_object(obj)
        self.run_dir, self.views, self.seed, self.size = Path(run_dir), views, seed, size
        self.probe_mode, self.reach = probe_mode, float(probe_reach)
        from graspsense.sim.probe import ProbeNoise

        self.noise = probe_noise or ProbeNoise(2e-4, np.radians(1.0), 0.02)
        self.rng = np.random.default_rng(seed + 104729)
        self.progress = progress
        self._session = None
        self.X_WO = None
        self.render_s = 0.0
        self.last_trial = None  # sim.trial.TrialResult of the last trial, for its figure

    def sense(self) -> Observation:
        from graspsense.sim.record import render_run

        t0 = time.perf_counter()
        poses = None
        if self.frame is not None:
            poses, self.framing = framed_poses(self.obj, self.views, size=self.size,
                                               seed=self.seed, fill=self.frame)
        render_run(self.obj, self.run_dir, views=self.views, size=self.size, seed=self.seed,
                   progress=self.progress, inside=True, poses=poses)
        self.render_s = time.perf_counter() - t0
        from graspsense.perception.dataset.runs import read_pose

        self.X_WO = read_pose(self.run_dir)
        obs, self.perception = perceive_model(self.run_dir, self.progress,
                                              contours=self.contours)
        obs.info["render_s"] = self.render_s
        if self.framing is not None:
            obs.info["framing"] = self.framing.to_json()
        return obs

    def framing_json(self) -> dict | None:
        """The framing the camera path was placed by, for the run's manifest (None for
        the fixed orbit)."""
        return None if self.framing is None else self.framing.to_json()

    def _open(self):
        if self._session is None:
            from graspsense.sim.engine import Session
            from graspsense.sim.objects import spawn, spawn_table

            self._session = Session()
            spawn_table(self._session)
            self._body = spawn(self._session, self.spec, self.X_WO, fixed=True)
        return self._session

    def probe(self, k, origin, toward, reason):
        from graspsense.sim.probe import probe

        s = self._open()
        return probe(s, self._body, origin, toward, mode=self.probe_mode, reach=self.reach,
                     noise=self.noise, rng=self.rng, t=float(k), reason=reason)

    def execute(self, k, points_W, normals_in_W, X_WH, assignment, next_touch=0,
                joints=None):
        from graspsense.perception.dataset.touches import Touch
        from graspsense.sim.trial import UnreachableGrasp, run_trial

        X_OW = np.linalg.inv(self.X_WO)
        p_O = points_W @ X_OW[:3, :3].T + X_OW[:3, 3]
        n_O = normals_in_W @ X_OW[:3, :3].T
        try:
            res = run_trial(self.spec, p_O, n_O, X_WO=self.X_WO,
                            palm=(X_OW @ np.asarray(X_WH), assignment, joints))
        except UnreachableGrasp as exc:
            return {"held": False, "sent": False, "reason": str(exc)}, []
        self.last_trial = res
        trial = dict(res.to_json(), sent=True)
        touches = []
        for c in res.contacts:
            # where the finger touched the object, at the pose the model has it in (the
            # squeeze may have shifted the object; the workcell tracks its pose)
            p = self.X_WO[:3, :3] @ np.asarray(c["point_O"]) + self.X_WO[:3, 3]
            n = self.X_WO[:3, :3] @ np.asarray(c["normal_O"])
            touches.append(Touch(float(k), p + 0.02 * n, -n, True, p, n, c["force_N"],
                                 f"grasp: finger {c['finger']} (trial {k})"))
        return trial, touches

    def close(self):
        if self._session is not None:
            self._session.close()
            self._session = None


def _recorded_trials(path: Path) -> list:
    """A recorded run's trials (``trial.json``'s ``trials``), each field of each trial
    checked (:func:`_check_trial`); ``[]`` without the file."""
    from graspsense.modeling.base.files import read_json

    if not path.exists():
        return []
    d = read_json(path, "trial")
    if not isinstance(d, dict) or not isinstance(d.get("trials", []), list):
        raise ValueError(f"trial file {path}: expected an object with a 'trials' list")
    trials = d.get("trials", [])
    from graspsense.modeling.base.checks import check_bool
    from graspsense.modeling.base.limits import OPTIONS

    check_bool(d.get("held", False), f"trial file {path}: field 'held'")
    if len(trials) > OPTIONS["trials"][1]:
        raise ValueError(f"trial file {path}: {len(trials)} trials, more than a run makes "
                         f"({OPTIONS['trials'][1]}, graspsense.modeling.base.limits)")
    for k, t in enumerate(trials):
        _check_trial(t, f"trial file {path}: trials[{k}]")
    return trials


#: a trial record's numbers (sim.trial.TrialResult.to_json, and what the loop adds)
_TRIAL_NUMBERS = ("max_displacement_m", "max_rotation_deg", "ik_residual_m", "sim_time_s",
                  "wall_time_s")


def _check_trial(t, where: str) -> None:
    """One recorded trial: ``held`` a bool, its numbers finite, ``X_WH`` a pose,
    ``assignment`` whole numbers, ``contacts`` and ``phases`` lists of objects with
    3-vectors and numbers where the trial writes them."""
    from graspsense.modeling.base.checks import check_array, check_bool, check_int, check_number

    if not isinstance(t, dict):
        raise ValueError(f"{where}: expected an object, got {type(t).__name__}")
    check_bool(t.get("held", False), f"{where}.held")
    check_int(t.get("grasp_contacts", 0), f"{where}.grasp_contacts", 0, 64)
    if t.get("grasp_points_W") is not None:
        check_array(t["grasp_points_W"], f"{where}.grasp_points_W", (None, 3))
    for key in _TRIAL_NUMBERS:
        if t.get(key) is not None:
            check_number(t[key], f"{where}.{key}")
    if t.get("X_WH") is not None:
        check_array(t["X_WH"], f"{where}.X_WH", (4, 4))
    if t.get("assignment") is not None:
        if not isinstance(t["assignment"], list):
            raise ValueError(f"{where}.assignment: expected a list of whole numbers")
        for j, a in enumerate(t["assignment"]):
            check_int(a, f"{where}.assignment[{j}]", -1, 64)
    for name in ("contacts", "phases"):
        items = t.get(name, [])
        if not isinstance(items, list):
            raise ValueError(f"{where}.{name}: expected a list, got {type(items).__name__}")
        for j, c in enumerate(items):
            w = f"{where}.{name}[{j}]"
            if not isinstance(c, dict):
                raise ValueError(f"{w}: expected an object, got {type(c).__name__}")
            for key, v in c.items():
                if key.endswith(("_W", "_O")):
                    if np.abs(check_array(v, f"{w}.{key}", (3,))).max() > 1e3:
                        raise ValueError(f"{w}.{key}: expected coordinates within 1 km")
                elif key == "phase":
                    if not isinstance(v, str):
                        raise ValueError(f"{w}.phase: expected a string")
                elif key not in ("finger", "link"):
                    check_number(v, f"{w}.{key}")
                else:
                    check_int(v, f"{w}.{key}", -1, 10**6)


class RecordedWorld:
    """A recorded run as the agent's world, without pybullet: the frames are perceived
    again, each touch the agent asks for is checked against the recorded request and
    answered with the recorded datum, each trial with the recorded result."""

    def __init__(self, run_dir: Path, progress=None, contours: bool = True):
        from graspsense.perception.dataset.touches import read_touches

        self.run_dir = Path(run_dir)
        self.progress = progress
        self.contours = bool(contours)
        path = self.run_dir / "touches.jsonl"
        self.touches = read_touches(path) if path.exists() else []
        self.trials = _recorded_trials(self.run_dir / "trial.json")

    def sense(self) -> Observation:
        obs, self.perception = perceive_model(self.run_dir, self.progress,
                                              contours=self.contours)
        return obs

    def probe(self, k, origin, toward, reason):
        if k >= len(self.touches):
            raise Divergence(f"touch {k}: the replay asks for a touch ({reason}) but the "
                             f"run recorded only {len(self.touches)}")
        rec = self.touches[k]
        d = np.asarray(toward, float) - np.asarray(origin, float)
        d /= np.linalg.norm(d)
        if rec.reason.startswith("grasp") or not (same_numbers(rec.origin, origin, 1e-6) and
                                                   same_numbers(rec.direction, d, 1e-6)):
            raise Divergence(
                f"touch {k}: the replay asks for a probe from {np.round(origin, 4).tolist()} "
                f"along {np.round(d, 4).tolist()} ({reason}); the run recorded "
                f"{'a grasp contact' if rec.reason.startswith('grasp') else 'one from'} "
                f"{np.round(rec.origin, 4).tolist()} along "
                f"{np.round(rec.direction, 4).tolist()} ({rec.reason})")
        return rec

    def execute(self, k, points_W, normals_in_W, X_WH, assignment, next_touch=0,
                joints=None):
        if k >= len(self.trials):
            raise Divergence(f"trial {k}: the replay executes a grasp the run never tried")
        trial = {kk: v for kk, v in self.trials[k].items()
                 if kk not in ("grasp_points_W", "grasp_contacts", "index")}
        rec_pts = self.trials[k].get("grasp_points_W")
        if rec_pts is not None and not same_numbers(rec_pts, points_W, 1e-6):
            raise Divergence(f"trial {k}: the replay's grasp {np.round(points_W, 4).tolist()}"
                             f" differs from the recorded {np.round(rec_pts, 4).tolist()}")
        n = int(self.trials[k].get("grasp_contacts", 0))
        got = self.touches[next_touch:next_touch + n]
        if len(got) != n or not all(t.reason.startswith("grasp") for t in got):
            raise Divergence(f"trial {k}: touches {next_touch}..{next_touch + n - 1} are "
                             "not the recorded grasp contacts")
        return trial, got

    def close(self):
        pass
