"""``graspsense bench grasp``: behaviours against A* and the sampling baseline in 3-D.

Side by side in one process, over catalogue objects and seeds, on their ground-truth
models (friction 0.5, 8-edge cones, the hypercube task, 3 fingers; contacts on the sides,
at least a fingertip radius from any crease):

- *planning*: from the same seeded random start, the behaviours (the state machine
  without the hand, Pregrasp off, so both start from the same contacts) and A* over
  (u, v) cells; the sampler draws its own contact sets. Starts are ``uniform`` over the
  sides (with friction 0.5 often sufficient already) or ``clustered``: all contacts within
  0.4 rad of one azimuth at one height, a one-sided grasp that has to be opened up. Per
  run: time to the first sufficient grasp and the epsilon of the grasp returned;
- *physics*: each method's grasp for the hand (the behaviours with the hand in the loop;
  A*'s and the sampler's checked for reach, the sampler's candidates tried in epsilon
  order), executed by ``trial(object, points, normals, palm)`` (the workcell's trial:
  planning never imports sim, the caller passes it); an unreachable grasp is not sent
  and counts as a failure.

A*'s rows also carry its set-up time (building every cell's hit, generators and
accessibility before the search: docs/design.md's "needs the complete model"), and the
summaries its median and median share of A*'s time.

Times are to the first sufficient grasp; a run that never reached one counts as longer
than any that did (its medians and ratios are ``None`` where more than half never did),
and the per-run ``time_s`` of such a run is the time it spent before giving up. The
speed-up is given both as the median of the per-run ratios (A* over behaviours, same
start; runs where neither reached one left out) and as the ratio of the two medians.
Each timed method starts from empty ray-hit caches (none runs on another's casts), after
one untimed warm-up run of each. Figures are medians and rates; nothing here asserts a
timing.
"""

from __future__ import annotations

import time

import numpy as np

from graspsense.modeling.base.metrics import finite_median

__all__ = ["bench_grasp", "summary", "GRASP_OBJECTS"]

#: The catalogue objects of the issue: box, cube, hexagonal prism, cylinder, L-prism and
#: a pybullet_data mesh.
GRASP_OBJECTS = ("box:0.1,0.06,0.04", "cube", "ngon:6", "cylinder", "lshape", "duck")


def _finite(x):
    """``x``, or None where it is not finite (JSON has no infinity): a median over runs
    of which more than half never reached a sufficient grasp."""
    return float(x) if np.isfinite(x) else None


def _reached(p: dict) -> float:
    """A run's time to its first sufficient grasp (s); inf when it never found one."""
    return p["time_s"] if p["goal"] else np.inf


def summary(sel: list) -> dict:
    """Rates and medians over benchmark rows (module doc): per method the goal rate,
    the median time to a first sufficient grasp and the median epsilon (and with physics
    the success and reachable rates); the speed-ups of A* over the behaviours."""
    out = {"runs": len(sel)}
    med = {}
    for m in ("behaviours", "astar", "sampling"):
        pl = [r["planning"][m] for r in sel]
        med[m] = float(np.median([_reached(p) for p in pl]))
        out[m] = {"goal_rate": float(np.mean([p["goal"] for p in pl])),
                  "median_time_to_first_sufficient_s": _finite(med[m]),
                  "median_epsilon": finite_median([p["epsilon"] for p in pl])}
        if m == "astar" and pl and all("setup_s" in p for p in pl):
            # how much of A*'s time is building the complete model before it searches
            out[m]["median_setup_s"] = float(np.median([p["setup_s"] for p in pl]))
            out[m]["median_setup_share"] = float(np.median([p["setup_s"] / p["time_s"]
                                                            for p in pl]))
        if all("physics" in r for r in sel) and sel:
            ph = [r["physics"][m] for r in sel]
            out[m]["success_rate"] = float(np.mean([p["held"] for p in ph]))
            out[m]["reachable_rate"] = float(np.mean([p["reachable"] for p in ph]))
    pairs = [(_reached(r["planning"]["astar"]), _reached(r["planning"]["behaviours"]))
             for r in sel]
    ratios = [a / b for a, b in pairs if np.isfinite(a) or np.isfinite(b)]
    out["median_ratio_astar_over_behaviours"] = _finite(float(np.median(ratios))) \
        if ratios else None
    out["ratio_of_medians_astar_over_behaviours"] = _finite(
        med["astar"] / med["behaviours"])
    return out


def _start(P, rng, starts: str) -> np.ndarray:
    """Three starting contacts (3, 2): uniform over the sides, or clustered on one side."""
    if starts == "uniform":
        return np.array([P.sample(rng, j) for j in range(3)])
    first = P.sample(rng, 0)
    return np.array([first] + [P.sample(rng, j, u=first[0], v=first[1], jitter=0.4)
                               for j in (1, 2)])


