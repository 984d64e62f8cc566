"""The closed loop's composition root: a live workcell and a recorded run as worlds of the
exploration agent (:mod:`planning.loop.agent`), the run directory, and replay (docs/design.md
sections 2 and 10).

Besides the command line (:mod:`graspsense.planning.cli`) and the worlds
(:mod:`graspsense.planning.loop.worlds`), this is where ``planning`` imports the simulator
and perception: it wires them to the agent, which sees only patch models, touches and
trial results.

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
``ground_truth/``           object mesh and pose (for the evaluation; see docs/design.md 10)
``figures/*.png``           contact sheet, perception, patches before/after with touches,
                            spectra, trace, grasp, wrench, trial
``report.html``             all of it on one page, viewable offline
==========================  =============================================================
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import read_jsonl, write_json, write_obj
from graspsense.modeling.base.outdirs import Terminated, build_dir, run_name
from graspsense.perception.dataset.runs import (
    RUN_FILES,
    RunManifest,
    manifest_version,
    write_manifest,
)
from graspsense.planning.loop.agent import AgentConfig, Divergence, explore_loop
from graspsense.planning.loop.figures import grasp_figures, loop_figures
from graspsense.planning.loop.recorder import RunRecorder
from graspsense.planning.loop.worlds import LiveWorld, RecordedWorld, perceive_model

__all__ = ["explore", "replay", "recorded_agent", "run_name", "model_metrics", "share_in_prisms",
           "true_surface_W", "DEFAULT_OBJECT"]

DEFAULT_OBJECT = "cube"


# -- sensing: perception to a patch model ---------------------------------------------------


# -- the live world ---------------------------------------------------------------------------


# -- the recorded world -----------------------------------------------------------------------


# -- recording --------------------------------------------------------------------------------


# -- metrics and figures ----------------------------------------------------------------------
def _metrics(run_dir: Path, before, after, contacts_W, probe_models=()) -> dict:
    """Reconstruction against the run's ground truth: the whole model before and after
    touch, near the final contacts, and ``chamfer_by_probe_m``, the Chamfer (m) of the
    model after each probe (``probe_models``: vision's, then after probe 1, 2, ...)."""
    if not (run_dir / RUN_FILES["pose"]).exists():
        return {}
    tris, diag = true_surface_W(run_dir)
    b = model_metrics(before, tris, diag, contacts_W)
    a = model_metrics(after, tris, diag, contacts_W)
    out = {"before_touch": b["whole"], "after_touch": a["whole"]}
    out["chamfer_by_probe_m"] = [
        b["whole"]["chamfer_m"] if k == 0 else
        model_metrics(m, tris, diag)["whole"]["chamfer_m"]
        for k, m in enumerate(probe_models)]
    if "near" in b:
        out["near_contacts_before"], out["near_contacts_after"] = b["near"], a["near"]
    return out


def true_surface_W(run_dir) -> tuple[np.ndarray, float]:
    """A recorded run's true mesh in the world frame, (n, 3, 3) float64 (m), and the
    object's diagonal (m)."""
    from graspsense.modeling.base.metrics import object_diagonal
    from graspsense.perception.dataset.runs import read_ground_truth

    gt = read_ground_truth(run_dir)
    return (gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3],
            object_diagonal(gt["triangles"]))


def model_metrics(model, tris, diagonal: float, contacts_W=()) -> dict:
    """One patch model against the true surface ``tris`` (n, 3, 3) (world, m):
    ``whole``, its surface metrics (8000 true samples, the model integrated at their
    density, so that models before and after a touch are measured on the same points
    wherever they agree; F-scores at ``diagonal``), and with
    contacts (k, 3) (world, m) ``near``, the metrics near them
    (:func:`perception.evaluation.near_metrics`) with ``in_prisms``
    (:func:`share_in_prisms`)."""
    from graspsense.modeling.base.metrics import surface_metrics
    from graspsense.perception.evaluation import near_metrics

    out = {"whole": surface_metrics(model.triangles, tris, n=8000, diagonal=diagonal,
                                    quadrature=True)}
    if len(contacts_W):
        out["near"] = dict(near_metrics(model.triangles, tris, contacts_W),
                           in_prisms=share_in_prisms(model, tris, contacts_W))
    return out


