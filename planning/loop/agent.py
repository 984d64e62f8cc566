"""The exploration agent: sense, model, plan, and touch where the plan needs it, until a
grasp is trusted; then execute it (docs/design.md sections 2 and 8).

The agent sees the world through three calls, so that a live workcell and a recorded run
are the same to it (planning never imports the simulator or perception; the composition
root :mod:`planning.loop.explore` wires them):

- ``world.sense()`` returns an :class:`Observation`: the patch model perception built
  from the frames (world frame, m) and, when silhouettes exist, the visual cones;
- ``world.probe(k, origin, toward, reason)`` returns touch ``k`` (a
  :class:`perception.dataset.touches.Touch`-like record: ``hit``, ``point``, ``normal`` outward,
  ``force``) of a probe along the ray;
- ``world.execute(k, points, normals_in, X_WH, assignment, next_touch)`` runs physics
  trial ``k`` of the grasp (world frame) and returns ``(trial dict, touches)``: the
  trial's result and the fingertips' contacts at the end of the squeeze (opportunistic
  touch), which become touches ``next_touch, next_touch + 1, ...``.

**Loop.** The patch model goes into a :class:`planning.spatial.problem.SpatialProblem` (with its
patch ids) and the spatial state machine plans (anytime: the best grasp so far exists
after every step). The plan is *trusted* when it is covered and sufficient on the model
and every contact sits where the model's uncertainty is below ``trust``: the patch's
prism height plus, for a touch-born patch, its tilt times the contact's distance from
the patch's centre. While it is not and the touch budget lasts, the policy picks a touch;
the touch goes through the touch rules (:func:`modeling.spatial.touch.integrate_touch`), the
change goes into the problem incrementally (:meth:`SpatialProblem.update_surface`: only
the changed cells of the force model), and the plan resumes from its contacts (Contact
Geometry from where they were, or a fresh seeded start when a contact became
inaccessible). Then the grasp is executed; the contacts the fingers made are integrated
the same way; a grasp that did not hold is re-planned on the updated model and tried
again while ``trials`` last.

**Policies** (same budget, same stopping rule):

- ``task``: at the planned contacts whose uncertainty is above ``trust`` (the most
  uncertain first); then around them (the most uncertain patch within ``near`` of a
  contact); then patches inconsistent with the visual cones; then the largest prism;
- ``uncertainty``: the largest prism anywhere (height times nothing: the height);
- ``random``: a seeded uniform point of the surface;
- ``even``: uniform coverage: the surface point farthest from every earlier touch.

Every probe approaches along the model's normal at the target from ``standoff`` outside;
a target already tried (within 2 mm) is not asked for again; only targets a probe can
come at (at least ``probe_min_height`` above the support, not facing down) are chosen.

Every step is recorded (``recorder``): the model after each update, each touch with why
it was asked for, each plan round's trace, each trial; the same steps in order are what
:func:`planning.loop.explore.replay` checks a replay against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.geometry import sample_surface
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

__all__ = ["AgentConfig", "Observation", "ExploreResult", "explore_loop", "POLICIES",
           "contact_uncertainty", "select_touch", "TouchRequest", "Divergence"]

POLICIES = ("task", "uncertainty", "random", "even")


class Divergence(RuntimeError):
    """A replay asked for something the recorded run did not (or got another answer)."""


@dataclass
class AgentConfig:
    """Settings of the exploration agent (see the module doc).

    Attributes
    ----------
    touches : int
        Probe budget.
    policy : str
        One of :data:`POLICIES`.
    trust : float
        Uncertainty (m) under which a contact's model is trusted.
    trials : int
        Physics trials (a failed one is re-planned with the grasp's contacts integrated).
    fingers : int
    contact : str
        ``frictionless``, ``friction`` or ``soft``.
    mu : float
    task : str
        Task spec (:func:`planning.tasks.parse_task`, 6-D).
    param : str
        ``prism`` or ``spherical`` surface coordinates.
    max_restarts : int
        Of the state machine, per planning round.
    standoff : float
        Probe approach start outside the target (m).
    near : float
        Radius (m) around a contact the task policy looks at.
    probe_min_height : float
        Lowest probe target above the support (m).
    touch_noise : float
        The probe's position noise (m): the prism height a touched patch keeps.
    probe_reach : float
        The probe's travel (m): a probe that meets nothing sweeps this much free space.
    seed : int
    """

    touches: int = 8
    policy: str = "task"
    trust: float = 1e-3
    trials: int = 2
    fingers: int = 3
    contact: str = "friction"
    mu: float = 0.5
    task: str = "hypercube"
    param: str = "prism"
    max_restarts: int = 4
    standoff: float = 0.05
    near: float = 0.015
    probe_min_height: float = 0.005
    touch_noise: float = 5e-4
    probe_reach: float = 0.5
    seed: int = 0

    def check(self) -> AgentConfig:
        if self.policy not in POLICIES:
            raise ValueError(f"unknown policy '{self.policy}'; expected one of "
                             f"{', '.join(POLICIES)}")
        if int(self.touches) != self.touches or self.touches < 0:
            raise ValueError(f"touches must be a whole number >= 0, got {self.touches}")
        if int(self.trials) != self.trials or self.trials < 1:
            raise ValueError(f"trials must be a whole number >= 1, got {self.trials}")
        if self.trust <= 0:
            raise ValueError(f"trust must be a positive distance (m), got {self.trust}")
        if self.fingers < 2:
            raise ValueError(f"a grasp needs at least 2 fingers, got {self.fingers}")
        if self.param not in ("prism", "spherical"):
            raise ValueError(f"param must be prism or spherical, got '{self.param}'")
        return self

    def to_json(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Observation:
    """What sensing gave: ``patches`` (PatchModel, world frame), ``cones``
    (VisualCones or None), ``info`` (dict: perception's timings, warnings, counts)."""

    patches: object
    cones: object = None
    info: dict = field(default_factory=dict)


@dataclass
class TouchRequest:
    """A touch the agent asks for: approach ``origin`` (3,) toward ``target`` (3,)
    (world, m), ``reason`` (policy and why), ``contact`` (the planned contact it is for,
    or None)."""

    origin: np.ndarray
    target: np.ndarray
    reason: str
    contact: int | None = None


@dataclass
class ExploreResult:
    """The outcome of one exploration.

    Attributes
    ----------
    patches : PatchModel
        The final model (world frame).
    plan : Plan3DResult
        The last plan.
    trusted : bool
    touches : list
        Every touch integrated or tried, in order (probes and grasp contacts).
    probes_used : int
    trials : list of dict
    held : bool
    touches_to_hold : int or None
        Probes used before the trial that held.
    steps : list of dict
        The recorded step log.
    timings : dict
        Seconds per stage.
    """

    patches: object
    plan: object
    trusted: bool
    touches: list
    probes_used: int
    trials: list
    held: bool
    touches_to_hold: int | None
    steps: list
    timings: dict


def contact_uncertainty(patches, rows: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Model uncertainty (k,) (m) at contacts ``points`` (k, 3) on patch ``rows`` (k,):
    the prism height plus tilt times the distance from the patch's centroid."""
    rows = np.asarray(rows, dtype=np.int64)
    out = np.full(len(rows), np.inf)
    ok = rows >= 0
    if ok.any():
        r = rows[ok]
        d = np.linalg.norm(points[ok] - patches.centroids[r], axis=1)
        out[ok] = patches.uncertainty[r] + d * np.tan(np.minimum(patches.tilt[r], 1.5))
    return out


class _Tried:
    """Targets already asked for (a target within ``tol`` of one is not asked again)."""

    def __init__(self, tol: float = 2e-3):
        self.points: list = []
        self.tol = tol

    def has(self, p) -> bool:
        return any(np.linalg.norm(p - q) < self.tol for q in self.points)

    def add(self, p) -> None:
        self.points.append(np.asarray(p, dtype=np.float64))


def _probe_ok(patches, cfg: AgentConfig, base_z: float) -> np.ndarray:
    """Patches a probe can come at: high enough, not facing the support."""
    c = patches.centroids
    return (c[:, 2] >= base_z + cfg.probe_min_height) & (patches.normals[:, 2] > -0.5)


def _request(p, n_out, cfg, reason, contact=None) -> TouchRequest:
    p = np.asarray(p, dtype=np.float64)
    return TouchRequest(p + cfg.standoff * np.asarray(n_out), p, reason, contact)


def select_touch(policy: str, patches, problem: SpatialProblem, plan, cfg: AgentConfig,
                 tried: _Tried, rng: np.random.Generator, cones=None) -> TouchRequest | None:
    """The next touch of ``policy`` (module doc), or None when it has nothing to ask."""
    if len(patches) == 0:
        return None
    ok = _probe_ok(patches, cfg, problem.base_z)
    cen = patches.centroids
    if policy == "task":
        h = problem.surface(plan.uv)
        rows = _patch_rows(patches, problem, h.triangle)
        unc = contact_uncertainty(patches, rows, np.nan_to_num(h.points))
        for j in np.argsort(-unc, kind="stable"):
            if not (unc[j] > cfg.trust and h.valid[j]):
                continue
            if not tried.has(h.points[j]):
                return _request(h.points[j], -h.normals[j], cfg,
                                f"task: contact {j} uncertain ({unc[j] * 1e3:.1f} mm)", int(j))
            r = rows[j]  # touched there already: the patch under it, at its centre
            if r >= 0 and ok[r] and not tried.has(cen[r]):
                return _request(cen[r], patches.normals[r], cfg,
                                f"task: the patch under contact {j} ({unc[j] * 1e3:.1f} mm)",
                                int(j))
        pts = h.points[h.valid]
        if len(pts):
            d = np.min(np.linalg.norm(cen[:, None] - pts[None], axis=2), axis=1)
            cand = np.flatnonzero(ok & (d < cfg.near) & (patches.uncertainty > cfg.trust))
            for r in cand[np.argsort(-patches.uncertainty[cand], kind="stable")]:
                if not tried.has(cen[r]):
                    return _request(cen[r], patches.normals[r], cfg,
                                    f"task: near the contacts (prism "
                                    f"{patches.uncertainty[r] * 1e3:.1f} mm)")
        if cones is not None:
            bad = ~cones.contains(patches.triangles.reshape(-1, 3)).reshape(-1, 3).all(1)
            for r in np.flatnonzero(bad & ok):
                if not tried.has(cen[r]):
                    return _request(cen[r], patches.normals[r], cfg,
                                    "task: outside the visual cones")
        policy = "uncertainty"
    if policy == "uncertainty":
        order = np.lexsort((-patches.areas, -patches.uncertainty))
        for r in order:
            if ok[r] and not tried.has(cen[r]):
                return _request(cen[r], patches.normals[r], cfg,
                                f"uncertainty: largest prism "
                                f"({patches.uncertainty[r] * 1e3:.1f} mm)")
        return None
    samples, normals = _surface_samples(patches, ok, rng, 400)
    if len(samples) == 0:
        return None
    if policy == "random":
        for k in rng.permutation(len(samples)):
            if not tried.has(samples[k]):
                return _request(samples[k], normals[k], cfg, "random")
        return None
    if policy == "even":
        if not tried.points:
            d = np.linalg.norm(samples - samples.mean(0), axis=1)  # start: the farthest out
        else:
            T = np.array(tried.points)
            d = np.min(np.linalg.norm(samples[:, None] - T[None], axis=2), axis=1)
        k = int(np.argmax(d))
        if tried.has(samples[k]):
            return None
        return _request(samples[k], normals[k], cfg, "even: farthest from earlier touches")
    raise ValueError(f"unknown policy '{policy}'")


def _surface_samples(patches, ok, rng, n):
    """``n`` area-weighted points (n, 3) on the patches ``ok`` (bool rows) and the
    patches' outward normals (n, 3) there."""
    rows = np.flatnonzero(ok)
    if len(rows) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    p, k = sample_surface(patches.triangles[rows], n, rng, areas=patches.areas[rows],
                          return_index=True)
    return p, patches.normals[rows[k]]


def _patch_rows(patches, problem: SpatialProblem, tri_rows) -> np.ndarray:
    """Patch-model rows of the problem's triangle rows (-1 stays -1)."""
    tri_rows = np.asarray(tri_rows, dtype=np.int64)
    out = np.full(len(tri_rows), -1, dtype=np.int64)
    pos = {int(i): k for k, i in enumerate(patches.ids.tolist())}
    for j, t in enumerate(tri_rows.tolist()):
        if t >= 0:
            out[j] = pos.get(int(problem.ids[t]), -1)
    return out


def _plan_summary(plan, problem, patches) -> dict:
    h = problem.surface(plan.uv)
    rows = _patch_rows(patches, problem, h.triangle)
    unc = contact_uncertainty(patches, rows, np.nan_to_num(h.points))
    q = problem.evaluate(plan.uv) if len(plan.uv) else plan.quality
    return {"uv": plan.uv.tolist(), "points": h.points.tolist(),
            "normals_in": h.normals.tolist(), "patch_ids":
            [int(patches.ids[r]) if r >= 0 else -1 for r in rows.tolist()],
            "uncertainty_m": unc.tolist(), "goal": bool(plan.goal),
            "covered": bool(q.covered), "sufficient": bool(q.sufficient),
            "error2": float(q.error2), "epsilon": float(q.epsilon),
            "restarts": int(plan.restarts), "steps": int(plan.steps),
            "reachable": bool(plan.reach is not None and plan.reach.reachable),
            "hand_index": plan.hand_index}


def explore_loop(world, cfg: AgentConfig, recorder=None, progress=None) -> ExploreResult:
    """Run the agent (module doc) against ``world``; ``recorder`` (optional) gets every
    step (``model(step, patches, force_model)``, ``touch(k, request, touch, update)``,
    ``plan(round, plan, summary)``, ``trial(k, trial)``, ``step(entry)``)."""
    from graspsense.modeling.hand import HandSpec
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.modeling.spatial.touch import TouchUpdate, integrate_miss, integrate_touch
    from graspsense.planning.tasks import parse_task

    cfg.check()
    say = progress or (lambda msg: None)
    rec = recorder
    timings = {"sense_s": 0.0, "model_s": 0.0, "plan_s": 0.0, "touch_s": 0.0,
               "update_s": 0.0, "trial_s": 0.0}
    steps: list = []

    def log(entry):
        entry = dict(entry, step=len(steps))
        steps.append(entry)
        if rec is not None:
            rec.step(entry)

    t0 = time.perf_counter()
    obs = world.sense()
    timings["sense_s"] += time.perf_counter() - t0
    patches = obs.patches
    if patches is None or len(patches) == 0:
        raise ValueError("perception gave no surface to plan on (no patches)")
    say(f"model: {len(patches)} patches")
    t0 = time.perf_counter()
    hand = HandSpec(fingers=cfg.fingers)
    task = parse_task(cfg.task, dim=6)
    P = SpatialProblem(patches.triangles, ContactModel3D(cfg.contact, mu=cfg.mu), task,
                       param=cfg.param, edge_margin=hand.tip_radius, ids=patches.ids)
    P.v_range = P.side_band()
    timings["model_s"] += time.perf_counter() - t0
    if rec is not None:
        rec.model(0, patches, P.force_model)
    log({"kind": "sense", "patches": len(patches), "info": obs.info})
    rounds = [0]

    def plan(init=None, why="start"):
        t = time.perf_counter()
        pc = Planner3DConfig(n_contacts=cfg.fingers, hand=hand, seed=cfg.seed + rounds[0],
                             max_restarts=cfg.max_restarts)
        if init is not None and not P.accessible(init).all():
            init = None  # a contact fell off the surface: start afresh
        result = plan_grasp_3d(P, pc, init=init)
        timings["plan_s"] += time.perf_counter() - t
        summ = _plan_summary(result, P, patches)
        if rec is not None:
            rec.plan(rounds[0], result, summ)
        log({"kind": "plan", "round": rounds[0], "why": why,
             "resumed": init is not None, **summ})
        rounds[0] += 1
        return result, summ

    def trusted(summ) -> bool:
        return summ["goal"] and summ["reachable"] and \
            all(u <= cfg.trust for u in summ["uncertainty_m"])

    def integrate(k, touch, request_reason, carve_path=True):
        t = time.perf_counter()
        if touch.hit:
            # the way to the touched point was free: patches well before it go first
            cut = integrate_miss(patches, touch.origin, touch.direction, 1.0,
                                 hit_point=touch.point).removed if carve_path else []
            if len(patches) == 0:
                raise ValueError("a touch carved the whole model away")
            upd = integrate_touch(patches, touch.point, touch.normal, noise=cfg.touch_noise,
                                  cones=obs.cones)
            upd.removed = sorted(cut + upd.removed)
            upd.carved = list(cut)
        else:  # the probe swept free space: what the model has across it is not there
            # (as far as the probe went freely, and never below the support)
            d = np.asarray(touch.direction, dtype=np.float64)
            free = getattr(touch, "travel", None)
            reach = min(cfg.probe_reach, 0.0 if free is None else float(free))
            if d[2] < -1e-9:
                reach = min(reach, (touch.origin[2] - P.base_z) / -d[2])
            upd = integrate_miss(patches, touch.origin, d, reach) if reach > 1e-6 \
                else TouchUpdate("carve")
            if len(upd.removed) == len(P.ids):
                upd.removed = []  # never carve the whole model away
        if upd.removed or upd.added or upd.modified:
            changed = upd.added + upd.modified
            rows = [patches.index_of(pid) for pid in changed]
            P.update_surface(removed=upd.removed + upd.modified, added_ids=changed,
                             added_triangles=patches.triangles[rows] if rows else None)
        timings["update_s"] += time.perf_counter() - t
        if rec is not None:
            rec.touch(k, touch, upd)
            rec.model(k + 1, patches, P.force_model)
        log({"kind": "touch", "touch": k, "reason": request_reason, "hit": bool(touch.hit),
             "rule": upd.kind, "consistent": upd.consistent, "removed": upd.removed,
             "carved": upd.carved,
             "patches": len(patches)})

    result, summ = plan()
    touches: list = []
    tried = _Tried()
    rng = np.random.default_rng(cfg.seed + 7919)
    probes = 0
    while not trusted(summ) and probes < cfg.touches:
        req = select_touch(cfg.policy, patches, P, result, cfg, tried, rng, obs.cones)
        if req is None:
            log({"kind": "no_touch", "policy": cfg.policy})
            break
        tried.add(req.target)
        t = time.perf_counter()
        touch = world.probe(len(touches), req.origin, req.target, req.reason)
        timings["touch_s"] += time.perf_counter() - t
        say(f"touch {probes + 1}/{cfg.touches}: {req.reason}"
            f"{'' if touch.hit else ' (missed)'}")
        integrate(len(touches), touch, req.reason)
        touches.append(touch)
        probes += 1
        result, summ = plan(result.uv, why=f"after touch {len(touches) - 1}")
    is_trusted = trusted(summ)
    trials: list = []
    held, to_hold = False, None
    for k in range(cfg.trials):
        if not (summ["goal"] and summ["reachable"]):
            trials.append({"held": False, "sent": False,
                           "reason": "no reachable sufficient grasp on the model"})
            log({"kind": "trial", "trial": k, "held": False, "sent": False})
            break
        t = time.perf_counter()
        pts = np.asarray(summ["points"])
        nin = np.asarray(summ["normals_in"])
        trial, contacts = world.execute(k, pts, nin, result.reach.X_OH,
                                        result.reach.assignment, next_touch=len(touches))
        timings["trial_s"] += time.perf_counter() - t
        trial = dict(trial, grasp_points_W=pts.tolist(), grasp_contacts=len(contacts))
        trials.append(trial)
        if rec is not None:
            rec.trial(k, trial)
        log({"kind": "trial", "trial": k, "held": bool(trial.get("held")),
             "sent": bool(trial.get("sent", True)), "contacts": len(contacts)})
        say(f"trial {k + 1}: {'held' if trial.get('held') else 'not held'}")
        for c in contacts:
            # a fingertip's contact: its "ray" is only the last 2 cm of the closing
            integrate(len(touches), c, c.reason, carve_path=False)
            touches.append(c)
        if trial.get("held"):
            held, to_hold = True, probes
            break
        if k + 1 < cfg.trials:
            result, summ = plan(result.uv, why=f"after trial {k}")
    return ExploreResult(patches, result, is_trusted, touches, probes, trials, held, to_hold,
                         steps, timings)
