"""``graspsense bench loop`` and ``bench touch``: the touch policies side by side.

``bench loop`` runs them over the catalogue:

Every object of :data:`OBJECTS` and seeds ``0..N-1`` is explored once per policy (a
sweep, :func:`planning.loop.sweep.sweep`, so the runs are resumable and parallel), each run with
the same views, touch budget and trust. Per policy it reports the success rate, the
median touches to a holding grasp (a run that never held counts as more than any
budget), the median Chamfer error near the final contacts, and the ratios of ``task``
against ``random`` and ``even``. Per run the rows carry each stage's time.

``bench touch`` (:func:`bench_touch`) measures them as touch-only reconstruction work
reports them: every run spends its whole probe budget (``touch_all``), and per policy the
median over runs of ``100 x`` the Chamfer after ``k`` probes over the Chamfer before
(vision's), for ``k = 1 .. budget``, beside :data:`ANCHOR`'s published figures. The same
objects are also explored as the loop runs them (touching until the plan is trusted),
for the policies' touches to a holding grasp and what touch did near the grasp's
contacts (``100 x`` near-contact Chamfer after over before).
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.metrics import finite_median
from graspsense.planning.loop.sweep import sweep

__all__ = ["bench_loop", "bench_touch", "touch_curves", "OBJECTS", "POLICIES_COMPARED",
           "ANCHOR"]

OBJECTS = ("box:0.1,0.06,0.04", "cube", "ngon:6", "cylinder", "lshape", "duck")
POLICIES_COMPARED = ("task", "uncertainty", "random", "even")

#: Active-3D-Vision-and-Touch (Smith et al., NeurIPS 2021): 100 x Chamfer after 5 touches
#: over Chamfer before, as that paper reports it (its objects and its learned policies;
#: quoted for reading beside ours, not measured here)
ANCHOR = {"touches": 5,
          "touch_only": {"random": 36.4, "even": 33.3, "best_learned": 29.9},
          "vision_and_touch": {"random": 94.6, "best_learned": 91.8}}


def bench_loop(seeds: int = 5, workers: int = 2, out="runs/bench_loop", objects=OBJECTS,
               policies=POLICIES_COMPARED, settings: dict | None = None,
               progress=None) -> dict:
    """Run the comparison (module doc); returns the JSON-able result."""
    r = sweep(list(objects), seeds, tuple(policies), out=out, workers=workers,
              settings=settings, progress=progress)
    by = r["by_policy"]
    out_d = {"objects": list(objects), "seeds": seeds, "policies": list(policies),
             "settings": r["settings"], "by_policy": by, "rows": r["rows"]}
    cmp = {}
    if "task" in by:
        for other in ("random", "even", "uncertainty"):
            if other in by:
                a, b = by["task"], by[other]
                cmp[f"task_vs_{other}"] = {
                    "median_touches_to_hold": [a["median_touches_to_hold"],
                                               b["median_touches_to_hold"]],
                    "fewer_touches": bool(a["median_touches_to_hold"] <
                                          b["median_touches_to_hold"]),
                    "median_near_chamfer_m": [a["median_near_chamfer_after_m"],
                                              b["median_near_chamfer_after_m"]],
                    "lower_near_chamfer": bool(
                        a["median_near_chamfer_after_m"] is not None and
                        b["median_near_chamfer_after_m"] is not None and
                        a["median_near_chamfer_after_m"] < b["median_near_chamfer_after_m"]),
                    "success_rate": [a["success_rate"], b["success_rate"]]}
    out_d["comparison"] = cmp
    done = [x for x in r["rows"] if x["status"] == "done" and x["wall_s"] is not None]
    out_d["median_wall_s"] = float(np.median([x["wall_s"] for x in done])) if done else None
    return out_d


def touch_curves(rows: list, k_max: int = 8) -> dict:
    """Per policy, over the finished rows that carry ``chamfer_by_probe_m``: for each
    ``k = 1 .. k_max`` the median of ``100 x`` Chamfer after ``k`` probes over Chamfer
    before, and how many runs reached ``k`` probes (a run whose policy ran out of targets
    reaches fewer)."""
    out = {}
    for p in sorted({r["policy"] for r in rows}):
        curves = [r["chamfer_by_probe_m"] for r in rows
                  if r["policy"] == p and r["status"] == "done" and r.get("chamfer_by_probe_m")
                  and r["chamfer_by_probe_m"][0]]
        ratio = {k: finite_median([100.0 * c[k] / c[0] for c in curves if len(c) > k])
                 for k in range(1, k_max + 1)}
        out[p] = {"runs": len(curves), "ratio_x100": ratio,
                  "runs_reaching": {k: sum(len(c) > k for c in curves)
                                    for k in range(1, k_max + 1)}}
    return out


def _near_ratio(rows: list, policy: str):
    return finite_median([100.0 * r["near_chamfer_after_m"] / r["near_chamfer_before_m"]
                    for r in rows if r["policy"] == policy and r["status"] == "done"
                    and r.get("near_chamfer_before_m") and r.get("near_chamfer_after_m")
                    is not None])


def bench_touch(objects, seeds: int = 1, workers: int = 2, out="runs/bench_touch",
                policies=POLICIES_COMPARED, settings: dict | None = None,
                progress=None) -> dict:
    """The touch-only comparison and the loop's (module doc) on ``objects`` x seeds
    ``0..seeds-1`` x ``policies``: two resumable sweeps, ``OUT/curve`` (the whole budget
    spent) and ``OUT/hold`` (the loop as it runs); returns the JSON-able result."""
    from pathlib import Path

    base = dict(settings or {})
    k_max = int(base.get("touches", 8))
    curve = sweep(list(objects), seeds, tuple(policies), out=str(Path(out) / "curve"),
                  workers=workers, settings={**base, "touch_all": True}, progress=progress)
    hold = sweep(list(objects), seeds, tuple(policies), out=str(Path(out) / "hold"),
                 workers=workers, settings=base, progress=progress)
    curves = touch_curves(curve["rows"], k_max)
    by = {}
    for p in policies:
        h = hold["by_policy"].get(p, {})
        by[p] = {**curves.get(p, {"runs": 0}),
                 "success_rate": h.get("success_rate"),
                 "median_touches_to_hold": h.get("median_touches_to_hold"),
                 "near_ratio_x100": _near_ratio(hold["rows"], p)}
    cmp = {}
    for other in ("random", "even"):
        if "task" in by and other in by:
            a, b = by["task"], by[other]
            cmp[f"task_vs_{other}"] = {
                "median_touches_to_hold": [a["median_touches_to_hold"],
                                           b["median_touches_to_hold"]],
                "near_ratio_x100": [a["near_ratio_x100"], b["near_ratio_x100"]],
                "fewer_touches": _less(a["median_touches_to_hold"],
                                       b["median_touches_to_hold"]),
                "lower_near_ratio": _less(a["near_ratio_x100"], b["near_ratio_x100"])}
    return {"objects": list(objects), "seeds": seeds, "policies": list(policies),
            "settings": curve["settings"], "by_policy": by, "comparison": cmp,
            "anchor": ANCHOR, "rows": {"curve": curve["rows"], "hold": hold["rows"]}}


def _less(a, b) -> bool | None:
    """``a < b`` for two medians, None when either is missing (no finished run)."""
    if a is None or b is None:
        return None
    return bool(a < b)
