"""The spatial state machine: Pregrasp, then graduated Contact Geometry, then the check
(docs/design.md section 7, in 3-D).

States: ``PREGRASP`` (the hand frame, 6 DOFs, fingers closing onto the surface),
``CONTACT_GEOMETRY`` (one stage of the harmonic schedule per entry), ``CHECK`` (the goal
on the true geometry), ``RESTART`` (a fresh seeded start), ``DONE``/``FAILED``
(terminal; FAILED returns the best grasp seen: anytime). Events: ``START``,
``CONVERGED``, ``HARMONICS_RAISED``, ``GOAL_REACHED``, ``STALLED``, ``BUDGET_SPENT``,
``RESTARTED`` and ``CONSTRAINT_HIT`` (with a hand: the start is out of its reach). With a
hand, a goal leads to ``MANIPULABILITY`` (contacts held, the palm moved to the best hand
index, :func:`planning.spatial.manipulability.improve_hand_pose`), or with ``refine="pka"`` to
``PKA`` (the palm moved until the fingers' force axes best serve the task,
:func:`planning.spatial.pka.align_pka`), before ``DONE``. Every
transition is traced with the contacts, errors and harmonics; pre- and postconditions
(contacts accessible on entry to and exit from a behaviour) raise
:class:`StateMachineError` when broken.

**Pregrasp.** The hand frame ``H`` (origin ``c``, axes ``R``) closes ``F`` fingers in its
xy-plane: finger ``f`` approaches along ``-(cos psi_f, sin psi_f, 0)`` in ``H``,
``psi_f = 2 pi f / F``, from outside the object, and touches where that ray first meets
the surface. The behaviour moves one of the six DOFs (translation along the three axes,
rotation about them) at a time by a step, keeping the move with the largest predicted
reduction of the task error ``E^2`` on the true surface, halving the steps when none
helps. Its contacts, mapped to ``(u, v)``, start Contact Geometry.

**The hand.** Given a hand (``Planner3DConfig.hand``), starts are shaped like it
(contacts ``2 pi / F`` apart in azimuth, at one height); Pregrasp's contacts are kept
only if the hand reaches them (else the start's own, if it reaches those), and a start
of which the hand reaches neither restarts the machine. Otherwise the palm pose and
finger assignment found (:func:`planning.spatial.reach.reach`) become the contact ranges of
Contact Geometry (:class:`planning.spatial.reach.FingerReach`): a contact only moves where its
finger reaches.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.machine import Machine, StateMachineError
from graspsense.planning.spatial.behaviours import contact_geometry_3d
from graspsense.planning.spatial.pregrasp import pregrasp
from graspsense.planning.spatial.problem import SpatialProblem, axis_rotation

__all__ = ["Planner3DConfig", "Plan3DResult", "plan_grasp_3d",
           "stage_step", "StateMachineError", "STATES_3D"]

STATES_3D = ("PREGRASP", "CONTACT_GEOMETRY", "CHECK", "MANIPULABILITY", "PKA", "RESTART",
             "DONE", "FAILED")


@dataclass
class Planner3DConfig:
    """Settings of the spatial state machine.

    Attributes
    ----------
    n_contacts : int
        Fingers (contacts).
    rule : {"steepest", "least"}
    graduated : bool
        Climb the harmonic schedule (else only the final model).
    stop_at_goal : bool
    max_restarts : int
    max_steps : int
        Bound on Contact Geometry steps per stage.
    stage_tol : float
        Convergence tolerance (largest proposed step, in periods) of the stages below the
        final one; the final stage converges to ``1e-4``. A low stage only has to bring
        the contacts into the right basin for the next: converging it finely spends
        steps on a model that the next stage replaces.
    use_pregrasp : bool
        Start from a Pregrasp hand pose (else seeded random contacts).
    hand : HandSpec or None
        With a hand, each start's contacts must be reachable (:func:`planning.spatial.reach.reach`)
        or the machine restarts; Contact Geometry then keeps every contact where its
        finger reaches from that palm pose.
    refine : {"manipulability", "pka"}
        With a hand, the palm refinement after a goal: the best hand index, or the PKA
        wrenches best aligned with the task (:func:`planning.spatial.pka.align_pka`).
    fallback : bool
        With a hand, a run that ends short of its goal returns the best contacts the hand
        closes on (``_Machine._fallback``); off, the best contacts seen and the palm of
        the start they came from, its closing unchecked (for a caller that resumes the
        search from them and executes only goals, as the closed loop does).
    seed : int
    """

    n_contacts: int = 3
    rule: str = "steepest"
    graduated: bool = True
    stop_at_goal: bool = True
    max_restarts: int = 10
    max_steps: int = 300
    stage_tol: float = 2e-2
    use_pregrasp: bool = True
    hand: object = None
    refine: str = "manipulability"
    fallback: bool = True
    seed: int = 0


@dataclass
class Plan3DResult:
    """A spatial plan.

    Attributes
    ----------
    uv : ndarray, shape (n, 2)
    points, normals : ndarray, shape (n, 3)
        Contacts on the true surface (object frame, m) and inward normals.
    quality : GraspQuality
    goal : bool
    steps, restarts : int
    time_s, time_to_goal_s : float, float or None
    trace : list of dict
    paths : list of list of (u, v)
    hand_pose : ndarray, shape (4, 4) or None
        The last Pregrasp frame ``X_OH``.
    reach : Reach or None
        With a hand: the palm pose and finger assignment the contacts were kept
        reachable from (after the Manipulability behaviour).
    hand_index : float or None
        With a hand: the parallel-resistance hand index of the final palm pose.
    hand_index_trace : list of float
        The hand index after each Manipulability move.
    """

    __repr__ = short_repr

    uv: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    quality: object
    goal: bool
    steps: int
    restarts: int
    time_s: float
    time_to_goal_s: float | None
    trace: list = field(default_factory=list)
    paths: list = field(default_factory=list)
    hand_pose: np.ndarray | None = None
    reach: object = None
    hand_index: float | None = None
    hand_index_trace: list = field(default_factory=list)


def stage_step(harmonics) -> float:
    """Largest Contact Geometry step (in periods) on a model of ``harmonics`` (M, N): a
    quarter of its shortest wavelength, ``1 / (4 min(M, N))``, and never below 1/16 (the
    final stage's). The 1-harmonic model varies on the scale of the whole period, and its
    first-order model holds over a quarter of it; capping its steps at the final stage's
    1/16 made the first stage walk around the object in many small steps."""
    return max(1 / 16, 1 / (4 * max(1, min(int(harmonics[0]), int(harmonics[1])))))


class _Machine(Machine):
    def __init__(self, problem: SpatialProblem, cfg: Planner3DConfig, init):
        self.p, self.cfg = problem, cfg
        self.rng = np.random.default_rng(cfg.seed)
        self.t0 = time.perf_counter()
        self.trace: list = []
        self.steps = self.restarts = 0
        self.time_to_goal = None
        self.best = None
        self.best_reach = None
        self._blocked: set = set()  # goals the hand cannot close on (their uv bytes)
        self._per_palm: dict = {}  # id(reach) -> [(key, uv, quality, reach)], best first
        self.hand_pose = None
        self.hand_index = None
        self.hand_index_trace: list = []
        self.pka_trace: list = []
        self._last = None
        self.schedule = problem.schedule() if cfg.graduated else [problem.harmonics]
        self.stage = 0
        self.reach = None
        problem.reach = None
        n = cfg.n_contacts
        if init is not None:
            uv = problem.wrap(init)
            if len(uv) != n:
                raise ValueError(f"init gives {len(uv)} contacts, expected {n}")
            bad = np.flatnonzero(~problem.accessible(uv))
            if len(bad):
                raise ValueError(f"initial contact {bad[0]} is inaccessible")
            self.uv = uv
            self.state = "CONTACT_GEOMETRY"
        else:
            self.uv = self._random_start()
            self.state = "PREGRASP" if cfg.use_pregrasp else "CONTACT_GEOMETRY"
        self.paths = [[tuple(x)] for x in self.uv.tolist()]
        self._consider(self.uv)

    def _random_start(self):
        n = self.cfg.n_contacts
        if self.cfg.hand is None:
            return np.array([self.p.sample(self.rng, j) for j in range(n)])
        # shaped like the hand: its fingers close from 2 pi / F apart, at one height
        pv = self.p.periods[1]
        v0, v1 = self.p.v_range if self.p.v_range is not None else (0.0, pv)
        f = self.cfg.hand.fingers
        for _ in range(100):
            u0 = self.rng.uniform(0, 2 * np.pi)
            v = self.rng.uniform(v0 + 0.02 * pv, v1 - 0.02 * pv)
            try:
                return np.array([self.p.sample(self.rng, j, tries=40,
                                               u=u0 + 2 * np.pi * j / f, v=v)
                                 for j in range(n)])
            except ValueError:
                continue  # that height is not accessible all round: another
        return np.array([self.p.sample(self.rng, j) for j in range(n)])

    def _quality(self, uv):
        """The grasp quality at ``uv``, remembered for the last coordinates asked: the
        machine asks again for the same contacts (the stop test and the stage's end, the
        last stage and the run's end)."""
        key = uv.tobytes()
        if self._last is None or self._last[0] != key:
            self._last = (key, self.p.evaluate(uv, with_efficiency=False))
        return self._last[1]

    def _consider(self, uv):
        q = self._quality(uv)
        key = (q.goal, q.sufficient, -q.residual2)
        if self.cfg.hand is not None and (self.reach is None
                                          or uv.tobytes() in self._blocked):
            key = (False, False, -np.inf)  # not (yet) a grasp the hand closes on
        if self.best is None or key > self.best[0]:
            self.best = (key, uv.copy(), q)
            self.best_reach = self.reach
        if key[2] > -np.inf and self.reach is not None:  # the best per palm (_fallback)
            kept = self._per_palm.setdefault(id(self.reach), [])
            if uv.tobytes() not in {c[1].tobytes() for c in kept}:
                kept.append((key, uv.copy(), q, self.reach))
                kept.sort(key=lambda c: c[0], reverse=True)
                del kept[self.FALLBACK_PER_PALM:]
        if q.goal and self.time_to_goal is None:
            self.time_to_goal = time.perf_counter() - self.t0
        return q

    def _record(self, event, nxt, q):
        self.trace.append({
            "step": self.steps, "state": self.state, "event": event, "next": nxt,
            "contacts": self.uv.tolist(), "error2": q.error2, "residual2": q.residual2,
            "covered": q.covered, "sufficient": q.sufficient,
            "harmonics": list(self.schedule[min(self.stage, len(self.schedule) - 1)]),
            "restarts": self.restarts, "hand_index": self.hand_index,
            "t": time.perf_counter() - self.t0})
        self._check_contacts(self.state, "exit")
        self.state = nxt
        self._check_contacts(nxt, "entry")

    def _check_contacts(self, state, when):
        if state in ("CONTACT_GEOMETRY", "CHECK") and not self.p.accessible(self.uv).all():
            raise StateMachineError(f"{state} {when}: a contact is inaccessible")

    def run(self) -> Plan3DResult:
        self._record("START", self.state, self._consider(self.uv))
        self._run_states()
        if self.state == "DONE":
            uv, q, reach_used = self.uv.copy(), self._consider(self.uv), self.reach
        else:
            uv, q, reach_used = self._fallback()
        h = self.p.surface(uv)
        self.p.reach = None
        return Plan3DResult(uv, h.points, h.normals, q, bool(q.goal), self.steps,
                            self.restarts, time.perf_counter() - self.t0, self.time_to_goal,
                            self.trace, self.paths, self.hand_pose, reach_used,
                            self.hand_index, self.hand_index_trace)

    #: A run that ended short of its goal keeps the best contacts of each palm (so many
    #: per palm) and tries so many of them, best first (:meth:`_fallback`).
    FALLBACK_PER_PALM = 3
    FALLBACK_TRIES = 4
    #: Random contact sets the fallback draws (of each kind, per round) when no
    #: sufficient contacts of its palms close, how many of each round's sufficient ones
    #: (largest epsilon first) it tries, and how many rounds it draws before it turns to
    #: contacts without force closure (:meth:`_fallback`).
    FALLBACK_SAMPLES = 300
    FALLBACK_SAMPLE_TRIES = 10
    FALLBACK_ROUNDS = 4

    def _fallback(self):
        """``(uv, quality, reach)`` of a run that ended short of its goal.

        Without a hand: the best contacts seen. With one, each palm (one per start the hand
        reached) kept its contacts where the fingertips reach, but not their closing: from
        the approach posture of a moved contact a tip may start inside the object (on a
        2 cm slab, a fingertip set 2 cm back from one face lies in the other) and knock it
        over before any finger touches. So candidates get their fingers solved again and
        their closing checked (:meth:`_closing_reach`), in this order, and the first that
        closes is returned:

        1. the palms' sufficient contacts (force closure on the problem's surface), best
           first (at most :attr:`FALLBACK_TRIES`);
        2. else sufficient sets drawn at random (:meth:`_sufficient_samples`), the largest
           epsilon first, each at the best palm pose that closes on it, in up to
           :attr:`FALLBACK_ROUNDS` rounds of fresh draws, each a step (on a flat object
           few random sets have force closure, and fewer of those are in the hand's
           reach). Contact Geometry descends the task's summed projections, which can be
           nearly covered with every contact pushing one way: on 64 development objects'
           ground truth, 10 of the 11 grasps that failed in the trial were such
           fallbacks, with epsilon 0;
        3. else the palms' other contacts, best first (:attr:`FALLBACK_TRIES`).

        Each step tries its candidates closing clear, then with the fingertips let graze,
        before the next (a tip's sphere may start up to half its radius into the surface:
        on the 40 development objects, two seeds, 3 runs found no palm closing clear, and
        grazing all 80 held): a goal that closes grazing beats a random set.
        When none closes even so: the best contacts, unreachable.
        """
        _, uv, q = self.best
        if self.cfg.hand is None or not self.cfg.fallback:
            return uv, q, self.best_reach
        from graspsense.planning.spatial.reach import Reach

        cands = sorted((c for kept in self._per_palm.values() for c in kept
                        if c[1].tobytes() not in self._blocked),
                       key=lambda c: c[0], reverse=True)

        def steps():  # (uv, quality or None, palm or None), drawn only when reached
            yield [c[1:] for c in cands if c[0][1]][:self.FALLBACK_TRIES]
            rng = np.random.default_rng([self.cfg.seed, 1])
            for _ in range(self.FALLBACK_ROUNDS):
                yield [(suv, None, None) for suv in self._sufficient_samples(rng)]
            yield [c[1:] for c in cands if not c[0][1]][:self.FALLBACK_TRIES]

        for step in steps():
            for clearance in (0.0, -0.5 * self.cfg.hand.tip_radius):
                for cuv, cq, r in step:
                    got = self._closing_reach(cuv, r, clearance)
                    if got is not None and got.reachable:
                        return cuv, self._quality(cuv) if cq is None else cq, got
        r = self.best_reach
        return uv, q, None if r is None else Reach(False, r.X_OH, r.assignment, r.residuals,
                                                   r.joints)

    def _sufficient_samples(self, rng) -> list:
        """The :attr:`FALLBACK_SAMPLE_TRIES` sufficient sets of largest epsilon among
        :attr:`FALLBACK_SAMPLES` random sets shaped like the hand, as its starts are, and as
        many drawn uniformly over the accessible surface
        (:mod:`planning.spatial.sampling`), drawn from ``rng`` (a Generator; the fallback's
        own, seeded by the run's seed, so each round draws afresh). Any palm may take
        them: the last palm's finger ranges are lifted first."""
        from graspsense.planning.spatial import sampling

        self.p.reach = None
        n = self.cfg.n_contacts
        sets = [sampling.hand_shaped_sets(self.p, n, self.cfg.hand.fingers,
                                          self.FALLBACK_SAMPLES, rng),
                sampling.uniform_sets(self.p, n, self.FALLBACK_SAMPLES, rng)]
        ranked = sampling.rank_sufficient(self.p, np.concatenate(sets))
        return [uv for _, uv in ranked[:self.FALLBACK_SAMPLE_TRIES]]

    def _closing_reach(self, uv, r, clearance: float = 0.0):
        """The palm ``r``'s fingers solved again for contacts ``uv`` when they close
        ``clearance`` (m) clear (:func:`planning.spatial.reach.closes_clear`), else (or
        with ``r`` None) the best palm pose that does (:func:`planning.spatial.reach.reach`,
        unreachable when none); None when a contact misses the surface."""
        from graspsense.modeling.hand import solve_hand
        from graspsense.planning.spatial.reach import Reach, closes_clear, reach

        h = self.p.surface(uv)
        if not h.valid.all():
            return None
        hand = self.cfg.hand
        if r is None:
            return reach(h.points, h.normals, hand, triangles=self.p.triangles,
                         clearance=clearance)
        sols = solve_hand(hand, r.X_OH, h.points, -h.normals, r.assignment, q0=r.joints)
        joints = [None if x is None else x.q for x in sols]
        if all(x is None or x.reachable for x in sols) and closes_clear(
                hand, r.X_OH, r.assignment, h.points, h.normals, joints, self.p.triangles,
                clearance):
            return Reach(True, r.X_OH, r.assignment,
                         [None if x is None else float(x.residual) for x in sols], joints)
        return reach(h.points, h.normals, hand, triangles=self.p.triangles,
                     clearance=clearance)

    def _pregrasp(self):
        p = self.p
        c = p.origin.copy()
        X = np.eye(4)
        X[:3, :3] = axis_rotation(2, self.rng.uniform(0, 2 * np.pi))
        X[:3, 3] = c + self.rng.normal(0, 0.1 * p.rho, 3)
        X, pts, nrm, e, it = pregrasp(p, X, self.cfg.n_contacts)
        self.steps += it
        self.hand_pose = X
        start = self.uv.copy()
        moved = False
        if np.isfinite(e):
            u, v = p.param.uv(pts)
            uv = p.wrap(np.c_[u, v])
            if p.accessible(uv).all():
                self.uv, moved = uv, True
        ok = self._fix_reach()
        if not ok and moved:  # the hand cannot take Pregrasp's contacts: try the start's
            self.uv, moved = start, False
            ok = self._fix_reach()
        if moved:
            for j, x in enumerate(self.uv.tolist()):
                self.paths[j].append(tuple(x))
        if not ok:
            self._out_of_reach()
            return
        q = self._consider(self.uv)
        if q.goal and self.cfg.stop_at_goal:
            self._record("GOAL_REACHED", self._after_goal(), q)
        else:
            self._record("CONVERGED", "CONTACT_GEOMETRY", q)

    def _out_of_reach(self):
        """The hand reaches neither start: restart while the budget lasts."""
        nxt = "RESTART" if self.restarts < self.cfg.max_restarts else "FAILED"
        self._record("CONSTRAINT_HIT", nxt, self._consider(self.uv))

    def _fix_reach(self) -> bool:
        """With a hand: solve the palm for the current contacts and, if every finger
        reaches, keep Contact Geometry within that reach."""
        if self.cfg.hand is None:
            return True
        from graspsense.planning.spatial.reach import FingerReach, reach

        h = self.p.surface(self.uv)
        if not h.valid.all():
            return False
        r = reach(h.points, h.normals, self.cfg.hand, triangles=self.p.triangles)
        if not r.reachable:
            return False
        fingers = FingerReach(self.cfg.hand, r)
        before, self.p.reach = self.p.reach, fingers
        if not self.p.accessible(self.uv).all():
            # the palm's solve and the fingers' reach test disagree at the edge of the
            # workspace: a contact the solve reached, the reach test refuses; keep Contact
            # Geometry's contacts inside what it will be held to, so treat it as unreached
            self.p.reach = before
            return False
        self.reach = r
        return True

    def _contact_geometry(self):
        if self.cfg.hand is not None and self.reach is None and not self._fix_reach():
            self._out_of_reach()
            return
        q = self._consider(self.uv)
        if q.goal and self.cfg.stop_at_goal:  # a start (or restart) already sufficient
            self._record("GOAL_REACHED", self._after_goal(), q)
            return
        k = self.schedule[self.stage]
        final = self.stage + 1 == len(self.schedule)
        res = contact_geometry_3d(self.p, self.uv, self.p.model(k), rule=self.cfg.rule,
                                  max_steps=self.cfg.max_steps, max_step=stage_step(k),
                                  step_tol=1e-4 if final else self.cfg.stage_tol,
                                  stop=self._stop)
        self.steps += res.steps
        self.uv = res.uv
        for j, u, v in res.path:
            self.paths[j].append((u, v))
        q = self._consider(self.uv)
        if res.stopped or (q.goal and self.cfg.stop_at_goal):
            self._record("GOAL_REACHED", self._after_goal(), q)
        elif not final:
            self._record("HARMONICS_RAISED", "CONTACT_GEOMETRY", q)
            self.stage += 1
        else:
            self._record("CONVERGED", "CHECK", q)

    def _check(self):
        q = self._consider(self.uv)
        if q.goal:
            self._record("GOAL_REACHED", self._after_goal(), q)
        elif self.best[0][0]:  # the best is a goal the hand closes on (not set aside)
            self.uv = self.best[1].copy()
            self.reach = self.best_reach
            self._record("GOAL_REACHED", self._after_goal(), self.best[2])
        elif self.restarts < self.cfg.max_restarts:
            self._record("STALLED", "RESTART", q)
        else:
            self._record("BUDGET_SPENT", "FAILED", q)

    def _after_goal(self) -> str:
        if self.cfg.hand is None or self.reach is None:
            return "DONE"
        return "PKA" if self.cfg.refine == "pka" else "MANIPULABILITY"

    def _pka(self):
        """Contacts held, the palm moves so the fingers' force axes serve the task."""
        from graspsense.planning.spatial.manipulability import pose_hand_index
        from graspsense.planning.spatial.pka import align_pka
        from graspsense.planning.spatial.reach import Reach

        h = self.p.surface(self.uv)
        r = self.reach
        X, q, e, trace = align_pka(self.cfg.hand, self.p.task, r.X_OH, h.points, h.normals,
                                   r.assignment, r.joints, self.p.origin, self.p.rho)
        self.pka_trace = trace
        if not self._settle_reach(h, Reach(True, X, r.assignment, r.residuals, q)):
            return
        self.hand_index = pose_hand_index(self.cfg.hand, self.reach.joints)
        self._record("CONVERGED", "DONE", self._consider(self.uv))

    def _settle_reach(self, h, refined) -> bool:
        """The palm the plan ends with: the refined one when its fingers close on the
        contacts ``h`` clear of the table and the object
        (:func:`planning.spatial.reach.closes_clear`), else the best palm pose that
        does (:func:`planning.spatial.reach.reach`). When none does the goal is not a
        grasp this hand can close on: it is set aside (never the best again) and the
        machine restarts while its budget lasts. Returns whether a palm was settled."""
        from graspsense.planning.spatial.reach import closes_clear, reach

        if closes_clear(self.cfg.hand, refined.X_OH, refined.assignment, h.points, h.normals,
                        refined.joints, self.p.triangles):
            self.reach = refined
            return True
        r = reach(h.points, h.normals, self.cfg.hand, triangles=self.p.triangles)
        if r.reachable:
            self.reach = r
            return True
        self._blocked.add(self.uv.tobytes())
        if self.best is not None and self.best[1].tobytes() in self._blocked:
            self.best = ((False, False, -np.inf), self.best[1], self.best[2])
            self.best_reach = None
        self.reach = None
        self.p.reach = None
        nxt = "RESTART" if self.restarts < self.cfg.max_restarts else "FAILED"
        self._record("CONSTRAINT_HIT", nxt, self._consider(self.uv))
        return False

    def _manipulability(self):
        """Contacts held, the palm moves to the best hand index (module
        :mod:`~graspsense.planning.spatial.manipulability`)."""
        from graspsense.planning.spatial.manipulability import (
            improve_hand_pose,
            pose_hand_index,
        )
        from graspsense.planning.spatial.reach import Reach

        h = self.p.surface(self.uv)
        r = self.reach
        X, q, m, trace = improve_hand_pose(self.cfg.hand, r.X_OH, h.points, h.normals,
                                           r.assignment, r.joints)
        self.hand_index_trace = trace
        if not self._settle_reach(h, Reach(True, X, r.assignment, r.residuals, q)):
            return
        self.hand_index = m if self.reach.X_OH is X else pose_hand_index(self.cfg.hand,
                                                                         self.reach.joints)
        self._record("CONVERGED", "DONE", self._consider(self.uv))

    def _restart(self):
        self.restarts += 1
        self.stage = 0
        self.reach = None
        self.p.reach = None
        self.uv = self._random_start()
        for j, x in enumerate(self.uv.tolist()):
            self.paths[j].append((float("nan"), float("nan")))
            self.paths[j].append(tuple(x))
        nxt = "PREGRASP" if self.cfg.use_pregrasp else "CONTACT_GEOMETRY"
        self._record("RESTARTED", nxt, self._consider(self.uv))


def plan_grasp_3d(problem: SpatialProblem, config: Planner3DConfig | None = None,
                  init=None) -> Plan3DResult:
    """Synthesise a spatial grasp with the behaviours composed by the state machine.

    Raises
    ------
    ValueError
        Fewer than 2 contacts, a stage tolerance not above zero, or ``init`` of the wrong
        length or inaccessible.
    """
    cfg = config or Planner3DConfig()
    if cfg.refine not in ("manipulability", "pka"):
        raise ValueError(f"refine must be manipulability or pka, got '{cfg.refine}'")
    if not cfg.stage_tol > 0:
        raise ValueError(f"stage_tol must be > 0, got {cfg.stage_tol}")
    if not isinstance(cfg.fallback, bool):
        raise ValueError(f"fallback must be true or false, got '{str(cfg.fallback)[:40]}'")
    if cfg.n_contacts < 2:
        raise ValueError(f"a spatial grasp needs at least 2 contacts, got {cfg.n_contacts}")
    if problem.ranges is not None and len(problem.ranges) != cfg.n_contacts:
        raise ValueError(f"{len(problem.ranges)} contact ranges for {cfg.n_contacts} contacts")
    return _Machine(problem, cfg, init).run()
