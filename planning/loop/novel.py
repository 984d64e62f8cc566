"""``graspsense bench novel``: grasps on objects nobody here chose, run as a study.

The objects are a fixed set (:mod:`graspsense.sim.object_sets`): by default 40
development objects drawn by a fixed seed from pybullet_data's ``random_urdfs`` 100-999,
each scaled to 8 cm; the held-out set (``random_urdfs`` 000-099 and the named meshes) is
for judging, never for tuning. Beside them, the catalogue the planners were built around.

Per object and seed, on the ground-truth mesh, side by side in one process:

- *behaviours*: the spatial state machine with the hand in the loop (what ``graspsense
  grasp`` plans), its grasp executed in the physics trial;
- *sampling*: the baseline (random contact sets ranked by epsilon, the best the hand
  reaches), executed the same way.

A grasp the hand cannot reach is not sent and counts as not held, as does a run whose
object cannot be made (a mesh file without a finite vertex: the row says so, the study
goes on); one the planner returned without reaching its goal is sent, as ``graspsense
grasp`` sends it (the sampler returns only goals). Per run: held, the goal (covered and
sufficient), epsilon, planning and trial time. With
``loop`` the closed loop (``graspsense explore``, defaults but the settings given) runs
per object as a resumable sweep, and adds held, touches used and wall time; once per touch
rule asked for (the local estimate, the literal rules), with what touch did to the model
near the grasp's contacts (:func:`touch_effect`).

Summaries per object and overall: held rate per method, the median epsilon and times.
Nothing here asserts a rate or a time: the figures are for reading.
"""

from __future__ import annotations

import time

import numpy as np

from graspsense.modeling.base.metrics import finite_median

__all__ = ["bench_novel", "novel_run", "summarise", "touch_effect"]

METHODS = ("behaviours", "sampling")


def novel_run(obj: str, seed: int, surface, trial, samples: int = 200) -> dict:
    """One object and seed (module doc): a row.

    Parameters
    ----------
    surface : callable(obj) -> (ndarray (n, 3, 3), str, dict)
        The ground-truth triangles (object frame, m), their surface coordinates and the
        object's facts (``extent_m``, ``mass_kg``).
    trial : callable(obj, points (k, 3), normals (k, 3), palm) -> dict or None
        Executes a grasp: ``held`` and whatever else it reports (the workcell's: the
        worst rotation and displacement, the fingertips in contact while closing, the
        phase it slipped in), or None when a finger cannot reach its contact.
    """
    from graspsense.modeling.hand import HandSpec
    from graspsense.planning.spatial.grasp import plan_spatial_grasp
    from graspsense.planning.spatial.sampling import sample_grasp
    from graspsense.planning.spatial.scenario import SpatialScenario

    row = {"object": obj, "seed": int(seed)}
    plans = dict.fromkeys(METHODS, (None, None, None, 0.0))  # (uv, reach, quality, plan_s)
    try:
        tris, param, facts = surface(obj)
    except ValueError as exc:
        # the object itself cannot be made (random:168's mesh file has no finite vertex):
        # its runs fail with what went wrong, for both methods alike, not the study
        facts, row["error"], todo = {}, _error_text(exc), ()
        row.update({f"{m}_error": row["error"] for m in METHODS})
    else:
        hand = HandSpec()
        P = SpatialScenario.for_hand(hand, param=param).problem(tris)
        row.update(facts)
        todo = METHODS
    for name in todo:
        t0 = time.perf_counter()
        try:
            if name == "behaviours":
                g = plan_spatial_grasp(P, hand, "behaviours", seed=seed)
                plans[name] = (g.uv, g.reach, g.quality, time.perf_counter() - t0)
            else:
                s = sample_grasp(P, hand.fingers, samples=samples, seed=seed, hand=hand)
                plans[name] = (s.uv, s.reach, None if s.uv is None else P.evaluate(s.uv),
                               time.perf_counter() - t0)
        except (ValueError, RuntimeError) as exc:
            # no accessible surface, or a planner's internal error: this run fails, with
            # what went wrong, not the study (whose other runs are an hour's work)
            plans[name] = (None, None, None, time.perf_counter() - t0)
            row[f"{name}_error"] = _error_text(exc)
    for name, (uv, reach, q, plan_s) in plans.items():
        r = {"goal": bool(q is not None and q.goal),
             "epsilon": None if q is None else float(q.epsilon), "plan_s": plan_s,
             "reachable": bool(reach is not None and reach.reachable), "sent": False,
             "held": False}
        if uv is not None and facts.get("mass_kg"):
            r["required_grip_N"] = _required_grip(P, uv, facts["mass_kg"])
        if trial is not None and uv is not None and r["reachable"]:
            h = P.surface(uv)
            t0 = time.perf_counter()
            res = trial(obj, h.points, h.normals, (reach.X_OH, reach.assignment,
                                                    reach.joints))
            r["trial_s"] = time.perf_counter() - t0
            if res is not None:
                r.update(res, sent=True, held=bool(res["held"]))
        row[name] = r
    return row


