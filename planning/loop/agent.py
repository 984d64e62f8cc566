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
- ``world.execute(k, points, normals_in, X_WH, assignment, next_touch, joints)`` runs
  physics trial ``k`` of the grasp (world frame; ``joints``, the planner's posture per
  finger, where the hand's IK starts) and returns ``(trial dict, touches)``: the
  trial's result and the fingertips' contacts at the end of the squeeze (opportunistic
  touch), which become touches ``next_touch, next_touch + 1, ...``.

**Frames.** Perception builds the patch model in the world frame W, and the problem is
built on it as it is: the planner's "object frame" is W here, so its contacts are world
points and its palm pose ``reach.X_OH`` is the hand in the world, ``X_WH`` (what
``world.execute`` takes).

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
again while ``trials`` last (elsewhere on the surface when the re-plan comes back to
the grasp that slipped).

**Policies** (:mod:`planning.loop.policies`: ``task``, ``uncertainty``, ``random``,
``even``) share the budget and the stopping rule.

Every step is recorded (``recorder``): the model after each update, each touch with why
it was asked for, each plan round's trace, each trial; the same steps in order are what
:func:`planning.loop.explore.replay` checks a replay against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.loop.policies import (
    POLICIES,
    TouchRequest,
    TriedTargets,
    contact_uncertainty,
    patch_rows,
    select_touch,
    uncertainty_at,
)
from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

__all__ = ["AgentConfig", "Observation", "ExploreResult", "explore_loop", "POLICIES",
           "contact_uncertainty", "select_touch", "TouchRequest", "Divergence"]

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
        Uncertainty (m) under which a contact's model is trusted: a plan whose every
        contact is below it goes to its trial without further touches. The default,
        2.5 mm, is the prism height of a face vision saw well (0.6-2.5 mm on the
        development objects); in their 80 runs of the loop, the 24 plans trusted at it
        before the trusted surface was tried first all held (``docs/benchmarks.md``).
    touch_floor : float
        The ``task`` policy touches a planned contact, or a patch near the contacts, only
        where the model's uncertainty is above this (m): below it a probe (whose touch
        leaves ``touch_noise``) has little left to mend. Runs recorded before it was
        apart from ``trust`` replay with it equal to their ``trust``.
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
    touch_rules : str
        How a touch changes the model (:data:`modeling.spatial.touch.TOUCH_RULES`):
        ``local``, the local surface estimate, or ``literal``, the rules as the seed wrote
        them (the baseline; runs recorded before the estimate replay with it).
    touch_all : bool
        Spend the whole probe budget even after the plan is trusted (the protocol of
        touch-only reconstruction benchmarks, which compare the model after k touches);
        off, touching stops at a trusted plan.
    contours : bool
        Perception meshes the silhouettes' contour generators into the model
        (:mod:`perception.contours.strips`); runs recorded before replay without.
    known_surface : float
        Before a trial, a plan with a contact where the model's uncertainty
        (:func:`planning.loop.policies.contact_uncertainty`) exceeds this (m) is planned
        once more on the surface known within it (:meth:`_Exploration.on_known_surface`),
        and that plan is sent when it is a reachable goal; 0 turns it off (runs recorded
        before replay without). The default is the fingertip's radius: a contact whose
        surface may lie further off than the fingertip is wide closes on air or on the
        wrong face (in the 80 development runs of the loop every grasp that slipped had
        a contact 12-44 mm uncertain).
    trusted_first : bool
        Before the first touch, a plan that is not trusted is planned once more with every
        contact on the surface the model knows within ``trust``
        (:meth:`_Exploration.plan_within`); a reachable goal there is trusted, and goes to
        its trial untouched (off: the loop touches first, as runs recorded before it,
        which replay without).
    fallback : bool
        When a trial is due and the plan is no reachable goal (not covered and sufficient
        on the model, or the hand does not close on it), plan once more with the
        planner's fallback (:class:`planning.spatial.state_machine.Planner3DConfig`: the
        best contacts seen that the hand closes clear on) and send that, as
        ``graspsense grasp`` does; off, such a run sends nothing. Runs recorded before
        replay without.
    seed : int
    """

    touches: int = 8
    policy: str = "task"
    trust: float = 2.5e-3
    touch_floor: float = 1e-3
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
    touch_rules: str = "local"
    touch_all: bool = False
    contours: bool = True
    known_surface: float = 0.008
    trusted_first: bool = True
    fallback: bool = True
    seed: int = 0

    def check(self) -> AgentConfig:
        """Refuse a configuration out of range (the limits of
        :mod:`graspsense.modeling.base.limits`), naming the field; returns ``self`` with
        its numbers as plain ints and floats. A replayed ``run.json`` comes through
        here, so every field is checked."""
        from graspsense.modeling.base.checks import check_int, check_number, check_str
        from graspsense.modeling.base.limits import OPTIONS, REALS

        if not isinstance(self.policy, str) or self.policy not in POLICIES:
            raise ValueError(f"unknown policy '{str(self.policy)[:40]}'; expected one of "
                             f"{', '.join(POLICIES)}")
        if self.contact not in ("frictionless", "friction", "soft"):
            raise ValueError(f"contact must be frictionless, friction or soft, got "
                             f"'{str(self.contact)[:40]}'")
        for name in ("touches", "trials", "fingers", "seed"):
            setattr(self, name, check_int(getattr(self, name), name, *OPTIONS[name]))
        self.max_restarts = check_int(self.max_restarts, "max_restarts", 0, 100)
        self.trust = check_number(self.trust, "trust (m)", 1e-6, 1.0)
        self.touch_floor = check_number(self.touch_floor, "touch_floor (m)", 0.0, 1.0)
        self.mu = check_number(self.mu, "mu", *REALS["mu"])
        for name in ("standoff", "near", "probe_min_height", "touch_noise", "probe_reach",
                     "known_surface"):
            setattr(self, name, check_number(getattr(self, name), f"{name} (m)", 0.0, 10.0))
        self.task = check_str(self.task, "task", 4096)
        from graspsense.planning.tasks import parse_task

        parse_task(self.task, dim=6)  # refused now, not after the run has started
        from graspsense.modeling.spatial.touch import TOUCH_RULES

        if not isinstance(self.touch_rules, str) or self.touch_rules not in TOUCH_RULES:
            raise ValueError(f"unknown touch rules '{str(self.touch_rules)[:40]}'; expected "
                             f"one of {', '.join(TOUCH_RULES)}")
        if self.param not in ("prism", "spherical"):
            raise ValueError(f"param must be prism or spherical, got '{self.param}'")
        if not isinstance(self.touch_all, bool):
            raise ValueError(f"touch_all must be true or false, got '{str(self.touch_all)[:40]}'")
        for name in ("contours", "fallback", "trusted_first"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got "
                                 f"'{str(getattr(self, name))[:40]}'")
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
    problem : SpatialProblem
        The problem the last plan was made on (kept current with the model).
    stop_reason : str
        Why touching ended: ``trusted`` (the plan was trusted), ``budget`` (the probe
        budget ran out first), ``no_target`` (the policy had nowhere left to touch) or,
        with ``touch_all``, ``budget_spent`` (the whole budget, as asked).
    """

    __repr__ = short_repr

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
    problem: object = None
    stop_reason: str = ""


