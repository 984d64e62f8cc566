"""The closed loop's composition root: a live workcell and a recorded run as worlds of the
exploration agent (:mod:`planning.loop.agent`), the run directory, and replay (DESIGN.md
sections 2 and 10).

Besides :mod:`planning.cli`, this is the one module of ``planning`` that imports the
simulator and perception: it wires them to the agent, which sees only patch models,
touches and trial results.

A run directory (written under a temporary name and renamed when complete, so an
interrupted run leaves nothing half-written):

==========================  =============================================================
``run.json``                manifest: format, object, seed, configuration, versions,
                            summary metrics
``frames/``, ``frames.json`` the camera path's images and poses (``transforms.json``: NeRF)
``background/``             the empty workcell from the same poses (for silhouettes)
``touches.jsonl``           every probe and grasp contact in order, world frame, with the
                            reason it was asked for
``steps.jsonl``             the agent's step log (sense, plan rounds, touches, trials)
``model/``                  ``step_NNN.npz``: the patch model and the force model's
                            coefficients after each update (``step_000``: from vision);
                            ``patches_vision.npz``/``.obj``, ``lines3d.json``,
                            ``visual_hull.npz`` (perception)
``plan.jsonl``              every planning round's behaviour trace (``round`` per entry)
``trial.json``              the physics trials
``metrics.json``            reconstruction before/after touch, near the contacts, grasp
``ground_truth/``           object mesh and pose (only the evaluation reads it)
``figures/*.png``           contact sheet, perception, patches before/after with touches,
                            spectra, trace, grasp, wrench, trial
``report.html``             all of it on one page, viewable offline
==========================  =============================================================
"""

from __future__ import annotations

import json
import os
import re
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from graspsense.planning.loop.agent import AgentConfig, Divergence, Observation, explore_loop

__all__ = ["explore", "replay", "run_name", "perceive_model", "LiveWorld", "RecordedWorld",
           "RunRecorder", "RUN_FORMAT", "DEFAULT_OBJECT"]

RUN_FORMAT = "graspsense-run-2"
DEFAULT_OBJECT = "cube"
#: Relative and absolute tolerance of a replay's numbers against the recorded ones.
REPLAY_TOL = 1e-7


def run_name(obj: str, seed: int) -> str:
    """``<object>-<seed>`` with anything but letters, digits, ``.`` and ``_`` turned into
    ``-`` (``box:0.1,0.06,0.04`` -> ``box-0.1-0.06-0.04-0``)."""
    stem = Path(obj).stem if obj.lower().endswith((".obj", ".stl")) else obj
    return re.sub(r"[^A-Za-z0-9._]+", "-", stem).strip("-") + f"-{int(seed)}"


def _jsonable(x):
    from graspsense.planning.cli import _clean

    return _clean(x)


def _write_json(path: Path, data) -> None:
    from graspsense.modeling.base.files import write_text

    write_text(path, json.dumps(_jsonable(data)) + "\n")


def _append_jsonl(path: Path, entry) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fh.write(json.dumps(_jsonable(entry)) + "\n")


def _read_jsonl(path: Path) -> list:
    if not path.is_file():
        return []
    out = []
    for k, line in enumerate(path.read_text().splitlines(), 1):
        if line.strip():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}:{k}: not valid JSON ({exc.msg})") from exc
    return out