def _error_text(exc: Exception) -> str:
    """What went wrong, on one line: the exception's type and its message's first line."""
    return f"{type(exc).__name__}: {str(exc).splitlines()[0]}"


def _required_grip(P, uv, mass_kg: float) -> float | None:
    """The total normal force (N) the grasp ``uv`` needs against the trial's wrenches
    (:func:`planning.tasks.trial_task` at the problem's moment scale); None when out of
    reach (infinite)."""
    from graspsense.planning.tasks import trial_task
    from graspsense.planning.wrench import required_grip

    g = P.generators(uv)
    f = required_grip(g, P.normal_weights(g), trial_task(mass_kg, P.rho))
    return f if np.isfinite(f) else None


def summarise(rows: list) -> dict:
    """Held rates, goal rates and medians per method over rows; ``errors``: the runs
    whose object could not be made (counted, for both methods, as not held)."""
    out = {"runs": len(rows), "errors": sum("error" in r for r in rows)}
    for m in METHODS:
        rs = [r[m] for r in rows]
        out[m] = {"held": int(sum(r["held"] for r in rs)),
                  "held_rate": float(np.mean([r["held"] for r in rs])) if rs else None,
                  "goal_rate": float(np.mean([r["goal"] for r in rs])) if rs else None,
                  "median_epsilon": finite_median([r["epsilon"] for r in rs]),
                  "median_plan_s": finite_median([r["plan_s"] for r in rs])}
    return out


def _loop_part(objects, loop: dict, progress) -> dict:
    """The closed loop per object (a sweep per touch rule): ``{rule: {"per_object",
    "by_policy", "near_chamfer", "rows"}}``."""
    from pathlib import Path

    from graspsense.planning.loop.sweep import sweep

    out = {}
    for rule in tuple(loop.get("rules", ("local",))):
        settings = {**(loop.get("settings") or {}), "touch_rules": rule}
        r = sweep(list(objects), loop.get("seeds", 1), tuple(loop.get("policies", ("task",))),
                  out=Path(loop["out"]) / rule, workers=loop.get("workers", 2),
                  settings=settings, progress=progress)
        per = {}
        for row in r["rows"]:
            d = per.setdefault(row["object"], {"runs": 0, "held": 0, "touches_used": [],
                                               "wall_s": []})
            d["runs"] += 1
            d["held"] += bool(row.get("held"))
            d["touches_used"].append(row.get("touches_used"))
            d["wall_s"].append(row.get("wall_s"))
        for d in per.values():
            d["median_touches_used"] = finite_median(d.pop("touches_used"))
            d["median_wall_s"] = finite_median(d.pop("wall_s"))
        out[rule] = {"per_object": per, "by_policy": r["by_policy"],
                     "near_chamfer": touch_effect(r["rows"]), "rows": r["rows"]}
    return out