def _plan_summary(plan, problem, patches) -> dict:
    h = problem.surface(plan.uv)
    rows = patch_rows(patches, problem, h.triangle)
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


class _Exploration:
    """One run of the agent: the state the loop's stages share (the model, the problem,
    the plan, the touches, the log) and the stages as methods."""

    def __init__(self, world, cfg: AgentConfig, recorder, progress):
        self.world, self.cfg, self.rec = world, cfg, recorder
        self.say = progress or (lambda msg: None)
        self.timings = {"sense_s": 0.0, "model_s": 0.0, "plan_s": 0.0, "touch_s": 0.0,
                        "update_s": 0.0, "trial_s": 0.0}
        self.steps: list = []
        self.touches: list = []
        self.trials: list = []
        self.rounds = 0
        self.probes = 0
        self.why = ""  # why the current plan was made (its round's reason)

    def log(self, entry) -> None:
        entry = dict(entry, step=len(self.steps))
        self.steps.append(entry)
        if self.rec is not None:
            self.rec.step(entry)

    def sense(self) -> None:
        """The world's first observation, and the problem on its patch model."""
        from graspsense.modeling.hand import HandSpec
        from graspsense.planning.spatial.scenario import SpatialScenario

        cfg = self.cfg
        t0 = time.perf_counter()
        self.obs = self.world.sense()
        self.timings["sense_s"] += time.perf_counter() - t0
        self.patches = self.obs.patches
        if self.patches is None or len(self.patches) == 0:
            raise ValueError("perception gave no surface to plan on (no patches)")
        self.say(f"model: {len(self.patches)} patches")
        t0 = time.perf_counter()
        self.hand = HandSpec(fingers=cfg.fingers)
        scenario = SpatialScenario.for_hand(self.hand, contact=cfg.contact, mu=cfg.mu,
                                            task=cfg.task, param=cfg.param)
        self.P = scenario.problem(self.patches.triangles, ids=self.patches.ids)
        self.timings["model_s"] += time.perf_counter() - t0
        if self.rec is not None:
            self.rec.model(0, self.patches, self.P.force_model)
        self.log({"kind": "sense", "patches": len(self.patches), "info": self.obs.info})

    def plan(self, init=None, why: str = "start", fallback: bool = False,
             restarts: int | None = None) -> None:
        """A planning round, resumed from ``init`` (k, 2) when its contacts still lie on
        the surface; with the planner's ``fallback`` only for the last word before a
        trial (:meth:`execute`)."""
        cfg, P = self.cfg, self.P
        t = time.perf_counter()
        # rounds between touches plan without the fallback: they resume from the best
        # contacts, not from a fallback's (with it in every round the loop held 23 of the
        # 40 development objects, 28 without)
        pc = Planner3DConfig(n_contacts=cfg.fingers, hand=self.hand,
                             seed=cfg.seed + self.rounds,
                             max_restarts=cfg.max_restarts if restarts is None else restarts,
                             fallback=fallback)
        if init is not None and not P.accessible(init).all():
            init = None  # a contact fell off the surface: start afresh
        result = plan_grasp_3d(P, pc, init=init)
        self.timings["plan_s"] += time.perf_counter() - t
        self._planned(result, _plan_summary(result, P, self.patches), why,
                      resumed=init is not None, **({"fallback": True} if fallback else {}))

    def _planned(self, result, summ: dict, why: str, **extra) -> None:
        """Take a planning round's result: recorded, logged, the round counted."""
        self.result, self.summ, self.why = result, summ, why
        if self.rec is not None:
            self.rec.plan(self.rounds, result, summ)
        self.log({"kind": "plan", "round": self.rounds, "why": why, **extra, **summ})
        self.rounds += 1

    def trusted(self) -> bool:
        s = self.summ
        return s["goal"] and s["reachable"] and \
            all(u <= self.cfg.trust for u in s["uncertainty_m"])

    def integrate(self, touch, reason: str, carve_path: bool = True) -> None:
        """Fold touch ``len(self.touches)`` into the model and the problem."""
        from graspsense.modeling.spatial.refine import fold_touch, force_change

        k, P, patches = len(self.touches), self.P, self.patches
        t = time.perf_counter()
        upd = fold_touch(patches, touch, carve=carve_path, reach=self.cfg.probe_reach,
                         floor_z=P.base_z, cones=self.obs.cones, noise=self.cfg.touch_noise,
                         rules=self.cfg.touch_rules)
        if upd.removed or upd.added or upd.modified:
            change = force_change(patches, upd)
            P.update_surface(removed=change["removed"], added_ids=change["added_ids"],
                             added_triangles=change["added_tris"])
        self.timings["update_s"] += time.perf_counter() - t
        if self.rec is not None:
            self.rec.touch(k, touch, upd)
            self.rec.model(k + 1, patches, P.force_model)
        self.log({"kind": "touch", "touch": k, "reason": reason, "hit": bool(touch.hit),
                  "rule": upd.kind, "consistent": upd.consistent, "removed": upd.removed,
                  "carved": upd.carved, "patches": len(patches)})
        self.touches.append(touch)

    def probe_until_trusted(self) -> None:
        """Touch where the policy asks while the plan is not trusted and the budget lasts,
        re-planning after each touch."""
        cfg = self.cfg
        tried = TriedTargets()
        rng = np.random.default_rng(cfg.seed + 7919)
        self.stop_reason = "budget"
        if cfg.trusted_first and not cfg.touch_all and not self.trusted():
            self.plan_within(cfg.trust, f"on the surface trusted within {cfg.trust * 1e3:g} mm")
        while (cfg.touch_all or not self.trusted()) and self.probes < cfg.touches:
            req = select_touch(cfg.policy, self.patches, self.P, self.result, cfg, tried, rng,
                               self.obs.cones)
            if req is None:
                self.log({"kind": "no_touch", "policy": cfg.policy})
                self.stop_reason = "no_target"
                break
            tried.add(req.target)
            t = time.perf_counter()
            touch = self.world.probe(len(self.touches), req.origin, req.target, req.reason)
            self.timings["touch_s"] += time.perf_counter() - t
            self.say(f"touch {self.probes + 1}/{cfg.touches}: {req.reason}"
                     f"{'' if touch.hit else ' (missed)'}")
            self.integrate(touch, req.reason)
            self.probes += 1
            self.plan(self.result.uv, why=f"after touch {len(self.touches) - 1}")

    def trial(self, k: int) -> bool:
        """Physics trial ``k`` of the current plan; the fingers' contacts are folded in.
        Returns whether the grasp held. The trial's record says whether the plan sent was
        a goal on the model (``goal``) or the fallback's best, and why it was planned
        (``planned``: the planning round's reason, e.g. on the known surface)."""
        summ, result = self.summ, self.result
        t = time.perf_counter()
        pts = np.asarray(summ["points"])
        nin = np.asarray(summ["normals_in"])
        X_WH = result.reach.X_OH  # the model's frame is the world (module doc, Frames)
        trial, contacts = self.world.execute(k, pts, nin, X_WH,
                                             result.reach.assignment,
                                             next_touch=len(self.touches),
                                             joints=result.reach.joints)
        self.timings["trial_s"] += time.perf_counter() - t
        trial = dict(trial, grasp_points_W=pts.tolist(), grasp_contacts=len(contacts),
                     goal=bool(summ["goal"]), planned=self.why)
        self.trials.append(trial)
        if self.rec is not None:
            self.rec.trial(k, trial)
        self.log({"kind": "trial", "trial": k, "held": bool(trial.get("held")),
                  "sent": bool(trial.get("sent", True)), "contacts": len(contacts)})
        self.say(f"trial {k + 1}: {'held' if trial.get('held') else 'not held'}")
        for c in contacts:
            # a fingertip's contact: its "ray" is only the last 2 cm of the closing
            self.integrate(c, c.reason, carve_path=False)
        return bool(trial.get("held"))

    def failed_before(self, summ: dict) -> bool:
        """Whether a plan's contacts (its summary's ``points``) are those of a trial that
        did not hold: each within a fingertip's radius of one of that grasp's, and each
        of those within it of one of the plan's. Re-planned from the contacts that
        slipped, on a model their touches changed little, the planner comes back to the
        same grasp; sent again, it slipped again in 4 of the 6 such runs over 144
        development runs (a different grasp held in 6 of 9)."""
        pts = np.asarray(summ["points"], dtype=np.float64).reshape(-1, 3)
        return bool(len(pts)) and any(same_contacts(pts, old, self.hand.tip_radius)
                                      for old in self._slipped())

    def _slipped(self) -> list:
        """The contact points (F, 3) of each trial sent that did not hold (world, m)."""
        return [np.asarray(t["grasp_points_W"], dtype=np.float64).reshape(-1, 3)
                for t in self.trials if not t.get("held") and t.get("sent", True)
                and len(t.get("grasp_points_W", ()))]

    def on_known_surface(self, k: int) -> None:
        """Before trial ``k``: when a contact of the plan lies where the model is
        uncertain by more than ``cfg.known_surface``, plan once more on the surface known
        within it (:meth:`plan_within`)."""
        thr = self.cfg.known_surface
        if thr <= 0 or max(self.summ["uncertainty_m"], default=0.0) <= thr:
            return
        self.plan_within(thr, f"trial {k} on the surface known within {thr * 1e3:g} mm")

    def _plan_where(self, ok, fallback: bool = True):
        """A plan from fresh starts with four times the restarts, every contact where
        ``ok(point, triangle)`` allows (the problem's ``surface_ok``): ``(result,
        summary)``, both None when it allows no start."""
        cfg, P = self.cfg, self.P
        pc = Planner3DConfig(n_contacts=cfg.fingers, hand=self.hand, fallback=fallback,
                             seed=cfg.seed + self.rounds, max_restarts=4 * cfg.max_restarts)
        from graspsense.planning.spatial.problem import NoAccessibleSurface

        t = time.perf_counter()
        P.surface_ok = ok
        try:
            result = plan_grasp_3d(P, pc)
        except NoAccessibleSurface:  # too little of the surface allowed for a start
            result = None
        finally:
            P.surface_ok = None
        self.timings["plan_s"] += time.perf_counter() - t
        return result, None if result is None else _plan_summary(result, P, self.patches)

    def plan_within(self, thr: float, why: str) -> None:
        """Plan once more with every contact held to where the model's uncertainty is at
        most ``thr`` (m), and take that plan if it is a reachable goal there and no grasp
        that slipped (:meth:`failed_before`); else the plan stays as it was (logged as
        ``known_surface``, the plan not recorded)."""
        at = uncertainty_at(self.patches, self.P)
        result, summ = self._plan_where(lambda p, tri: at(p, tri) <= thr)
        if summ is not None and summ["goal"] and summ["reachable"] \
                and max(summ["uncertainty_m"]) <= thr and not self.failed_before(summ):
            self._planned(result, summ, why, resumed=False)
            return
        self.log({"kind": "known_surface", "round": self.rounds, "why": why, "taken": False,
                  **({"start": False} if summ is None else
                     {"goal": summ["goal"], "reachable": summ["reachable"],
                      "uncertainty_m": summ["uncertainty_m"]})})

    def plan_elsewhere(self, k: int) -> bool:
        """Before trial ``k``, the plan being a grasp that slipped: plan with every contact
        farther than a fingertip's radius from each contact of the trials that did not
        hold, and take that plan when the hand closes on it and it is a goal (or, with
        ``cfg.fallback``, the fallback's contacts). Returns whether it was taken (when not,
        logged as ``elsewhere``)."""
        slipped, tol = np.concatenate(self._slipped()), self.hand.tip_radius

        def away(p, tri) -> bool:
            return bool(np.min(np.linalg.norm(slipped - p, axis=1)) > tol)

        why = f"trial {k} elsewhere: the grasp of a trial that did not hold came back"
        result, summ = self._plan_where(away, fallback=self.cfg.fallback)
        if summ is not None and summ["reachable"] and (summ["goal"] or self.cfg.fallback):
            self._planned(result, summ, why, resumed=False)
            return True
        self.log({"kind": "elsewhere", "round": self.rounds, "why": why, "taken": False,
                  **({"start": False} if summ is None else
                     {"goal": summ["goal"], "reachable": summ["reachable"]})})
        return False

    def execute(self) -> tuple[bool, int | None]:
        """Trials while they last, re-planning after one that did not hold: (held,
        probes used before the trial that held). A plan that is no reachable goal when
        its trial is due is planned once more with the fallback (``cfg.fallback``), with
        four times the restarts (the last search before a trial), and sent when the hand
        closes on it. A plan whose contacts are those of a trial that did not hold
        (:meth:`failed_before`) is first planned elsewhere (:meth:`plan_elsewhere`), and
        the known surface's plan may not bring it back."""
        for k in range(self.cfg.trials):
            moved = self.failed_before(self.summ) and self.plan_elsewhere(k)
            if self.cfg.fallback and not moved and not (self.summ["goal"]
                                                        and self.summ["reachable"]):
                self.plan(self.result.uv, why=f"fallback for trial {k}", fallback=True,
                          restarts=4 * self.cfg.max_restarts)
            self.on_known_surface(k)
            if not (self.summ["reachable"] and (self.summ["goal"] or self.cfg.fallback)):
                self.trials.append({"held": False, "sent": False,
                                    "reason": "no reachable sufficient grasp on the model"})
                self.log({"kind": "trial", "trial": k, "held": False, "sent": False})
                break
            if self.trial(k):
                return True, self.probes
            if k + 1 < self.cfg.trials:
                self.plan(self.result.uv, why=f"after trial {k}")
        return False, None