# -- sensing: perception to a patch model ---------------------------------------------------
def perceive_model(run_dir, progress=None, hole_fill: bool = True):
    """Perceive a run (:func:`perception.pipeline.perceive`), close its holes from the
    visual hull (:mod:`perception.hull.mesh`) and return ``(Observation, result)``: the
    patch model (world frame) with the visual cones, and perception's full result."""
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.touch import VisualCones
    from graspsense.perception import tolerances as ptol
    from graspsense.perception.hull.mesh import fill_holes, hull_triangles
    from graspsense.perception.hull.silhouettes import silhouette_polygons
    from graspsense.perception.pipeline import perceive

    t0 = time.perf_counter()
    res = perceive(run_dir, progress=progress)
    mesh = res.patches
    if mesh is None or len(mesh) == 0:
        tris, unc, nrm = np.zeros((0, 3, 3)), np.zeros(0), np.zeros((0, 3))
    else:
        tris, unc, nrm = mesh.triangles, mesh.uncertainty, mesh.normals
    model = PatchModel(tris, unc, nrm) if len(tris) else None
    filled = 0
    t1 = time.perf_counter()
    if hole_fill and res.hull is not None and res.hull.occupied.any():
        H = hull_triangles(res.hull)
        keep = fill_holes(tris, H)
        filled = int(keep.sum())
        if filled:
            if model is None:
                model = PatchModel(H[keep], ptol.HULL_PRISM, provenance="hull")
            else:
                model.add(H[keep], ptol.HULL_PRISM, provenance=2)
    hole_s = time.perf_counter() - t1
    cones = None
    if res.masks:
        polys = [silhouette_polygons(m) for m in res.masks]
        if all(len(p) >= 3 for p in polys):
            cones = VisualCones(res.camera.K, np.array([f.X_WC for f in res.frames]), polys)
    info = {"frames": len(res.frames), "lines3d": len(res.lines),
            "faces": 0 if mesh is None else len(mesh.faces),
            "vision_patches": 0 if mesh is None else len(mesh), "hull_patches": filled,
            "warnings": res.warnings, "timings": dict(res.timings, hole_fill_s=hole_s,
                                                      total_s=time.perf_counter() - t0)}
    if progress:
        progress(f"model: {info['vision_patches']} vision patches, {filled} from the hull")
    return Observation(model, cones, info), res


# -- the live world ---------------------------------------------------------------------------
class LiveWorld:
    """The pybullet workcell as the agent's world: renders the camera path into
    ``run_dir``, probes the (fixed) object with the tactile probe, runs the physics trial
    (module :mod:`sim.trial`) at the pose the object was rendered in."""

    def __init__(self, obj: str, run_dir: Path, views: int = 12, seed: int = 0,
                 size=(640, 480), probe_mode: str = "contact", probe_noise=None,
                 progress=None, probe_reach: float = 0.5):
        from graspsense.sim.objects import make_object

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
        render_run(self.obj, self.run_dir, views=self.views, size=self.size, seed=self.seed,
                   progress=self.progress)
        self.render_s = time.perf_counter() - t0
        self.X_WO = np.asarray(json.loads((self.run_dir / "ground_truth" /
                                           "pose.json").read_text())["X_WO"])
        obs, self.perception = perceive_model(self.run_dir, self.progress)
        obs.info["render_s"] = self.render_s
        return obs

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

    def execute(self, k, points_W, normals_in_W, X_WH, assignment, next_touch=0):
        from graspsense.perception.dataset.touches import Touch
        from graspsense.sim.trial import UnreachableGrasp, run_trial

        X_OW = np.linalg.inv(self.X_WO)
        p_O = points_W @ X_OW[:3, :3].T + X_OW[:3, 3]
        n_O = normals_in_W @ X_OW[:3, :3].T
        try:
            res = run_trial(self.spec, p_O, n_O, X_WO=self.X_WO,
                            palm=(X_OW @ np.asarray(X_WH), assignment))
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


# -- the recorded world -----------------------------------------------------------------------
def _close(a, b, tol=REPLAY_TOL) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == object or b.dtype == object:
        return bool(np.array_equal(a, b))
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=tol, atol=tol))


