"""``graspsense bench loop``: the touch policies side by side over the catalogue.

Every object of :data:`OBJECTS` and seeds ``0..N-1`` is explored once per policy (a
sweep, :func:`planning.loop.sweep.sweep`, so the runs are resumable and parallel), each run with
the same views, touch budget and trust. Per policy it reports the success rate, the
median touches to a holding grasp (a run that never held counts as more than any
budget), the median Chamfer error near the final contacts, and the ratios of ``task``
against ``random`` and ``even``. Per run the rows carry each stage's time.
"""

from __future__ import annotations

import numpy as np

from graspsense.planning.loop.sweep import sweep

__all__ = ["bench_loop", "OBJECTS", "POLICIES_COMPARED"]

OBJECTS = ("box:0.1,0.06,0.04", "cube", "ngon:6", "cylinder", "lshape", "duck")
POLICIES_COMPARED = ("task", "uncertainty", "random", "even")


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
