"""``graspsense bench refold``: touch rules and estimate settings side by side on
recorded runs, without running the loop again.

A closed-loop run records the model vision gave (``model/step_000.npz``), every touch
in order (``touches.jsonl``: the probes and the fingertips' contacts), the final
contacts (the last plan in ``steps.jsonl``) and the true mesh (``ground_truth/``). Each
*variant* here folds the same touches into the same vision model again
(:func:`modeling.spatial.refine.fold_touch`, probes carving their paths as in the loop,
fingertips not) and is measured as the loop measures its own model: the Chamfer near the
final contacts and of the whole model, after over before, and the share of the true
surface near the contacts inside the prisms (calibration). The touches are where the
recorded run's policy put them, so a variant is judged on the estimate alone, the
policy's choices held fixed; the loop itself (``graspsense sweep``) is the test of both.

A variant is ``RULES[:NAME=VALUE,...]``: touch rules (``local`` or ``literal``) and, for
``local``, settings of :class:`modeling.spatial.surface_estimate.LocalEstimate`, for
example ``local:length=0.0075``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from graspsense.modeling.base.metrics import finite_median

__all__ = ["parse_variant", "refold_run", "bench_refold", "find_runs"]


def parse_variant(text: str) -> tuple[str, dict]:
    """``RULES[:NAME=VALUE,...]`` as ``(rules, settings)``.

    Raises
    ------
    ValueError
        Unknown rules, a setting that is not ``NAME=NUMBER``, or settings for ``literal``.
    """
    from graspsense.modeling.spatial.surface_estimate import LocalEstimate
    from graspsense.modeling.spatial.touch import TOUCH_RULES

    rules, _, rest = str(text).strip().partition(":")
    if rules not in TOUCH_RULES:
        raise ValueError(f"variant '{text[:60]}': unknown touch rules '{rules[:40]}'; "
                         f"expected one of {', '.join(TOUCH_RULES)}")
    settings: dict = {}
    for item in (x.strip() for x in rest.split(",") if x.strip()):
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or name not in LocalEstimate.__dataclass_fields__:
            raise ValueError(f"variant '{text[:60]}': '{item[:40]}' is not NAME=VALUE with "
                             f"NAME one of {', '.join(LocalEstimate.__dataclass_fields__)}")
        try:
            settings[name] = float(value)
        except ValueError:
            raise ValueError(f"variant '{text[:60]}': {name} must be a number, got "
                             f"'{value.strip()[:40]}'") from None
    if settings and rules != "local":
        raise ValueError(f"variant '{text[:60]}': only the local rules take settings")
    if "max_pieces" in settings:
        settings["max_pieces"] = int(settings["max_pieces"])
    LocalEstimate(**settings)  # refused now, with the estimate's own message
    return rules, settings


def find_runs(folder) -> list[Path]:
    """The closed-loop run directories under ``folder`` (a sweep's folder, its ``runs/``,
    or one run), sorted: each with ``steps.jsonl``, ``touches.jsonl``,
    ``model/step_000.npz`` and its ground truth."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"no run folder {folder}")
    cands = [folder] + sorted(p for p in folder.rglob("*") if p.is_dir())
    need = ("steps.jsonl", "touches.jsonl", "model/step_000.npz", "ground_truth/object.obj")
    runs = [p for p in cands if all((p / f).is_file() for f in need)]
    if not runs:
        raise ValueError(f"{folder}: no closed-loop run with its touches, vision model and "
                         "ground truth (steps.jsonl, touches.jsonl, model/step_000.npz, "
                         "ground_truth/)")
    return runs


def _recorded(run: Path) -> dict:
    from graspsense.modeling.base.files import read_jsonl
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.perception.dataset.touches import read_touches
    from graspsense.planning.loop.explore import true_surface_W

    truth, diagonal = true_surface_W(run)
    plans = [e for e in read_jsonl(run / "steps.jsonl") if e.get("kind") == "plan"]
    try:  # a contact off the surface is recorded as null: NaN here, then left out
        contacts = np.asarray(plans[-1]["points"] if plans else np.zeros((0, 3)),
                              float).reshape(-1, 3)
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{run / 'steps.jsonl'}: the last plan's 'points' must be a list "
                         "of (x, y, z) numbers") from None
    return {"truth": truth, "diagonal": diagonal,
            "contacts": contacts[np.isfinite(contacts).all(1)],
            "touches": read_touches(run / "touches.jsonl"),
            "vision": PatchModel.load(run / "model" / "step_000.npz")}