class RecordedWorld:
    """A recorded run as the agent's world, without pybullet: the frames are perceived
    again, each touch the agent asks for is checked against the recorded request and
    answered with the recorded datum, each trial with the recorded result."""

    def __init__(self, run_dir: Path, progress=None):
        from graspsense.perception.dataset.touches import read_touches

        self.run_dir = Path(run_dir)
        self.progress = progress
        path = self.run_dir / "touches.jsonl"
        self.touches = read_touches(path) if path.exists() else []
        trial = self.run_dir / "trial.json"
        self.trials = json.loads(trial.read_text()).get("trials", []) if trial.exists() else []

    def sense(self) -> Observation:
        obs, self.perception = perceive_model(self.run_dir, self.progress)
        return obs

    def probe(self, k, origin, toward, reason):
        if k >= len(self.touches):
            raise Divergence(f"touch {k}: the replay asks for a touch ({reason}) but the "
                             f"run recorded only {len(self.touches)}")
        rec = self.touches[k]
        d = np.asarray(toward, float) - np.asarray(origin, float)
        d /= np.linalg.norm(d)
        if rec.reason.startswith("grasp") or not (_close(rec.origin, origin, 1e-6) and
                                                   _close(rec.direction, d, 1e-6)):
            raise Divergence(
                f"touch {k}: the replay asks for a probe from {np.round(origin, 4).tolist()} "
                f"along {np.round(d, 4).tolist()} ({reason}); the run recorded "
                f"{'a grasp contact' if rec.reason.startswith('grasp') else 'one from'} "
                f"{np.round(rec.origin, 4).tolist()} along "
                f"{np.round(rec.direction, 4).tolist()} ({rec.reason})")
        return rec

    def execute(self, k, points_W, normals_in_W, X_WH, assignment, next_touch=0):
        if k >= len(self.trials):
            raise Divergence(f"trial {k}: the replay executes a grasp the run never tried")
        trial = {kk: v for kk, v in self.trials[k].items()
                 if kk not in ("grasp_points_W", "grasp_contacts", "index")}
        rec_pts = self.trials[k].get("grasp_points_W")
        if rec_pts is not None and not _close(rec_pts, points_W, 1e-6):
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


# -- recording --------------------------------------------------------------------------------
class RunRecorder:
    """Writes the agent's steps into a run directory; with ``check`` (a recorded run), it
    compares each step with that run's instead and raises :class:`Divergence` at the
    first that differs."""

    def __init__(self, run_dir: Path, check: Path | None = None):
        self.dir = Path(run_dir)
        self.check = None if check is None else Path(check)
        self._rec_steps = None if check is None else _read_jsonl(self.check / "steps.jsonl")
        self.plans: list = []
        self.touch_log: list = []
        self.trials: list = []
        self.models: dict = {}

    # model after each update
    def model(self, k, patches, force):
        path = self.dir / "model" / f"step_{k:03d}.npz"
        arrays = {"triangles": patches.triangles, "normals": patches.normals,
                  "uncertainty": patches.uncertainty, "tilt": patches.tilt,
                  "provenance": patches.provenance, "ids": patches.ids, "F": force.F}
        self.models[k] = patches.copy()
        if self.check is not None:
            ref = self.check / "model" / f"step_{k:03d}.npz"
            if not ref.exists():
                raise Divergence(f"model step {k}: the run has no recorded model there")
            with np.load(ref) as r:
                for name, a in arrays.items():
                    if not _close(r[name], a):
                        what = "vision" if k == 0 else f"touch {k - 1}"
                        diff = "shape" if np.shape(r[name]) != np.shape(a) else \
                            f"{float(np.max(np.abs(np.asarray(r[name]) - a))):.3g}"
                        raise Divergence(f"model step {k} (after {what}): '{name}' differs "
                                         f"from the recorded model ({diff})")
        from graspsense.modeling.base.files import save_npz

        save_npz(path, **arrays)

    def touch(self, k, touch, update):
        d = touch.to_json()
        d["index"] = k
        d["frame"] = "world"
        if update is not None:
            d.update(rule=update.kind, consistent=update.consistent, removed=update.removed,
                     added=update.added, modified=update.modified, carved=update.carved)
        self.touch_log.append(d)
        _append_jsonl(self.dir / "touches.jsonl", d)

    def plan(self, r, plan, summary):
        self.plans.append(summary)
        for e in plan.trace:
            _append_jsonl(self.dir / "plan.jsonl", dict(e, round=r))

    def trial(self, k, trial):
        self.trials.append(trial)

    def step(self, entry):
        entry = _jsonable(entry)
        if self._rec_steps is not None:
            i = entry["step"]
            if i >= len(self._rec_steps):
                raise Divergence(f"step {i} ({entry['kind']}): the run recorded only "
                                 f"{len(self._rec_steps)} steps")
            ref = self._rec_steps[i]
            for key in ("kind", "touch", "reason", "hit", "rule", "round", "uv", "goal",
                        "patch_ids", "trial", "held"):
                if key in ref or key in entry:
                    a, b = ref.get(key), entry.get(key)
                    same = _close(a, b, 1e-6) if key == "uv" and a is not None and \
                        b is not None else a == b
                    if not same:
                        what = entry["kind"] + (f" {entry['touch']}" if "touch" in entry
                                                else "")
                        raise Divergence(f"step {i} ({what}): '{key}' is {b!r} in the replay "
                                         f"but {a!r} in the run")
        # timings are not part of the comparison (they are the machine's, not the run's)
        _append_jsonl(self.dir / "steps.jsonl", entry)