def share_in_prisms(model, tris, centres, radius: float = 0.02, n: int = 20000) -> float | None:
    """Calibration: the share of the true surface within ``radius`` (m) of the contacts
    (k, 3) that lies inside the model's prisms (their heights claim two standard
    deviations: about 0.95 if honest); None with no true surface there."""
    from graspsense.modeling.base.geometry import sample_surface

    pts = sample_surface(tris, n, np.random.default_rng(1))
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    near = pts[np.min(np.linalg.norm(pts[:, None] - c[None], axis=2), axis=1) <= radius]
    return float(model.covers(near).mean()) if len(near) else None


# -- explore ----------------------------------------------------------------------------------
class _Interrupts:
    """Ctrl-C (or SIGTERM) during a run: raised as usual and also remembered, so that one Python
    swallows (an exception in a weakref callback or ``__del__`` is only printed) still
    stops the run before its directory is committed. A signal the process ignores (a
    sweep's run ignores Ctrl-C: its parent decides) stays ignored."""

    def __enter__(self):
        import signal
        import threading

        self.hit = False
        self.old = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                if signal.getsignal(sig) is not signal.SIG_IGN:  # ignored stays ignored
                    self.old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum, frame):
        import signal

        self.hit = Terminated if signum == signal.SIGTERM else KeyboardInterrupt
        raise self.hit

    def check(self) -> None:
        if self.hit:
            raise self.hit

    def __exit__(self, exc_type, exc, tb):
        import signal

        for sig, old in self.old.items():
            signal.signal(sig, old)
        if exc_type is not None and self.hit and not issubclass(exc_type, KeyboardInterrupt):
            raise self.hit from exc  # whatever the interrupt broke on the way
        return False


@dataclass(frozen=True)
class ExploreRun:
    """What one exploration was asked for: the object, seed, views, image size (W, H),
    whether to write the report, and the framing's fill (None: the fixed orbit)."""

    obj: str
    seed: int
    views: int
    size: tuple
    report: bool = True
    frame: float | None = None


def explore(obj: str = DEFAULT_OBJECT, out=None, views: int = 12, seed: int = 0,
            config: AgentConfig | None = None, size=(640, 480), progress=None,
            report: bool = True, force: bool = False, frame: float | None = None) -> dict:
    """Explore ``obj`` in the live workcell (module :mod:`planning.loop.agent`) and write the
    run directory ``out`` (default ``runs/<object>-<seed>``) atomically
    (:func:`graspsense.modeling.base.outdirs.build_dir`: an earlier run there is replaced
    only with ``force``, and kept as ``NAME.prev``; anything else there is refused).
    With ``frame``, the camera first looks and places the orbit so that the object spans
    that share of the frame (:func:`planning.loop.worlds.framed_poses`).

    Returns
    -------
    dict
        The summary (also in ``run.json``'s ``metrics``).
    """
    cfg = (config or AgentConfig(seed=seed)).check()
    cfg.seed = seed
    if int(views) != views or views < 3:
        raise ValueError(f"views must be a whole number >= 3, got {views}")
    if frame is not None:
        from graspsense.perception.hull.framing import check_fill

        frame = check_fill(frame, "frame")
    run = ExploreRun(obj, seed, views, tuple(size), report, frame)
    final = Path(out) if out is not None else Path("runs") / run_name(obj, seed)
    t_wall = time.perf_counter()
    # the interrupt guard is outermost, so a swallowed Ctrl-C is re-raised before the
    # directory is committed
    with _Interrupts() as stop, build_dir(final, "explore", force=force) as built:
        tmp = built.path

        def say(msg):
            stop.check()
            if progress:
                progress(msg)

        world = LiveWorld(obj, tmp, views=views, seed=seed, size=size, progress=say,
                          probe_reach=cfg.probe_reach, frame=frame, contours=cfg.contours)
        try:
            rec = RunRecorder(tmp)
            result = explore_loop(world, cfg, rec, say)
            summary = _finish(tmp, run, world, result, cfg, rec, t_wall, say)
            stop.check()
        finally:
            world.close()
    summary["out"] = str(final)
    summary["report"] = str(final / "report.html")
    summary["previous"] = None if built.previous is None else str(built.previous)
    summary["removed"] = [str(p) for p in built.removed]
    return summary


