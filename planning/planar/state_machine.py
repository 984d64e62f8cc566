"""The finite state machine that composes the planar behaviours (docs/design.md section 7).

States and what they run:

==================  ===========================================================================
state               behaviour
==================  ===========================================================================
``PREGRASP``        hand-frame moves on the coarsest model (skipped when contacts are given)
``CONTACT_GEOMETRY`` one stage of graduated optimality: Contact Geometry on the model with the
                    stage's harmonics; ``HARMONICS_RAISED`` moves to the next stage
``CHECK``           judge the grasp on the true geometry: covered and sufficient?
``SUBTASK``         one-sided subtasks on the deficient axes (the rule's blind spot)
``SLIDE``           one contact slid along the surface to where the true geometry leaves
                    the least uncovered error, the others kept (bounded); then CHECK
``RELOCATE``        the placed restart, once no slide helps: one contact lifted and put
                    down where the true geometry leaves the least uncovered error (bounded)
``RESTART``         a fresh, seeded random start, once the relocations are spent (bounded)
``DONE`` / ``FAILED`` terminal; FAILED still returns the best grasp seen (anytime)
==================  ===========================================================================

Transitions fire on events (``START``, ``CONVERGED``, ``HARMONICS_RAISED``,
``GOAL_REACHED``, ``DEFICIENT``, ``STALLED``, ``CONSTRAINT_HIT``, ``SLID``, ``RELOCATED``,
``RESTARTED``, ``BUDGET_SPENT``); every transition is appended to the trace with the
contacts, errors and harmonics at that moment. Each state has a precondition checked on
entry and a postcondition checked on exit; a violation is a planner bug and raises
:class:`StateMachineError`. A balanced grasp of deficient rank is never reported as
sufficient: DONE requires the goal on the true geometry.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.modeling.base.tolerances import COARSE_GAIN_TOL, COARSE_STEP_TOL
from graspsense.planning.machine import Machine, StateMachineError
from graspsense.planning.planar.behaviours import assign_subtasks, contact_geometry
from graspsense.planning.planar.placement import relocate, slide
from graspsense.planning.planar.pregrasp import PlanarHand, pregrasp
from graspsense.planning.planar.problem import PlanarProblem

__all__ = ["PlannerConfig", "PlanResult", "StateMachineError", "plan_grasp", "STATES", "EVENTS"]

STATES = ("PREGRASP", "CONTACT_GEOMETRY", "CHECK", "SUBTASK", "SLIDE", "RELOCATE", "RESTART",
          "DONE", "FAILED")
EVENTS = ("START", "CONVERGED", "HARMONICS_RAISED", "GOAL_REACHED", "DEFICIENT", "STALLED",
          "CONSTRAINT_HIT", "SLID", "RELOCATED", "RESTARTED", "BUDGET_SPENT")


@dataclass
class PlannerConfig:
    """Settings of the planar state machine.

    Attributes
    ----------
    n_contacts : int
    rule : {"steepest", "least"}
        Nested-optimality contact selection.
    graduated : bool
        Run the harmonic schedule 1, 2, 4, ... (else only the final model).
    stop_at_goal : bool
        End as soon as the grasp is covered and sufficient (anytime: the first goal).
    max_restarts : int
        Drawn (random) restarts, once the relocations are spent.
    max_slides : int
        Slides (``SLIDE``) in the whole run.
    slide_reach : float
        How far a slide may move a contact each way, as a fraction of the perimeter.
    slide_samples : int
        Positions a slide tries on each side of each contact.
    max_relocations : int
        Placed restarts (``RELOCATE``) in the whole run, once no slide helps.
    relocation_samples : int
        Positions a relocation tries per contact.
    max_subtask_rounds : int
        Subtask rounds before a relocation (or a restart).
    max_steps : int
        Bound on Contact Geometry steps in the final stage and in subtasks.
    coarse_max_steps : int
        Bound on steps in each intermediate (coarser) stage of graduated optimality.
    use_pregrasp : bool
        Start with Pregrasp when no initial contacts are given.
    seed : int
    """

    n_contacts: int = 4
    rule: str = "steepest"
    graduated: bool = True
    stop_at_goal: bool = True
    max_restarts: int = 8
    max_slides: int = 16
    slide_reach: float = 0.25
    slide_samples: int = 64
    max_relocations: int = 8
    relocation_samples: int = 256
    max_subtask_rounds: int = 3
    max_steps: int = 2000
    coarse_max_steps: int = 200
    use_pregrasp: bool = True
    seed: int = 0


@dataclass
class PlanResult:
    """What the planner returns.

    Attributes
    ----------
    us : ndarray, shape (n,)
        The best grasp's surface coordinates.
    goal : bool
        Covered and sufficient on the true geometry.
    steps : int
        Behaviour steps taken in total.
    time_s : float
        Wall time of planning.
    time_to_goal_s : float or None
        Wall time until the goal was first reached.
    trace : list of dict
        Every state transition.
    paths : list of list of float
        Per contact, its surface coordinates along the run (migration paths).
    restarts : int
        Drawn restarts.
    relocations : int
        Placed restarts (one contact relocated).
    slides : int
        Contacts slid along the surface by the true geometry's uncovered error.
    """

    __repr__ = short_repr

    us: np.ndarray
    goal: bool
    steps: int
    time_s: float
    time_to_goal_s: float | None
    trace: list
    paths: list
    restarts: int = 0
    hand_poses: list = field(default_factory=list)
    relocations: int = 0
    slides: int = 0


class _Machine(Machine):
    def __init__(self, problem: PlanarProblem, config: PlannerConfig, init):
        self.p = problem
        self.cfg = config
        self._rng = None  # made on first use: a start from given contacts needs none
        self.t0 = time.perf_counter()
        self.trace: list = []
        self.steps = 0
        self.time_to_goal = None
        self.restarts = 0
        self.relocations = 0
        self.slides = 0
        self._nothing_to_slide = False
        self._lifted = -1  # the contact relocated last: not lifted again next time
        self._nothing_to_lift = False
        self.subtask_rounds = 0
        self.hand_poses: list = []
        self._qcache: dict = {}
        n = config.n_contacts
        if init is not None:
            us = np.asarray(init, dtype=np.float64).reshape(-1)
            if len(us) != n:
                raise ValueError(f"--init gives {len(us)} contacts, expected {n}")
            bad = [j for j in range(n) if not problem.constraints.allows(us[j], j)]
            if bad:
                raise ValueError(f"initial contact {bad[0]} (u={us[bad[0]]:g}) is inaccessible")
            self.us = problem.contour.wrap(us)
            self.state = "CONTACT_GEOMETRY"
        else:
            self.us = self._random_start()
            self.state = "PREGRASP" if config.use_pregrasp else "CONTACT_GEOMETRY"
        self.paths = [[float(u)] for u in self.us]
        self.schedule = problem.schedule() if config.graduated else [problem.harmonics]
        self.stage = 0
        self._best_goal = None  # (us, judgement): the goal grasp with least residual
        self._missed: list = []  # (us, judgement) of grasps seen before any goal
        self._unflagged: list = []  # (trace row, judgement): sufficiency filled in at the end
        self._consider(self.us)

    # -- helpers ----------------------------------------------------------------------
    @property
    def rng(self) -> np.random.Generator:
        if self._rng is None:
            self._rng = np.random.default_rng(self.cfg.seed)
        return self._rng

    def _random_start(self):
        c = self.p.constraints
        return np.array([c.sample(self.rng, j) for j in range(self.cfg.n_contacts)])

    def _quality(self, us):
        key = tuple(np.round(np.asarray(us, dtype=np.float64), 12))
        q = self._qcache.get(key)
        if q is None:
            q = self.p.judge(us)
            self._qcache[key] = q
        return q

    def _stop(self, contacts) -> bool:
        """Contact Geometry's stop test (``stop_at_goal``): the goal on the true geometry,
        coverage first, the sufficiency test through the grasp's cached judgement (so
        that a goal's linear programme runs once, not once here and again when it is
        remembered)."""
        if not self.cfg.stop_at_goal or not self.p.covered(contacts):
            return False
        if not self._quality(contacts).sufficient:
            return False
        self._consider(contacts)
        return True

    def _consider(self, us):
        """Remember a grasp seen on the way (anytime). A goal is ranked at once (its
        sufficiency test has run); grasps that missed it are ranked only if no goal is
        found (:attr:`best`), so that their sufficiency tests run only then."""
        q = self._quality(us)
        if q.covered and q.sufficient:
            if self._best_goal is None or q.residual2 < self._best_goal[1].residual2:
                self._best_goal = (np.array(us, dtype=np.float64), q)
            if self.time_to_goal is None:
                self.time_to_goal = time.perf_counter() - self.t0
        elif self._best_goal is None:
            self._missed.append((np.array(us, dtype=np.float64), q))
        return q

    @property
    def best(self):
        """The best grasp seen, ``(us, judgement)``: the goal grasp with the least uncovered
        error, else the first sufficient grasp with the least, else the first with the
        least (the ranking ``(goal, sufficient, -residual2)``, the first of equals)."""
        if self._best_goal is not None:
            return self._best_goal
        best = None
        for us, q in self._missed:
            key = (q.sufficient, -q.residual2)
            if best is None or key > best[0]:
                best = (key, us, q)
        return best[1], best[2]

    def _record(self, event: str, nxt: str, q=None):
        q = self._quality(self.us) if q is None else q
        h = self.schedule[min(self.stage, len(self.schedule) - 1)]
        self.trace.append({
            "step": self.steps, "state": self.state, "event": event, "next": nxt,
            "contacts": [float(u) for u in self.us], "error2": q.error2,
            "residual2": q.residual2, "covered": q.covered, "sufficient": None,
            "harmonics": h, "t": time.perf_counter() - self.t0,
        })
        self._unflagged.append((self.trace[-1], q))
        self._post(self.state)
        self.state = nxt
        self._pre(nxt)

    def _append_paths(self, path):
        for j, u in path:
            self.paths[j].append(u)

    def _pre(self, state):
        if state in ("CONTACT_GEOMETRY", "SUBTASK", "CHECK", "SLIDE"):
            for j, u in enumerate(self.us):
                if not self.p.constraints.allows(u, j):
                    raise StateMachineError(f"{state}: contact {j} starts inaccessible")
        if state == "CONTACT_GEOMETRY" and not 0 <= self.stage < len(self.schedule):
            raise StateMachineError("CONTACT_GEOMETRY entered past the harmonic schedule")

    def _post(self, state):
        if state in ("CONTACT_GEOMETRY", "SUBTASK", "PREGRASP", "SLIDE"):
            for j, u in enumerate(self.us):
                if not self.p.constraints.allows(u, j):
                    raise StateMachineError(f"{state}: left contact {j} on inaccessible surface")

    # -- states -----------------------------------------------------------------------
    def run(self) -> PlanResult:
        self._record("START", self.state)
        self._run_states()
        if self.state == "DONE":  # the converged grasp: it met the goal
            us, q = self.us.copy(), self._quality(self.us)
        else:  # anytime: the best grasp seen on the way
            us, q = self.best
        for row, judged in self._unflagged:  # the trace's sufficiency flags, tested now
            row["sufficient"] = judged.sufficient
        return PlanResult(
            us=us, goal=q.goal, steps=self.steps, time_s=time.perf_counter() - self.t0,
            time_to_goal_s=self.time_to_goal, trace=self.trace, paths=self.paths,
            restarts=self.restarts, hand_poses=self.hand_poses, relocations=self.relocations,
            slides=self.slides,
        )

    def _pregrasp(self):
        hand = PlanarHand(self.cfg.n_contacts, reach=3.0 * self.p.moment_scale)
        c = self.p.contour.centroid
        pose = np.array([c[0], c[1], self.rng.uniform(0, 2 * np.pi)])
        res = pregrasp(self.p, hand, pose, model=self.p.model(self.schedule[0]))
        self.steps += res.steps
        self.hand_poses = [p.tolist() for p in res.poses]
        us = np.array([self.p.constraints.project(u, j) for j, u in enumerate(res.us)])
        self.us = us
        for j, u in enumerate(us):
            self.paths[j] = [float(u)]
        self._consider(us)
        self._record("CONVERGED" if res.converged else "BUDGET_SPENT", "CONTACT_GEOMETRY")

    def _took(self, res):
        """Take a Contact Geometry run's contacts, steps and paths; their quality."""
        self.steps += res.steps
        self.us = res.us
        self._append_paths(res.path)
        return self._consider(self.us)

    def _contact_geometry(self):
        k = self.schedule[self.stage]
        final = self.stage + 1 == len(self.schedule)
        tols = {} if final else {"step_tol": COARSE_STEP_TOL, "gain_tol": COARSE_GAIN_TOL,
                                 "max_steps": self.cfg.coarse_max_steps}
        res = contact_geometry(self.p, self.us, model=self.p.model(k), rule=self.cfg.rule,
                               **{"max_steps": self.cfg.max_steps, **tols}, stop=self._stop)
        q = self._took(res)
        if res.stopped:
            self._record("GOAL_REACHED", "DONE", q)
        elif self.stage + 1 < len(self.schedule):
            self._record("HARMONICS_RAISED", "CONTACT_GEOMETRY", q)
            self.stage += 1
        else:
            self._record("CONSTRAINT_HIT" if res.constraint_hits else "CONVERGED", "CHECK", q)

    def _check(self):
        q = self._consider(self.us)
        if q.goal:
            self._record("GOAL_REACHED", "DONE", q)
            return
        if self._best_goal is not None:  # converged past a goal grasp: anytime, keep it
            self.us = self._best_goal[0].copy()
            self._record("GOAL_REACHED", "DONE", self._best_goal[1])
            return
        subtasks = assign_subtasks(self.p, self.us)
        if subtasks and self.subtask_rounds < self.cfg.max_subtask_rounds:
            self._subtasks = subtasks
            self._record("DEFICIENT", "SUBTASK", q)
        else:
            self._stalled(q)

    def _stalled(self, q):
        """Stalled short of the goal: a slide, else a placed restart, else a drawn one,
        else give up."""
        if self.slides < self.cfg.max_slides and not self._nothing_to_slide:
            self._record("STALLED", "SLIDE", q)
        elif self.relocations < self.cfg.max_relocations and not self._nothing_to_lift:
            self._record("STALLED", "RELOCATE", q)
        elif self.restarts < self.cfg.max_restarts:
            self._record("STALLED", "RESTART", q)
        else:
            self._record("BUDGET_SPENT", "FAILED", q)

    def _subtask(self):
        self.subtask_rounds += 1
        res = contact_geometry(self.p, self.us, model=self.p.model(self.schedule[-1]),
                               rule=self.cfg.rule, subtasks=self._subtasks,
                               max_steps=self.cfg.max_steps, stop=self._stop)
        q = self._took(res)
        if res.stopped:
            self._record("GOAL_REACHED", "DONE", q)
            return
        if res.steps == 0:  # the subtasks have no drive here either: start afresh
            self._stalled(q)
            return
        # rebalance on the full task at the final resolution, then judge again
        self.stage = len(self.schedule) - 1
        self._record("CONVERGED", "CONTACT_GEOMETRY", q)

    def _slide(self):
        move = slide(self.p, self.us, reach=self.cfg.slide_reach,
                     samples=self.cfg.slide_samples)
        if move is None:  # no slide lowers the uncovered error: lift a contact instead
            self._nothing_to_slide = True
            self._stalled(self._quality(self.us))
            return
        self.slides += 1
        self.steps += 1
        self.us = self.us.copy()
        self.us[move.contact] = move.u
        self.paths[move.contact].append(move.u)  # the finger stays on the surface
        # judged again at once; the subtask rounds spent stay spent, so a slide that leaves
        # the grasp short leads to the next slide, not back into the same cycle
        self._record("SLID", "CHECK", self._consider(self.us))

    def _relocate(self):
        move = relocate(self.p, self.us, exclude=(self._lifted,),
                        samples=self.cfg.relocation_samples)
        if move is None:  # nothing may be lifted: a drawn restart, or the end
            self._nothing_to_lift = True
            self._stalled(self._quality(self.us))
            return
        self.relocations += 1
        self._lifted = move.contact
        self._nothing_to_slide = False
        self.subtask_rounds = 0
        self.stage = 0  # descend again from the coarsest model, as from any start
        self.us = self.us.copy()
        self.us[move.contact] = move.u
        self.paths[move.contact] += [float("nan"), move.u]  # a break in the drawn path
        self._consider(self.us)
        self._record("RELOCATED", "CONTACT_GEOMETRY")

    def _restart(self):
        self.restarts += 1
        self._lifted = -1
        self._nothing_to_lift = self._nothing_to_slide = False
        self.subtask_rounds = 0
        self.stage = 0
        self.us = self._random_start()
        for j, u in enumerate(self.us):
            self.paths[j].append(float("nan"))  # a break in the drawn path
            self.paths[j].append(float(u))
        nxt = "PREGRASP" if self.cfg.use_pregrasp else "CONTACT_GEOMETRY"
        self._record("RESTARTED", nxt)