# -- metrics and figures ----------------------------------------------------------------------
def _metrics(run_dir: Path, before, after, contacts_W) -> dict:
    from graspsense.perception.dataset.runs import read_ground_truth
    from graspsense.perception.evaluation import near_metrics, object_diagonal, surface_metrics

    if not (run_dir / "ground_truth" / "pose.json").exists():
        return {}
    gt = read_ground_truth(run_dir)
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    diag = object_diagonal(gt["triangles"])
    out = {"before_touch": surface_metrics(before.triangles, tris, n=8000, diagonal=diag),
           "after_touch": surface_metrics(after.triangles, tris, n=8000, diagonal=diag)}
    if len(contacts_W):
        out["near_contacts_before"] = near_metrics(before.triangles, tris, contacts_W)
        out["near_contacts_after"] = near_metrics(after.triangles, tris, contacts_W)
    return out


def _figures(run_dir: Path, result, before) -> list:
    from graspsense.modeling.figures import pyplot, save_png

    fig_dir = run_dir / "figures"
    made = []
    plt = pyplot()
    # patch model before and after touch, with the touches
    fig = plt.figure(figsize=(11, 5))
    for k, (m, title) in enumerate(((before, "before touch"), (result.patches,
                                                                "after touch"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        _patch_axes(ax, m)
        if k == 1:
            hits = [t for t in result.touches if t.hit]
            for t in hits:
                c = "C3" if t.reason.startswith("grasp") else "C0"
                ax.scatter(*t.point, color=c, s=18)
        ax.set_title(f"patch model {title} ({len(m)} patches)", fontsize=9)
    made.append(save_png(fig, fig_dir / "patches_touch.png", dpi=80))
    # force-model spectra before and after
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (name, F) in zip(axes, _spectra(run_dir), strict=False):
        im = ax.imshow(np.log10(1e-9 + np.abs(F).sum(-1)), cmap="viridis")
        ax.set_title(f"log10 |F_mn| summed over channels: {name}", fontsize=8)
        ax.set_xlabel("n (v harmonic)")
        ax.set_ylabel("m (u harmonic)")
        fig.colorbar(im, ax=ax)
    made.append(save_png(fig, fig_dir / "spectra.png", dpi=80))
    # behaviour trace: error over the steps of every round
    trace = _read_jsonl(run_dir / "plan.jsonl")
    fig, ax = plt.subplots(figsize=(8, 3.5))
    if trace:
        x = np.arange(len(trace))
        ax.semilogy(x, [max(e["error2"], 1e-12) for e in trace], "-o", ms=3)
        for i, e in enumerate(trace):
            if i == 0 or e["round"] != trace[i - 1]["round"]:
                ax.axvline(i, color="0.8", lw=0.8)
        ax.set_xlabel("transition (rounds separated by grey lines)")
        ax.set_ylabel("task error E^2")
    ax.set_title("behaviour trace over planning rounds", fontsize=9)
    made.append(save_png(fig, fig_dir / "trace.png", dpi=80))
    return made


def _patch_axes(ax, m):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if m is None or len(m) == 0:
        return
    h = np.clip(m.uncertainty / 5e-3, 0, 1)
    cols = [(0.2 + 0.8 * x, 0.6 * (1 - x), 0.9 * (1 - x), 0.6) for x in h]
    ax.add_collection3d(Poly3DCollection(list(m.triangles), facecolors=cols,
                                         edgecolors=(0, 0, 0, 0.2), linewidths=0.3))
    v = m.triangles.reshape(-1, 3)
    lo, hi = v.min(0), v.max(0)
    c, r = (lo + hi) / 2, max(np.max(hi - lo) / 2, 1e-3)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_xlabel("x (m)", fontsize=7)
    ax.set_ylabel("y (m)", fontsize=7)


def _spectra(run_dir: Path):
    steps = sorted((run_dir / "model").glob("step_*.npz"))
    out = []
    for name, p in (("vision", steps[0] if steps else None),
                    ("final", steps[-1] if steps else None)):
        if p is not None:
            with np.load(p) as d:
                out.append((f"{name} ({p.stem})", d["F"]))
    return out


def _grasp_figures(run_dir: Path, result, cfg) -> list:
    from graspsense.modeling.hand import HandSpec
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.planning.spatial.figures import contacts_figure, hand_figure, wrench_figure
    from graspsense.planning.spatial.problem import SpatialProblem
    from graspsense.planning.tasks import parse_task

    made = []
    task = parse_task(cfg.task, dim=6)
    m = result.patches
    P = SpatialProblem(m.triangles, ContactModel3D(cfg.contact, mu=cfg.mu), task,
                       param=cfg.param, harmonics=(1, 1), grid=(8, 4))
    plan = result.plan
    q = plan.quality
    view = type("View", (), {})()
    view.points, view.normals, view.quality = plan.points, plan.normals, q
    view.paths = plan.paths
    fig_dir = run_dir / "figures"
    try:
        made.append(contacts_figure(P, view, fig_dir / "contacts.png",
                                    f"final grasp: {'sufficient' if q.sufficient else 'not'}"))
    except ValueError:
        pass
    made.append(wrench_figure(q, task, fig_dir / "wrench.png"))
    r = plan.reach
    if r is not None and r.reachable:
        made.append(hand_figure(P, plan.points, plan.normals, r.X_OH,
                                HandSpec(fingers=cfg.fingers), r.joints,
                                fig_dir / "hand.png", "palm pose"))
    return made


# -- explore ----------------------------------------------------------------------------------
class _Interrupts:
    """Ctrl-C during a run: raised as usual and also remembered, so that one Python
    swallows (an exception in a weakref callback or ``__del__`` is only printed) still
    stops the run before its directory is committed."""

    def __enter__(self):
        import signal
        import threading

        self.hit = False
        self.old = None
        if threading.current_thread() is threading.main_thread():
            self.old = signal.signal(signal.SIGINT, self._handler)
        return self

    def _handler(self, signum, frame):
        self.hit = True
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, exc_type, exc, tb):
        import signal

        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        if exc_type is not None and self.hit and not issubclass(exc_type, KeyboardInterrupt):
            raise KeyboardInterrupt from exc  # whatever the interrupt broke on the way
        return False


def _partial(final: Path) -> Path:
    return final.with_name(f".{final.name}.partial-{os.getpid()}")


@contextmanager
def _atomic_dir(final: Path, make: bool = True):
    """Build a directory under a temporary name beside ``final`` (created when ``make``)
    and move it to ``final`` when the block ends cleanly; on any exception (Ctrl-C
    included) the temporary directory goes and ``final`` is untouched."""
    from graspsense.perception.dataset.runs import replace_dir

    tmp = _partial(final)
    shutil.rmtree(tmp, ignore_errors=True)
    if make:
        tmp.mkdir(parents=True)
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    replace_dir(tmp, final)


def explore(obj: str = DEFAULT_OBJECT, out=None, views: int = 12, seed: int = 0,
            config: AgentConfig | None = None, size=(640, 480), progress=None,
            report: bool = True) -> dict:
    """Explore ``obj`` in the live workcell (module :mod:`planning.loop.agent`) and write the
    run directory ``out`` (default ``runs/<object>-<seed>``) atomically.

    Returns
    -------
    dict
        The summary (also in ``run.json``'s ``metrics``).
    """
    cfg = (config or AgentConfig(seed=seed)).check()
    cfg.seed = seed
    if int(views) != views or views < 3:
        raise ValueError(f"views must be a whole number >= 3, got {views}")
    final = Path(out) if out is not None else Path("runs") / run_name(obj, seed)
    t_wall = time.perf_counter()
    # the renderer writes the temporary directory itself (make=False); the interrupt guard
    # is outermost, so a swallowed Ctrl-C is re-raised before the directory is committed
    with _Interrupts() as stop, _atomic_dir(final, make=False) as tmp:
        def say(msg):
            stop.check()
            if progress:
                progress(msg)

        world = LiveWorld(obj, tmp, views=views, seed=seed, size=size, progress=say,
                          probe_reach=cfg.probe_reach)
        try:
            rec = RunRecorder(tmp)
            t0 = time.perf_counter()
            result = explore_loop(world, cfg, rec, say)
            summary = {"agent_s": time.perf_counter() - t0, "render_s": world.render_s}
            summary = _finish(tmp, world, result, cfg, rec, summary, obj, seed, views, size,
                              time.perf_counter() - t_wall, report, say)
            stop.check()
        finally:
            world.close()
    summary["out"] = str(final)
    summary["report"] = str(final / "report.html")
    return summary


def _finish(tmp, world, result, cfg, rec, summary, obj, seed, views, size, wall, report,
            progress):
    from importlib.metadata import version

    t0 = time.perf_counter()
    before = rec.models[0]
    contacts = np.asarray(rec.plans[-1]["points"]) if rec.plans else np.zeros((0, 3))
    metrics = _metrics(tmp, before, result.patches, contacts[np.isfinite(contacts).all(1)])
    last = rec.plans[-1] if rec.plans else {}
    trials = []
    for k, t in enumerate(result.trials):
        t = {kk: v for kk, v in t.items() if kk != "trace"} | {"index": k}
        trials.append(t)
    _write_json(tmp / "trial.json", {"trials": trials, "held": result.held})
    if progress:
        progress("report: figures and metrics")
    from graspsense.planning.cli import _perception_outputs

    _perception_outputs(tmp, world.perception, tmp)
    figs = _figures(tmp, result, before)
    figs += _grasp_figures(tmp, result, cfg)
    last_trial = world.last_trial
    if last_trial is not None:
        from graspsense.sim.trial import trial_figure

        figs.append(trial_figure(last_trial, tmp / "figures" / "trial.png",
                                 f"{obj}: {'held' if last_trial.held else 'not held'}"))
    tm = dict(result.timings)
    tm["render_s"] = summary.pop("render_s", 0.0)
    tm["sense_s"] = max(tm["sense_s"] - tm["render_s"], 0.0)  # perception alone
    tm["report_s"] = time.perf_counter() - t0
    tm["wall_s"] = wall + tm["report_s"]
    m = {
        "object": obj, "seed": seed, "policy": cfg.policy, "views": views,
        "touch_budget": cfg.touches, "touches_used": result.probes_used,
        "grasp_contacts": sum(t.get("grasp_contacts", 0) for t in trials),
        "trusted": result.trusted, "held": result.held,
        "touches_to_hold": result.touches_to_hold, "trials": len(result.trials),
        "covered": last.get("covered"), "sufficient": last.get("sufficient"),
        "epsilon": last.get("epsilon"), "error2": last.get("error2"),
        "contact_uncertainty_m": last.get("uncertainty_m"),
        "chamfer_before_m": metrics.get("before_touch", {}).get("chamfer_m"),
        "chamfer_after_m": metrics.get("after_touch", {}).get("chamfer_m"),
        "near_chamfer_before_m": metrics.get("near_contacts_before", {}).get("chamfer_m"),
        "near_chamfer_after_m": metrics.get("near_contacts_after", {}).get("chamfer_m"),
        "timings_s": tm,
        "time_share": {k[:-2]: tm[k] / tm["wall_s"] for k in
                       ("render_s", "sense_s", "model_s", "plan_s", "touch_s", "update_s",
                        "trial_s", "report_s")},
    }
    _write_json(tmp / "metrics.json", dict(metrics, summary=m))
    _write_json(tmp / "run.json", {
        "format": RUN_FORMAT, "kind": "explore", "object": obj, "seed": seed,
        "config": {"agent": cfg.to_json(), "views": views, "size": list(size)},
        "versions": {"numpy": np.__version__, "pybullet": version("pybullet"),
                     "graspsense": version("graspsense")},
        "metrics": m})
    if report:
        from graspsense.planning.loop.report import write_report

        write_report(tmp, m, metrics, rec.touch_log, rec.plans, trials, figs)
    return m


# -- replay -----------------------------------------------------------------------------------
def replay(run_dir, out=None, progress=None) -> dict:
    """Re-run perception, modeling and planning of a recorded run without pybullet (the
    agent asks for the same touches in the same order); raises :class:`Divergence` naming
    the first step where it differs. A NeRF-style dataset (``transforms.json`` and
    images, no agent steps) is replayed through perception and modeling only.

    Returns
    -------
    dict
        Summary: steps compared, touches, the final plan, where the outputs went.
    """
    run = Path(run_dir)
    if not run.is_dir():
        raise ValueError(f"no run directory {run}")
    if not (run / "steps.jsonl").exists():
        if (run / "transforms.json").exists() or (run / "frames.json").exists():
            return _replay_dataset(run, out, progress)
        raise ValueError(f"{run} is neither a recorded run (steps.jsonl) nor a dataset "
                         "(transforms.json or frames.json)")
    from graspsense.modeling.base.files import read_json

    manifest = read_json(run / "run.json", "run manifest")
    if not isinstance(manifest, dict) or manifest.get("format") != RUN_FORMAT:
        got = manifest.get("format") if isinstance(manifest, dict) else None
        raise ValueError(f"{run}/run.json: format {got!r}, expected {RUN_FORMAT!r}")
    config = manifest.get("config")
    agent = config.get("agent") if isinstance(config, dict) else None
    if not isinstance(agent, dict):
        raise ValueError(f"{run}/run.json: missing the agent's configuration "
                         "('config' -> 'agent')")
    try:
        cfg = AgentConfig(**agent).check()
    except TypeError as exc:
        raise ValueError(f"{run}/run.json: bad agent configuration ({exc})") from exc
    final = Path(out) if out is not None else run.with_name(run.name + "-replay")
    t0 = time.perf_counter()
    with _atomic_dir(final) as tmp:
        world = RecordedWorld(run, progress)
        rec = RunRecorder(tmp, check=run)
        result = explore_loop(world, cfg, rec, progress)
        n_rec = len(_read_jsonl(run / "steps.jsonl"))
        if len(result.steps) != n_rec:
            raise Divergence(f"step {len(result.steps)}: the replay stopped there but the "
                             f"run recorded {n_rec} steps")
        summary = {"run": str(run), "steps": len(result.steps),
                   "touches": len(result.touches), "probes": result.probes_used,
                   "held": result.held, "plan_uv": result.plan.uv.tolist(),
                   "replay_s": time.perf_counter() - t0, "reproduced": True}
        _write_json(tmp / "replay.json", summary)
    summary["out"] = str(final)
    return summary


def _replay_dataset(run: Path, out, progress) -> dict:
    """Perception and modeling of a NeRF-style dataset (or bare frames)."""
    from graspsense.modeling.spatial.refine import build_force_model3d

    final = Path(out) if out is not None else run.with_name(run.name + "-replay")
    with _atomic_dir(final) as tmp:
        obs, res = perceive_model(run, progress)
        info = dict(obs.info)
        if obs.patches is not None and len(obs.patches):
            obs.patches.save(tmp / "model" / "patches.npz")
            obs.patches.export_obj(tmp / "model" / "patches.obj")
            fm = build_force_model3d(obs.patches)
            from graspsense.modeling.base.files import save_npz

            save_npz(tmp / "model" / "force_model.npz", F=fm.F)
            info["force_model"] = {"harmonics": list(fm.harmonics), "grid": list(fm.grid)}
        from graspsense.planning.cli import _perception_outputs

        info["metrics"] = _perception_outputs(run, res, tmp)
        summary = {"dataset": str(run), "patches": 0 if obs.patches is None else
                   len(obs.patches), **info}
        _write_json(tmp / "replay.json", summary)
    summary["out"] = str(final)
    return summary
