"""The planar grasp problem: shape, contact model, task, force model and constraints.

:class:`PlanarProblem` bundles what every planar planner needs and answers the questions
they ask: the generator wrenches of a set of contacts on the *behaviour's model* (exact or
a truncated Fourier series) and the evaluation of a grasp on the *true geometry* (the
exact diagram), which is how results are judged and compared.

:class:`Constraints` holds surface accessibility (arcs marked inaccessible, as a support
or a mating part makes them) and per-contact ranges (from the hand's kinematics), and
moves a contact along the surface without entering a forbidden arc.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.tolerances import COVER_TOL
from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import Contour
from graspsense.modeling.planar.force_model import ExactForceModel, build_force_model, max_harmonics
from graspsense.planning.tasks import Task
from graspsense.planning.wrench import GraspQuality, error_sum, evaluate_grasp, sufficiency

__all__ = ["Constraints", "Judgement", "PlanarProblem", "parse_arcs"]


def parse_arcs(text: str, length: float) -> list[tuple[float, float]]:
    """Parse ``A:B,C:D`` into arcs of surface coordinate (counterclockwise from A to B).

    Raises
    ------
    ValueError
        A malformed pair, a non-number, or an empty arc.
    """
    arcs = []
    for part in [p for p in text.split(",") if p.strip()]:
        bits = part.split(":")
        if len(bits) != 2:
            raise ValueError(f"arc '{part}' must be written A:B")
        try:
            a, b = float(bits[0]), float(bits[1])
        except ValueError as exc:
            raise ValueError(f"arc '{part}' must be two numbers A:B") from exc
        if not (np.isfinite(a) and np.isfinite(b)):
            raise ValueError(f"arc '{part}' must be finite")
        if np.isclose(np.mod(b - a, length), 0.0):
            raise ValueError(f"arc '{part}' is empty or covers the whole contour")
        arcs.append((float(np.mod(a, length)), float(np.mod(b, length))))
    return arcs


def _arc_contains(a: float, b: float, u: np.ndarray, length: float) -> np.ndarray:
    """Open arc (a, b) counterclockwise: strictly inside."""
    span = np.mod(b - a, length)
    d = np.mod(u - a, length)
    return (d > 0) & (d < span)


@dataclass
class Constraints:
    """Where contacts may go.

    Attributes
    ----------
    length : float
        Contour length L.
    inaccessible : list of (float, float)
        Open arcs ``(a, b)`` (counterclockwise from a to b) no contact may enter.
    ranges : list of (float, float) or None
        Per contact, the closed arc ``[lo, hi]`` it must stay in (None: anywhere).
    """

    length: float
    inaccessible: list[tuple[float, float]] = field(default_factory=list)
    ranges: list[tuple[float, float]] | None = None

    def forbidden_arcs(self, j: int) -> list[tuple[float, float]]:
        arcs = list(self.inaccessible)
        if self.ranges is not None:
            lo, hi = self.ranges[j]
            arcs.append((hi, lo))  # the complement of [lo, hi]
        return arcs

    def allowed(self, u, j: int) -> np.ndarray:
        """Whether contact j may sit at each ``u``, (m,) bool."""
        u = np.atleast_1d(np.asarray(u, dtype=np.float64))
        ok = np.ones(u.shape, dtype=bool)
        for a, b in self.forbidden_arcs(j):
            ok &= ~_arc_contains(a, b, u, self.length)
        return ok

    def allows(self, u: float, j: int) -> bool:
        """:meth:`allowed` for one coordinate, in plain floats (the planners' per-step check)."""
        if not self.inaccessible and self.ranges is None:
            return True
        u = float(u)
        for a, b in self.forbidden_arcs(j):
            d = (u - a) % self.length
            if 0.0 < d < (b - a) % self.length:
                return False
        return True

    def move(self, u: float, du: float, j: int) -> tuple[float, bool]:
        """Move contact j from ``u`` by ``du`` along the surface, stopping at a forbidden arc.

        Returns
        -------
        (float, bool)
            The new coordinate (wrapped) and whether a constraint stopped the move.
        """
        u, du = float(u), float(du)
        if not self.inaccessible and self.ranges is None:  # nothing in the way
            return (u + du) % self.length, False
        limit = abs(du)
        hit = False
        for a, b in self.forbidden_arcs(j):
            dist = (a - u) % self.length if du > 0 else (u - b) % self.length
            if dist < limit:
                limit, hit = dist, True
        sign = 1.0 if du > 0 else -1.0 if du < 0 else 0.0
        return (u + sign * limit) % self.length, hit

    def project(self, u: float, j: int) -> float:
        """Nearest allowed coordinate to ``u`` for contact j."""
        if self.allows(u, j):
            return float(u)
        best, dbest = float(u), np.inf
        for a, b in self.forbidden_arcs(j):
            for edge in (a, b):
                d = min(np.mod(edge - u, self.length), np.mod(u - edge, self.length))
                if d < dbest and self.allows(edge, j):
                    best, dbest = edge, d
        return float(best)

    def sample(self, rng: np.random.Generator, j: int, tries: int = 1000) -> float:
        """A uniformly random allowed coordinate for contact j."""
        for _ in range(tries):
            u = float(rng.uniform(0, self.length))
            if self.allows(u, j):
                return u
        raise ValueError(f"contact {j} has no accessible surface left")


class Judgement:
    """A grasp as the planners judge it: total and uncovered squared task error,
    coverage and sufficiency (the fields of :class:`~planning.wrench.GraspQuality`
    they share).

    The sufficiency test (a small least-squares programme, the costliest of the four) runs
    on first use: a planner asks it of every covered grasp (the goal is covered and
    sufficient), and of an uncovered one only when it must rank grasps that missed the
    goal or report the flag.

    Parameters
    ----------
    error2, residual2 : float
    covered : bool
    sufficient : bool, optional
        Known already; else ``gens`` and ``task`` say how to find it.
    gens : callable() -> ndarray, shape (M, 3), optional
        Makes the grasp's generators on the true geometry (called at most once).
    task : Task, optional
    """

    __slots__ = ("error2", "residual2", "covered", "_sufficient", "_gens", "_task")

    def __init__(self, error2: float, residual2: float, covered: bool,
                 sufficient: bool | None = None, gens=None, task: Task | None = None):
        if sufficient is None and (not callable(gens) or task is None):
            raise ValueError("a judgement needs its sufficiency, or the generators and the "
                             "task to test it on")
        self.error2, self.residual2, self.covered = error2, residual2, covered
        self._sufficient, self._gens, self._task = sufficient, gens, task

    @property
    def sufficient(self) -> bool:
        if self._sufficient is None:
            self._sufficient = sufficiency(self._gens(), self._task).sufficient
            self._gens = self._task = None
        return self._sufficient

    @property
    def goal(self) -> bool:
        """Covered and sufficient."""
        return self.covered and self.sufficient

    def __repr__(self) -> str:
        s = "untested" if self._sufficient is None else self._sufficient
        return (f"Judgement(error2={self.error2:.6g}, residual2={self.residual2:.6g}, "
                f"covered={self.covered}, sufficient={s})")


class PlanarProblem:
    """A planar grasp problem.

    Parameters
    ----------
    contour : Contour
    contact : ContactModel
    task : Task (D = 3)
    samples : int
        N, samples of the force diagram for the Fourier model.
    harmonics : int or "exact"
        Resolution of the behaviour's final model (default ``"exact"``: the graduated
        schedule climbs 1, 2, 4, ..., ``(N-1)//2`` and ends on the exact diagram).
    constraints : Constraints, optional
    """

    def __init__(self, contour: Contour, contact: ContactModel, task: Task, samples: int = 64,
                 harmonics: int | str | None = None, constraints: Constraints | None = None):
        if task.dim != 3:
            raise ValueError(f"a planar problem needs a planar task (dimension 3), got {task.dim}")
        self.contour = contour
        self.contact = contact
        self.task = task
        self.exact = ExactForceModel(contour, contact, task.origin)
        self.samples = int(samples)
        self.k_full = max_harmonics(self.samples)
        if harmonics is None:
            harmonics = "exact"
        if harmonics != "exact":
            harmonics = int(harmonics)
            if harmonics < 1 or harmonics > self.k_full:
                raise ValueError(
                    f"harmonics must be between 1 and {self.k_full} for {self.samples} samples "
                    f"(or 'exact'), got {harmonics}"
                )
        self.harmonics = harmonics
        self._series = build_force_model(self.exact, self.samples, self.k_full)
        self.constraints = constraints or Constraints(contour.length)
        self.moment_scale = contour.max_radius(self.exact.origin)
        self.normal_weights = contact.normal_weights
        self._exact_cache: dict = {}
        self._edge_proj = None
        if self.exact._affine is not None:  # a polygon: projections affine along each edge
            w0, w1 = self.exact._affine[:2]  # (E, G, 3) each
            dirs_t = task.directions.T
            self._edge_proj = ((w0 @ dirs_t).tolist(), (w1 @ dirs_t).tolist())  # (E, G, N)
        self._truncated: dict = {}
        self._grid: dict = {}
        self._alpha = (task.alpha_plus.tolist(), task.alpha_minus.tolist())
        self._dirs_t = np.ascontiguousarray(task.directions.T)

    @property
    def length(self) -> float:
        return self.contour.length

    def model(self, harmonics: int | str | None = None):
        """The behaviour's force model at a resolution (``exact`` or K harmonics)."""
        k = self.harmonics if harmonics is None else harmonics
        if k == "exact":
            return self.exact
        k = int(k)
        m = self._truncated.get(k)
        if m is None:  # the schedule asks for each resolution again at every restart
            m = self._truncated[k] = self._series.truncated(k)
        return m

    def schedule(self) -> list:
        """Graduated-optimality schedule: 1, 2, 4, 8 (those below the final model), then
        the final model itself (K or ``"exact"``), as docs/design.md's "1, 2, 4, 8, full"."""
        final = self.harmonics
        top = self.k_full if final == "exact" else final
        out = [k for k in (1, 2, 4, 8) if k < top]
        out.append(final)
        return out

    # -- the true grasp -------------------------------------------------------------------
    #: Entries of the exact-wrench cache before it is emptied.
    CACHE_SIZE = 4096

    def generators(self, us) -> np.ndarray:
        """True generator wrenches of contacts at ``us``, flattened (n*G, 3).

        The planners judge the true grasp after every step, and a step moves one contact:
        the exact wrenches are cached per surface coordinate, so only the moved contact is
        evaluated (the exact model is a pure function of ``u``).
        """
        return self._gens(self._entries(us))

    def _gens(self, entries) -> np.ndarray:
        """The generators (n*G, 3) of cached entries, each made on first use: a planner
        needs them only for the sufficiency test, which runs on covered grasps."""
        ws = []
        for e in entries:
            if e[0] is None:
                w0, w1 = self.exact._affine[:2]
                e[0] = w0[e[3]] + e[4] * w1[e[3]]
            ws.append(e[0])
        return np.concatenate(ws).reshape(-1, 3)

    def _entries(self, us) -> list:
        """Per contact: its exact generators (G, 3) or None until asked for (:meth:`_gens`),
        and the extents they add to the task's ``beta+`` and ``beta-`` (two lists of N
        floats), cached per surface coordinate."""
        if type(us) is np.ndarray and us.ndim == 1 and us.dtype == np.float64:
            keys = us.tolist()
        else:
            keys = np.atleast_1d(np.asarray(us, dtype=np.float64)).tolist()
        cache = self._exact_cache
        if len(cache) + len(keys) > self.CACHE_SIZE:
            cache.clear()
        out = []
        for k in keys:
            e = cache.get(k)
            if e is None:
                e = cache[k] = self._entry(k)
            out.append(e)
        return out

    def _entry(self, u: float) -> list:
        """One contact's cache entry ``[w, beta+ parts, beta- parts, edge, along]``."""
        if self._edge_proj is not None:  # from the edge's tables, in plain floats
            k, along = self.exact._edge_at(u)
            n = len(self._alpha[0])
            plus, minus = [0.0] * n, [0.0] * n
            for p0, p1 in zip(self._edge_proj[0][k], self._edge_proj[1][k], strict=True):
                for i in range(n):
                    x = p0[i] + along * p1[i]
                    if x > 0.0:
                        plus[i] += x
                    elif x < 0.0:
                        minus[i] += x
            return [None, plus, minus, k, along]
        w = self.exact.wrench_and_derivative(u)[0]  # (G, 3)
        p = (w @ self._dirs_t).tolist()  # G lists of N projections
        cols = list(zip(*p, strict=True))
        return [w, [sum([x for x in c if x > 0.0]) for c in cols],
                [sum([x for x in c if x < 0.0]) for c in cols], -1, 0.0]

    def _covered(self, entries) -> bool:
        """:func:`is_covered` of the grasp whose cached entries these are, in plain floats."""
        ap, am = self._alpha
        for i, (a, b) in enumerate(zip(ap, am, strict=True)):
            if a - sum([e[1][i] for e in entries]) > COVER_TOL:
                return False
            if b - sum([e[2][i] for e in entries]) < -COVER_TOL:
                return False
        return True

    def extents(self, us) -> tuple[np.ndarray, np.ndarray]:
        """What contacts at ``us`` (m,) each add to the task's ``beta+`` and ``beta-`` on the
        true geometry: their generators' positive and negative projections on each task
        direction, summed, two arrays of shape (m, N). Extents add over contacts."""
        p = self.exact.wrench(np.atleast_1d(np.asarray(us, dtype=np.float64))) @ self._dirs_t
        return np.clip(p, 0.0, None).sum(axis=1), np.clip(p, None, 0.0).sum(axis=1)

    def surface_extents(self, samples: int = 256) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The true geometry's extents at evenly spaced surface positions, cached.

        Parameters
        ----------
        samples : int
            Positions ``(k + 1/2) L / samples`` (offset by half a cell, so that none lands
            on a vertex of a polygon laid out from u = 0).

        Returns
        -------
        u : ndarray, shape (m,)
            The positions, arc length.
        beta_plus, beta_minus : ndarray, shape (m, N)
            What a contact there adds to the task's ``beta+`` and ``beta-``
            (:meth:`extents`).
        """
        hit = self._grid.get(samples)
        if hit is None:
            u = (np.arange(samples) + 0.5) * (self.length / samples)
            hit = self._grid[samples] = (u, *self.extents(u))
        return hit

    def covered(self, us) -> bool:
        return self._covered(self._entries(us))

    def goal(self, us) -> bool:
        """Covered and sufficient on the true geometry (the LP runs only when covered).

        Asked after every behaviour step: the coverage test adds cached per-contact
        extents, and only a covered grasp is assembled for the sufficiency test.
        """
        entries = self._entries(us)
        if not self._covered(entries):
            return False
        return sufficiency(self._gens(entries), self.task).sufficient

    def sufficient(self, us) -> bool:
        return sufficiency(self.generators(us), self.task).sufficient

    def judge(self, us) -> Judgement:
        """What a planner asks of a grasp on the true geometry after each behaviour: the
        errors, coverage and sufficiency of :meth:`evaluate` without the rest (extents
        added from the cached per-contact entries in plain floats)."""
        entries = self._entries(us)
        ap, am = self._alpha
        e2 = r2 = 0.0
        covered = True
        for i, (a, b) in enumerate(zip(ap, am, strict=True)):
            ep = a - sum([e[1][i] for e in entries])
            em = b - sum([e[2][i] for e in entries])
            e2 += ep * ep + em * em
            if ep > 0.0:
                r2 += ep * ep
            if em < 0.0:
                r2 += em * em
            covered = covered and ep <= COVER_TOL and em >= -COVER_TOL
        return Judgement(e2, r2, covered, gens=lambda: self._gens(entries), task=self.task)

    def evaluate(self, us, task: Task | None = None, with_efficiency: bool = True) -> GraspQuality:
        """Every quality measure of the grasp on the true geometry."""
        t = self.task if task is None else task
        w = np.tile(self.normal_weights, len(np.atleast_1d(us)))
        return evaluate_grasp(self.generators(us), w, t, self.moment_scale, with_efficiency)

    # -- the behaviour's view -------------------------------------------------------------
    def objective(self, model, us, task: Task | None = None) -> float:
        """``|sum of error vectors|^2`` on a model: what Contact Geometry descends."""
        t = self.task if task is None else task
        s = error_sum(model.wrench(us).reshape(-1, 3), t)
        return float(s @ s)

    def points(self, us) -> tuple[np.ndarray, np.ndarray]:
        """Contact points (n, 2) and inward normals (n, 2)."""
        g = self.contour.evaluate(us)
        return g.points, g.normals
