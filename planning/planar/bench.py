"""``graspsense bench planar``: behaviours against A*, side by side, and series throughput.

Both planners start from the same seeded grasps on the same shapes, tasks and contact
models, in one process, and aim for the same goal (covered and sufficient on the true
geometry). For the behaviours the time is the state machine's wall time until the goal
first holds (``stop_at_goal``); for A* its wall time until it pops a goal state. A run
that does not reach the goal within its budget is reported as such (and its time counted
as the budget spent, which favours the one that failed, so the ratio is conservative).
Each planner runs ``repeats`` times from every start (on a fresh problem, so no cache
carries over) and its fastest time counts: on a shared 2-core machine single timings of a
few milliseconds scatter by +-30%, and the minimum is the usual estimate of the cost
itself (the plans are deterministic, so every repeat does the same work). Figures are
medians over the runs; nothing here asserts a timing.
"""

from __future__ import annotations

import platform
import time

import numpy as np

from graspsense.modeling.base.metrics import finite_median

__all__ = ["bench_planar", "PLANAR_CONFIGS"]

#: (shape, contact kind, contacts, task): 3 contacts with friction or 4 frictionless,
#: the cases the issue names, on shapes with different numbers of sides.
PLANAR_CONFIGS = (
    ("square", "friction", 3, "hypercube"),
    ("square", "frictionless", 4, "hypercube"),
    ("lshape", "frictionless", 4, "hypercube"),
    ("ngon:6", "friction", 3, "hypercube"),
    ("triangle", "friction", 3, "hypercube"),
)


def _throughput(fn, u, repeats=5):
    fn(u)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn(u)
        best = min(best, time.perf_counter() - t)
    return len(u) / best


def _summary(sel) -> dict:
    """Goal rates, median times and their ratios, and median errors of bench rows."""
    tb = [r["behaviours"]["time_s"] for r in sel]
    ta = [r["astar"]["time_s"] for r in sel]
    return {
        "runs": len(sel),
        "behaviours_goal_rate": float(np.mean([r["behaviours"]["goal"] for r in sel])),
        "astar_goal_rate": float(np.mean([r["astar"]["goal"] for r in sel])),
        "behaviours_median_time_s": finite_median(tb),
        "astar_median_time_s": finite_median(ta),
        "ratio_of_medians": (finite_median(ta) / finite_median(tb)) if finite_median(tb) else None,
        "median_ratio": finite_median([r["ratio"] for r in sel]),
        "behaviours_median_residual2": finite_median([r["behaviours"]["residual2"] for r in sel]),
        "astar_median_residual2": finite_median([r["astar"]["residual2"] for r in sel]),
        "behaviours_median_error2": finite_median([r["behaviours"]["error2"] for r in sel]),
        "astar_median_error2": finite_median([r["astar"]["error2"] for r in sel]),
        "restart_rate": float(np.mean([r["behaviours"]["restarts"] > 0 for r in sel])),
        "relocation_rate": float(np.mean([r["behaviours"]["relocations"] > 0 for r in sel])),
        "slide_rate": float(np.mean([r["behaviours"]["slides"] > 0 for r in sel])),
        "restart_or_relocation_rate": float(np.mean([
            r["behaviours"]["restarts"] + r["behaviours"]["relocations"] > 0 for r in sel])),
    }


def _series_throughput() -> dict:
    """Series evaluations per second against the exact piecewise diagram (the square)."""
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.modeling.planar.force_model import build_force_model
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.tasks import parse_task

    sq = PlanarProblem(make_contour("square"), ContactModel("frictionless"),
                       parse_task("hypercube"))
    u = np.random.default_rng(0).uniform(0, sq.length, 100_000)
    series = build_force_model(sq.exact, 64, 31)
    return {
        "points": len(u), "harmonics": 31,
        "series_evals_per_s": _throughput(series.evaluate, u),
        "series_derivative_evals_per_s": _throughput(series.derivative, u),
        "exact_evals_per_s": _throughput(sq.exact.wrench, u),
        "exact_derivative_evals_per_s": _throughput(sq.exact.dwrench, u),
    }


def _bench_run(fresh, n, s, init, bins, time_limit, repeats) -> dict:
    """Both planners from one start, the fastest of ``repeats`` timed runs each."""
    from graspsense.planning.planar.astar import astar_plan
    from graspsense.planning.planar.state_machine import PlannerConfig, plan_grasp

    tb = ta = np.inf
    for _ in range(repeats):
        r = plan_grasp(fresh(), PlannerConfig(n_contacts=n, seed=s), init=init)
        tb = min(tb, r.time_to_goal_s if r.goal else r.time_s)
        a = astar_plan(fresh(), init, bins=bins, time_limit=time_limit)
        ta = min(ta, a.time_s)
    prob = fresh()
    qb = prob.evaluate(r.us, with_efficiency=False)
    qa = prob.evaluate(a.us, with_efficiency=False)
    return {
        "init": [float(u) for u in init],
        "behaviours": {"goal": bool(r.goal), "time_s": tb, "steps": r.steps,
                       "restarts": r.restarts, "relocations": r.relocations,
                       "slides": r.slides,
                       "error2": qb.error2,
                       "residual2": qb.residual2},
        "astar": {"goal": bool(a.found), "time_s": ta, "expansions": a.expansions,
                  "reason": a.reason, "error2": qa.error2, "residual2": qa.residual2,
                  "displacement": a.cost},
        "ratio": ta / tb if tb > 0 else None,
    }