def same_contacts(a, b, tol: float) -> bool:
    """Whether contact points ``a`` (n, 3) and ``b`` (m, 3) (m) are one grasp: every point
    of each within ``tol`` (m) of some point of the other."""
    d = np.linalg.norm(np.asarray(a)[:, None, :] - np.asarray(b)[None, :, :], axis=2)
    return bool((d.min(axis=1) <= tol).all() and (d.min(axis=0) <= tol).all())


def explore_loop(world, cfg: AgentConfig, recorder=None, progress=None) -> ExploreResult:
    """Run the agent (module doc) against ``world``; ``recorder`` (optional) gets every
    step (``model(step, patches, force_model)``, ``touch(k, request, touch, update)``,
    ``plan(round, plan, summary)``, ``trial(k, trial)``, ``step(entry)``)."""
    cfg.check()
    run = _Exploration(world, cfg, recorder, progress)
    run.sense()
    run.plan()
    run.probe_until_trusted()
    is_trusted = run.trusted()
    if cfg.touch_all and run.stop_reason == "budget":
        run.stop_reason = "budget_spent"
    elif is_trusted and not cfg.touch_all:
        run.stop_reason = "trusted"
    held, to_hold = run.execute()
    return ExploreResult(run.patches, run.result, is_trusted, run.touches, run.probes,
                         run.trials, held, to_hold, run.steps, run.timings, run.P,
                         run.stop_reason)