def refold_run(run, variants, noise: float = 5e-4, reach: float = 0.5) -> dict:
    """One recorded run's touches folded into its vision model once per variant
    (``(rules, settings)`` pairs, :func:`parse_variant`): per variant the near-contact
    and whole-model Chamfer after over before, the share of the true surface near the
    contacts inside the prisms before and after, and the median time per fold (s). Each
    model is measured as the loop measures its own
    (:func:`planning.loop.explore.model_metrics`)."""
    from graspsense.modeling.spatial.refine import fold_touch
    from graspsense.modeling.spatial.surface_estimate import LocalEstimate
    from graspsense.planning.loop.explore import model_metrics

    rec = _recorded(Path(run))
    m0, truth, C = rec["vision"], rec["truth"], rec["contacts"]
    floor_z = float(m0.triangles[..., 2].min()) if len(m0) else 0.0
    b = model_metrics(m0, truth, rec["diagonal"], C)
    near0 = b["near"]["chamfer_m"] if "near" in b else None
    out = {"run": str(run), "touches": len(rec["touches"]), "patches": len(m0),
           "near_chamfer_before_m": near0, "chamfer_before_m": b["whole"]["chamfer_m"],
           "in_prisms_before": b["near"]["in_prisms"] if "near" in b else None,
           "variants": {}}
    for rules, settings in variants:
        m, times = m0.copy(), []
        est = LocalEstimate(**settings) if rules == "local" else None
        for t in rec["touches"]:
            grasp = str(t.reason).startswith("grasp")
            t0 = time.perf_counter()
            fold_touch(m, t, carve=not grasp, reach=reach, floor_z=floor_z, noise=noise,
                       rules=rules, estimate=est)
            times.append(time.perf_counter() - t0)
        a = model_metrics(m, truth, rec["diagonal"], C)
        near = a["near"]["chamfer_m"] if "near" in a else None
        out["variants"][_name(rules, settings)] = {
            "near_ratio": None if near is None or not near0 else near / near0,
            "whole_ratio": a["whole"]["chamfer_m"] / b["whole"]["chamfer_m"],
            "in_prisms_after": a["near"]["in_prisms"] if "near" in a else None,
            "patches": len(m), "fold_s": float(np.median(times)) if times else None}
    return out


def _name(rules: str, settings: dict) -> str:
    return rules + (":" + ",".join(f"{k}={v:g}" for k, v in settings.items())
                    if settings else "")


def bench_refold(folder, variants=("local", "literal"), progress=None) -> dict:
    """Every run under ``folder`` (:func:`find_runs`) refolded per variant (module doc);
    per variant over the runs: the median near-contact and whole-model ratios, the runs
    no worse near the contacts, those more than 2% worse overall and the worst, the
    median calibration after, and the median time per fold; each ratio also against
    the first variant, run by run."""
    parsed = [parse_variant(v) for v in variants]
    names = [_name(*p) for p in parsed]
    if len(set(names)) != len(names):
        raise ValueError(f"the same variant twice in {', '.join(names)}")
    rows = []
    for k, run in enumerate(find_runs(folder)):
        rows.append(refold_run(run, parsed))
        if progress:
            v = rows[-1]["variants"]
            progress(f"bench refold: {k + 1} {Path(run).name}: " + ", ".join(
                f"{n} near {_r(v[n]['near_ratio'])} whole {_r(v[n]['whole_ratio'])}"
                for n in names))
    summary = {}
    for n in names:
        near = [r["variants"][n]["near_ratio"] for r in rows]
        whole = [r["variants"][n]["whole_ratio"] for r in rows]
        summary[n] = {
            "median_near_ratio": finite_median(near),
            "near_no_worse": sum(x is not None and x <= 1.0 for x in near),
            "median_whole_ratio": finite_median(whole),
            "whole_worse_over_2pct": sum(x > 1.02 for x in whole),
            "worst_whole_ratio": max(whole) if whole else None,
            "median_in_prisms_after": finite_median(
                [r["variants"][n]["in_prisms_after"] for r in rows]),
            "median_fold_s": finite_median([r["variants"][n]["fold_s"] for r in rows]),
            "median_near_against_first": finite_median(
                [a / b for a, b in zip(near, [r["variants"][names[0]]["near_ratio"]
                                              for r in rows], strict=True)
                 if a is not None and b]),
        }
    return {"benchmark": "refold", "folder": str(folder), "runs": len(rows),
            "variants": names,
            "median_in_prisms_before": finite_median([r["in_prisms_before"] for r in rows]),
            "by_variant": summary, "rows": json.loads(json.dumps(rows, default=float))}


def _r(x) -> str:
    return "-" if x is None else f"{x:.3f}"