#: The contact models the random polygons are planned with: 3 contacts with friction
#: and 4 frictionless, as for the named shapes.
POLYGON_CONTACTS = (("friction", 3), ("frictionless", 4))


def _check_counts(seeds, repeats, polygons, first_polygon) -> None:
    """Refuse bench_planar's counts out of range, each with what was expected."""
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    if int(polygons) != polygons or polygons < 0:
        raise ValueError(f"polygons must be a whole number >= 0, got {polygons}")
    if int(first_polygon) != first_polygon or first_polygon < 0:
        raise ValueError(f"first_polygon must be a whole number >= 0, got {first_polygon}")


def bench_planar(seeds: int = 10, bins: int = 64, time_limit: float = 60.0,
                 configs=PLANAR_CONFIGS, repeats: int = 3, polygons: int = 0,
                 polygon_contacts=POLYGON_CONTACTS, progress=None,
                 first_polygon: int = 0) -> dict:
    """Run the planar benchmark; returns a JSON-ready dict.

    Parameters
    ----------
    seeds : int
        Starting grasps per configuration.
    bins : int
        A*'s discretisation.
    time_limit : float
        A*'s budget per run, seconds.
    repeats : int
        Timed repeats of each planner from each start; the fastest counts.
    polygons : int
        Seeded random polygons (``randpoly:0`` ...: 4 to 9 vertices, convex and not, see
        :func:`modeling.planar.contours.random_polygon`) planned from one start each
        with every ``polygon_contacts`` model (``(kind, contacts)`` pairs, by default
        :data:`POLYGON_CONTACTS`), beside the named shapes (0, the default: none; the
        command line asks for 30).
    first_polygon : int
        The first random polygon's seed: ``randpoly:first_polygon`` onward (default 0).
    progress : callable(str), optional
        Receives one line per run.
    """
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.planning.planar.astar import astar_plan
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.planar.state_machine import PlannerConfig, plan_grasp
    from graspsense.planning.tasks import parse_task

    _check_counts(seeds, repeats, polygons, first_polygon)
    # warm-up: imports and first-call costs must not land on the first timed run
    warm = PlanarProblem(make_contour("square"), ContactModel("friction"), parse_task("hypercube"))
    plan_grasp(warm, PlannerConfig(n_contacts=3))
    astar_plan(warm, [0.0, 2.5, 5.0], bins=16, max_expansions=50)
    first = int(first_polygon)
    rows = []
    runs = [(c, seeds) for c in configs] + [
        ((f"randpoly:{k}", kind, n, "hypercube"), 1)
        for kind, n in polygon_contacts for k in range(first, first + int(polygons))]
    for (shape, kind, n, task), starts in runs:
        def fresh(shape=shape, kind=kind, task=task):
            return PlanarProblem(make_contour(shape), ContactModel(kind), parse_task(task))

        prob = fresh()
        for s in range(starts):
            rng = np.random.default_rng(1000 + s)
            init = [prob.constraints.sample(rng, j) for j in range(n)]
            row = {"shape": shape, "contact": kind, "contacts": n, "task": task, "seed": s,
                   **_bench_run(fresh, n, s, init, bins, time_limit, repeats)}
            rows.append(row)
            if progress:
                b, a = row["behaviours"], row["astar"]
                progress(f"bench planar: {shape} {kind} x{n} seed {s}: behaviours "
                         f"{b['time_s'] * 1e3:.1f} ms ({'goal' if b['goal'] else 'no goal'}), "
                         f"A* {a['time_s'] * 1e3:.0f} ms ({a['reason']})")
    per_config = []
    for shape, kind, n, task in configs:
        sel = [r for r in rows if (r["shape"], r["contact"], r["contacts"]) == (shape, kind, n)]
        per_config.append({"shape": shape, "contact": kind, "contacts": n, "task": task,
                           **_summary(sel)})
    named = [r for r in rows if not r["shape"].startswith("randpoly:")]
    random_rows = {f"random polygons, {kind} x{n}": [
        r for r in rows if r["shape"].startswith("randpoly:") and r["contact"] == kind
        and r["contacts"] == n] for kind, n in polygon_contacts}
    return {
        "benchmark": "planar", "bins": bins, "seeds": seeds, "astar_time_limit_s": time_limit,
        "repeats": repeats, "polygons": int(polygons), "first_polygon": first,
        "random_polygons": {k: _summary(v) for k, v in random_rows.items() if v},
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "overall": _summary(named) if named else None,
        "per_config": per_config,
        "series_throughput": _series_throughput(), "runs": rows,
    }