def _summary(run: ExploreRun, cfg, result, trials, metrics, last, tm) -> dict:
    """The run's summary metrics (``run.json``'s ``metrics``, what ``explore`` prints)."""
    return {
        "object": run.obj, "seed": run.seed, "policy": cfg.policy, "views": run.views,
        "touch_budget": cfg.touches, "touches_used": result.probes_used,
        "grasp_contacts": sum(t.get("grasp_contacts", 0) for t in trials),
        "trusted": result.trusted, "held": result.held, "stop_reason": result.stop_reason,
        "touches_to_hold": result.touches_to_hold, "trials": len(result.trials),
        "covered": last.get("covered"), "sufficient": last.get("sufficient"),
        "epsilon": last.get("epsilon"), "error2": last.get("error2"),
        "contact_uncertainty_m": last.get("uncertainty_m"),
        "chamfer_before_m": metrics.get("before_touch", {}).get("chamfer_m"),
        "chamfer_after_m": metrics.get("after_touch", {}).get("chamfer_m"),
        "near_chamfer_before_m": metrics.get("near_contacts_before", {}).get("chamfer_m"),
        "near_chamfer_after_m": metrics.get("near_contacts_after", {}).get("chamfer_m"),
        "near_in_prisms_before": metrics.get("near_contacts_before", {}).get("in_prisms"),
        "near_in_prisms_after": metrics.get("near_contacts_after", {}).get("in_prisms"),
        "chamfer_by_probe_m": metrics.get("chamfer_by_probe_m"),
        "timings_s": tm,
        "time_share": {k[:-2]: tm[k] / tm["wall_s"] for k in
                       ("render_s", "sense_s", "model_s", "plan_s", "touch_s", "update_s",
                        "trial_s", "report_s")},
    }


def _finish(tmp, run: ExploreRun, world, result, cfg, rec, t_wall: float, progress) -> dict:
    """Everything after the loop: the trials' record, perception's outputs, metrics,
    figures, the manifest and the report; returns the summary."""
    from importlib.metadata import version

    from graspsense.perception.outputs import write_outputs

    wall = time.perf_counter() - t_wall
    t0 = time.perf_counter()
    before = rec.models[0]
    contacts = np.asarray(rec.plans[-1]["points"]) if rec.plans else np.zeros((0, 3))
    probes = [rec.models[k] for k in range(result.probes_used + 1) if k in rec.models]
    metrics = _metrics(tmp, before, result.patches, contacts[np.isfinite(contacts).all(1)],
                       probes)
    trials = [{kk: v for kk, v in t.items() if kk != "trace"} | {"index": k}
              for k, t in enumerate(result.trials)]
    write_json(tmp / "trial.json", {"trials": trials, "held": result.held})
    if progress:
        progress("report: figures and metrics")
    write_outputs(tmp, world.perception, tmp)
    figs = loop_figures(tmp, result, before) + grasp_figures(tmp, result, cfg)
    if world.last_trial is not None:
        from graspsense.sim.trial import trial_figure

        held = "held" if world.last_trial.held else "not held"
        figs.append(trial_figure(world.last_trial, tmp / "figures" / "trial.png",
                                 f"{run.obj}: {held}"))
    tm = dict(result.timings)
    tm["render_s"] = world.render_s
    tm["sense_s"] = max(tm["sense_s"] - tm["render_s"], 0.0)  # perception alone
    tm["report_s"] = time.perf_counter() - t0
    tm["wall_s"] = wall + tm["report_s"]
    m = _summary(run, cfg, result, trials, metrics, rec.plans[-1] if rec.plans else {}, tm)
    m["object_extent_m"] = world.spec.extent_m.tolist()  # the object's size as explored
    write_json(tmp / "metrics.json", dict(metrics, summary=m))
    agent = cfg.to_json()
    if Path(cfg.task).is_file():  # the run keeps its task, and replays from its own copy
        from graspsense.modeling.base.files import write_text

        write_text(tmp / "task.json", Path(cfg.task).read_text())
        agent["task"] = "task.json"
    write_manifest(tmp, RunManifest(
        run.obj, run.seed, {"agent": agent, "views": run.views,
                            "size": list(run.size)} | (
                                {"frame": run.frame, "framing": world.framing_json()}
                                if run.frame is not None else {}),
        {"numpy": np.__version__, "pybullet": version("pybullet"),
         "graspsense": version("graspsense")}, m, kind="explore"))
    write_obj(tmp / "model" / "patches_final.obj", result.patches.triangles,
              header=f"graspsense: the final patch model of {run.obj}, world frame, metres")
    if run.report:
        from graspsense.planning.loop.report import write_report
        from graspsense.planning.loop.viewer import load_scene, write_view_html

        write_view_html(load_scene(tmp), tmp / "view.html")
        write_report(tmp, m, metrics, rec.touch_log, rec.plans, trials, figs)
    return m