def _planning(P, start, s: int, astar_time_limit: float, samples: int):
    """The three planners from one start, each from empty ray-hit caches (no method runs
    on another's casts): the row's ``planning`` part and A*'s result."""
    from graspsense.planning.spatial.astar import astar_plan_3d
    from graspsense.planning.spatial.sampling import sample_grasp
    from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

    P.clear_caches()
    b = plan_grasp_3d(P, Planner3DConfig(seed=s, use_pregrasp=False), init=start)
    P.clear_caches()
    a = astar_plan_3d(P, start, time_limit=astar_time_limit)
    P.clear_caches()
    smp = sample_grasp(P, 3, samples=samples, seed=s)
    return {
        "behaviours": {"goal": b.goal, "time_s": b.time_to_goal_s or b.time_s,
                       "epsilon": P.evaluate(b.uv).epsilon},
        "astar": {"goal": a.found, "time_s": a.time_s, "setup_s": a.setup_s,
                  "reason": a.reason, "epsilon": P.evaluate(a.uv).epsilon},
        "sampling": {"goal": smp.uv is not None, "time_s": smp.time_to_first_s,
                     "epsilon": smp.epsilon}}, a


def _physics(P, obj, s: int, a, hand, trial, samples: int) -> dict:
    """Each method's grasp with the hand (the behaviours and sampling plan with it; A*'s
    contacts get the hand's reach), executed by ``trial``: held, reachable, plan time."""
    from graspsense.planning.spatial.reach import reach
    from graspsense.planning.spatial.sampling import sample_grasp
    from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

    phys = {}
    t0 = time.perf_counter()
    bh = plan_grasp_3d(P, Planner3DConfig(seed=s, hand=hand))
    cands = {"behaviours": (bh.uv, bh.reach, time.perf_counter() - t0),
             "astar": (a.uv, None, None)}
    t0 = time.perf_counter()
    sh = sample_grasp(P, 3, samples=samples, seed=s, hand=hand)
    cands["sampling"] = (sh.uv, sh.reach, time.perf_counter() - t0)
    for name, (uv, r, t) in cands.items():
        held = False
        if uv is not None:
            h = P.surface(uv)
            if r is None and h.valid.all():
                r = reach(h.points, h.normals, hand, triangles=P.triangles)
            if r is not None and r.reachable:
                palm = (r.X_OH, r.assignment, r.joints)
                held = bool(trial(obj, h.points, h.normals, palm))
        phys[name] = {"held": held, "reachable": bool(r is not None and r.reachable),
                      "plan_s": t}
    return phys


def _progress_line(row) -> str:
    pl = row["planning"]
    msg = (f"bench grasp: {row['object']} seed {row['seed']}: behaviours "
           f"{pl['behaviours']['time_s'] * 1e3:.0f} ms, A* "
           f"{pl['astar']['time_s'] * 1e3:.0f} ms ({pl['astar']['reason']})")
    if "physics" in row:
        msg += " | held: " + ", ".join(
            f"{k} {'yes' if v['held'] else 'no'}" for k, v in row["physics"].items())
    return msg


def bench_grasp(objects=GRASP_OBJECTS, seeds: int = 10, surface=None, trial=None,
                astar_time_limit: float = 30.0, samples: int = 200, starts: str = "uniform",
                progress=None) -> dict:
    """Run the grasp benchmark.

    Parameters
    ----------
    surface : callable(obj) -> (ndarray (n, 3, 3), str)
        The object's ground-truth surface and its surface coordinates (``prism`` or
        ``spherical``): the catalogue's, from the caller.
    trial : callable(obj, points, normals, palm) -> bool, optional
        Executes a grasp; without it the physics part is skipped.
    """
    from graspsense.modeling.hand import HandSpec
    from graspsense.planning.spatial.astar import astar_plan_3d
    from graspsense.planning.spatial.scenario import SpatialScenario
    from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d

    if surface is None:
        raise ValueError("bench_grasp needs a surface(obj) function")
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    if starts not in ("uniform", "clustered"):
        raise ValueError(f"starts must be uniform or clustered, got '{starts}'")
    hand = HandSpec()
    rows = []
    warm = False
    for obj in objects:
        tris, param = surface(obj)
        P = SpatialScenario.for_hand(hand, contact="friction", mu=0.5, task="hypercube",
                                     param=param).problem(tris)
        for s in range(seeds):
            start = _start(P, np.random.default_rng(2000 + s), starts)
            if not warm:
                # warm-up: imports and first-call costs must not land on the first timed run
                plan_grasp_3d(P, Planner3DConfig(seed=s, use_pregrasp=False), init=start)
                astar_plan_3d(P, start, time_limit=min(astar_time_limit, 1.0))
                warm = True
            planning, a = _planning(P, start, s, astar_time_limit, samples)
            row = {"object": obj, "seed": s, "planning": planning}
            if trial is not None:
                row["physics"] = _physics(P, obj, s, a, hand, trial, samples)
            rows.append(row)
            if progress:
                progress(_progress_line(row))
    per_object = [{"object": o, **summary([r for r in rows if r["object"] == o])}
                  for o in objects]
    return {"benchmark": "grasp", "seeds": seeds, "starts": starts,
            "contact": "friction mu 0.5, 8 edges",
            "task": "hypercube", "overall": summary(rows), "per_object": per_object,
            "runs": rows}