def touch_effect(rows: list) -> dict:
    """What touch did to the model over finished loop rows: how often the Chamfer near
    the grasp's contacts after touch was no worse than before, the median ratio after /
    before there, the worst whole-model ratio, and the median share of the true surface
    near the contacts inside the prisms before and after (all None without such rows)."""
    near = [(r["near_chamfer_before_m"], r["near_chamfer_after_m"]) for r in rows
            if r.get("near_chamfer_before_m") and r.get("near_chamfer_after_m") is not None
            and np.isfinite(r["near_chamfer_before_m"])]
    whole = [r["chamfer_after_m"] / r["chamfer_before_m"] for r in rows
             if r.get("chamfer_before_m") and r.get("chamfer_after_m") is not None]
    ratios = [a / b for b, a in near]
    return {"runs": len(near),
            "no_worse_rate": float(np.mean([x <= 1.0 for x in ratios])) if ratios else None,
            "median_ratio": finite_median(ratios),
            "worst_whole_ratio": float(max(whole)) if whole else None,
            "median_in_prisms_before": finite_median([r.get("near_in_prisms_before")
                                                      for r in rows]),
            "median_in_prisms_after": finite_median([r.get("near_in_prisms_after")
                                                     for r in rows])}


def bench_novel(objects, seeds: int, surface, trial=None, catalogue=(), loop=None,
                workers: int = 1, samples: int = 200, progress=None) -> dict:
    """Run the study (module doc).

    Parameters
    ----------
    objects : sequence of str
        The object specs studied (the development sample by default, from the caller).
    seeds : int
        Seeds ``0..seeds-1`` per object.
    surface, trial : callables
        As :func:`novel_run` takes them (the workcell's, from the caller: planning never
        imports the simulator). They must be picklable when ``workers > 1``.
    catalogue : sequence of str
        Objects reported beside them, in a table of their own.
    loop : dict or None
        ``{"out": FOLDER, "seeds", "policies", "workers", "settings", "rules"}``: run the
        closed loop too, once per touch rule (``rules``, default ``("local",)``), each
        in ``FOLDER/RULE``.
    workers : int
        Processes for the ground-truth runs.
    """
    if int(seeds) != seeds or seeds < 1:
        raise ValueError(f"seeds must be a whole number >= 1, got {seeds}")
    if not objects:
        raise ValueError("bench novel needs at least one object")
    say = progress or (lambda m: None)
    jobs = [(o, s) for o in list(objects) + list(catalogue) for s in range(int(seeds))]
    rows = _run_jobs(jobs, surface, trial, samples, workers, say)
    out = {"benchmark": "novel", "seeds": int(seeds), "samples": samples,
           "objects": list(objects), "catalogue": list(catalogue)}
    for part, names in (("novel", list(objects)), ("catalogue_table", list(catalogue))):
        if not names:
            continue
        sel = [r for r in rows if r["object"] in names]
        out[part] = {"overall": summarise(sel),
                     "per_object": [{"object": o, **summarise(
                         [r for r in sel if r["object"] == o])} for o in names]}
    if loop is not None:
        out["loop"] = _loop_part(objects, loop, say)
    out["runs"] = rows
    return out


def _run_jobs(jobs, surface, trial, samples, workers, say) -> list:
    """Every ``(object, seed)`` row, in the jobs' order, in ``workers`` processes."""
    rows = []
    if workers <= 1:
        for k, (o, s) in enumerate(jobs):
            rows.append(novel_run(o, s, surface, trial, samples))
            say(_line(rows[-1], k + 1, len(jobs)))
        return rows
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(novel_run, o, s, surface, trial, samples) for o, s in jobs]
        for k, f in enumerate(futures):
            rows.append(f.result())
            say(_line(rows[-1], k + 1, len(jobs)))
    return rows


def _line(row, k: int, n: int) -> str:
    if "error" in row:
        return f"bench novel [{k}/{n}]: {row['object']} seed {row['seed']}: {row['error']}"
    return (f"bench novel [{k}/{n}]: {row['object']} seed {row['seed']}: " + ", ".join(
        f"{m} {'held' if row[m]['held'] else 'not held'}" for m in METHODS))