def plan_grasp(problem: PlanarProblem, config: PlannerConfig | None = None,
               init=None) -> PlanResult:
    """Synthesise a grasp with the behaviours composed by the state machine.

    Parameters
    ----------
    problem : PlanarProblem
    config : PlannerConfig, optional
    init : array_like, shape (n_contacts,), optional
        Starting surface coordinates; seeded random ones (then Pregrasp) otherwise.

    Raises
    ------
    ValueError
        If ``init`` has the wrong length or puts a contact on inaccessible surface, or the
        relocation or slide settings are out of range.
    """
    cfg = config or PlannerConfig()
    if cfg.n_contacts < 1:
        raise ValueError(f"need at least one contact, got {cfg.n_contacts}")
    if cfg.relocation_samples < 1 or cfg.max_relocations < 0:
        raise ValueError(f"relocation_samples must be >= 1 and max_relocations >= 0, got "
                         f"{cfg.relocation_samples} and {cfg.max_relocations}")
    if cfg.max_slides < 0 or cfg.slide_samples < 1 or not 0.0 < cfg.slide_reach <= 0.5:
        raise ValueError(f"max_slides must be >= 0, slide_samples >= 1 and slide_reach in "
                         f"(0, 0.5], got {cfg.max_slides}, {cfg.slide_samples} and "
                         f"{cfg.slide_reach}")
    if problem.constraints.ranges is not None and len(problem.constraints.ranges) != cfg.n_contacts:
        raise ValueError(
            f"{len(problem.constraints.ranges)} contact ranges given for {cfg.n_contacts} contacts"
        )
    return _Machine(problem, cfg, init).run()