# -- replay -----------------------------------------------------------------------------------

def recorded_agent(agent: dict) -> dict:
    """A recorded run's agent settings (``run.json``'s ``config.agent``) with what the
    loop did before each newer setting filled in: a run recorded before the local surface
    estimate used the rules as written, one before the contour generators perceived
    without them, one before the fallback sent nothing, one before the known surface
    planned no trial again, one before the task policy's floor was apart from the trust
    level touched above its ``trust``, and one before the trusted surface was tried first
    touched first."""
    return {"touch_rules": "literal", "contours": False, "fallback": False,
            "known_surface": 0.0, "touch_floor": agent.get("trust", 1e-3),
            "trusted_first": False, **agent}


def replay(run_dir, out=None, progress=None, force: bool = False) -> dict:
    """Re-run perception, modeling and planning of a recorded run without pybullet (the
    agent asks for the same touches in the same order); raises :class:`Divergence` naming
    the first step where it differs. A NeRF-style dataset (``transforms.json`` and
    images, no agent steps) is replayed through perception and modeling only. ``out``
    (default ``RUN-replay``) may not be the run, lie inside it or hold it; an earlier
    replay there is replaced only with ``force``.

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
            return _replay_dataset(run, out, progress, force)
        raise ValueError(f"{run} is neither a recorded run (steps.jsonl) nor a dataset "
                         "(transforms.json or frames.json)")
    from graspsense.modeling.base.files import read_json

    manifest = read_json(run / "run.json", "run manifest")
    if manifest_version(manifest, run / "run.json")[1] != "explore":
        raise ValueError(f"{run}/run.json: a render's manifest, not a closed-loop run's "
                         "(nothing to replay but its frames: give the folder without "
                         "steps.jsonl)")
    config = manifest.get("config")
    agent = config.get("agent") if isinstance(config, dict) else None
    if not isinstance(agent, dict):
        raise ValueError(f"{run}/run.json: missing the agent's configuration "
                         "('config' -> 'agent')")
    _check_manifest(manifest, run / "run.json")
    try:
        cfg = AgentConfig(**recorded_agent(agent))
    except TypeError as exc:
        raise ValueError(f"{run}/run.json: bad agent configuration ({exc})") from exc
    if isinstance(cfg.task, str):
        cfg.task = _recorded_task(run, cfg.task)
    try:
        cfg.check()
    except ValueError as exc:
        raise ValueError(f"{run}/run.json: config.agent: {exc}") from exc
    final = Path(out) if out is not None else run.with_name(run.name + "-replay")
    t0 = time.perf_counter()
    with build_dir(final, "replay", force=force, inputs=[run]) as built:
        tmp = built.path
        world = RecordedWorld(run, progress, contours=cfg.contours)
        rec = RunRecorder(tmp, check=run)
        result = explore_loop(world, cfg, rec, progress)
        n_rec = len(read_jsonl(run / "steps.jsonl"))
        if len(result.steps) != n_rec:
            raise Divergence(f"step {len(result.steps)}: the replay stopped there but the "
                             f"run recorded {n_rec} steps")
        summary = {"run": str(run), "steps": len(result.steps),
                   "touches": len(result.touches), "probes": result.probes_used,
                   "held": result.held, "plan_uv": result.plan.uv.tolist(),
                   "replay_s": time.perf_counter() - t0, "reproduced": True}
        write_json(tmp / "replay.json", summary)
    summary["out"] = str(final)
    return summary


def _check_manifest(d: dict, path: Path) -> None:
    """A closed-loop run's manifest fields beyond its version: the object a string, the
    seed a whole number, the configuration's views and size within their limits, the
    versions and metrics objects (metrics are the run's outputs: replay recomputes them
    and reads none)."""
    from graspsense.modeling.base.checks import check_array, check_int, check_str
    from graspsense.modeling.base.limits import OPTIONS

    check_str(d.get("object"), f"{path}: field 'object'", 4096)
    check_int(d.get("seed"), f"{path}: field 'seed'", *OPTIONS["seed"])
    for key in ("config", "versions", "metrics"):
        if not isinstance(d.get(key, {}), dict):
            raise ValueError(f"{path}: field '{key}': expected an object")
    config = d.get("config", {})
    if "views" in config:
        check_int(config["views"], f"{path}: config.views", *OPTIONS["orbit_views"])
    if "size" in config:
        w, h = check_array(config["size"], f"{path}: config.size", (2,))
        check_int(w, f"{path}: config.size[0]", *OPTIONS["width"])
        check_int(h, f"{path}: config.size[1]", *OPTIONS["height"])
    for k, v in d.get("versions", {}).items():
        check_str(v, f"{path}: versions.{k}", 100)


def _recorded_task(run: Path, task: str) -> str:
    """The task of a recorded run: a named spec (``hypercube``, ``+mz``, ...) as it is, a
    task file only inside the run (explore copies one there as ``task.json``)."""
    from graspsense.modeling.base.checks import inside

    if not (task.lower().endswith(".json") or "/" in task or "\\" in task):
        return task
    path = inside(run, task, f"{run}/run.json: config.agent.task")
    if not path.is_file():
        raise ValueError(f"{run}/run.json: config.agent.task: the task file {task} is not "
                         "in the run")
    return str(path)


def _replay_dataset(run: Path, out, progress, force: bool) -> dict:
    """Perception and modeling of a NeRF-style dataset (or bare frames)."""
    from graspsense.modeling.spatial.refine import build_force_model3d

    final = Path(out) if out is not None else run.with_name(run.name + "-replay")
    with build_dir(final, "replay", force=force, inputs=[run]) as built:
        tmp = built.path
        obs, res = perceive_model(run, progress)
        info = dict(obs.info)
        if obs.patches is not None and len(obs.patches):
            obs.patches.save(tmp / "model" / "patches.npz")
            obs.patches.export_obj(tmp / "model" / "patches.obj")
            fm = build_force_model3d(obs.patches)
            from graspsense.modeling.base.files import save_npz

            save_npz(tmp / "model" / "force_model.npz", F=fm.F)
            info["force_model"] = {"harmonics": list(fm.harmonics), "grid": list(fm.grid)}
        from graspsense.perception.outputs import write_outputs

        info["metrics"] = write_outputs(run, res, tmp)
        summary = {"dataset": str(run), "patches": 0 if obs.patches is None else
                   len(obs.patches), **info}
        write_json(tmp / "replay.json", summary)
    summary["out"] = str(final)
    return summary
