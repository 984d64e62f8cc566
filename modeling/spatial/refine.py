"""Refinement: fold touches into a patch model one by one, the force model kept current.

:func:`fold_touch` is the one touch update, used by ``graspsense model`` (through
:func:`refine`) and by the exploration agent: a touch that met the surface first carves
the free path to it (optionally) and then goes through the touch rules
(:mod:`graspsense.modeling.spatial.touch`); a probe that met nothing carves the free
space it swept. :func:`force_change` says what the change means to a force model (ids
removed, ids and triangles added), which its owner then applies incrementally
(:meth:`graspsense.modeling.spatial.force_model.ForceModel3D.update`), so the coefficients
are current after every step at a cost that depends on the change, not on the model.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.force_model import ForceModel3D
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.modeling.spatial.surface_coords import make_param
from graspsense.modeling.spatial.touch import TouchUpdate, integrate_miss, integrate_touch

__all__ = ["RefineStep", "RefineResult", "TouchDatum", "build_force_model3d", "fold_touch",
           "force_change", "refine", "parse_pair", "write_refinement"]


def parse_pair(text: str, what: str, bounds: tuple[int, int] | None = None) -> tuple[int, int]:
    """Parse ``AxB`` (e.g. ``8x8``) into two whole numbers, each in ``bounds`` (low, high;
    default: non-negative)."""
    parts = str(text).lower().split("x")
    try:
        a, b = (int(p) for p in parts)
    except ValueError as exc:
        raise ValueError(f"{what} must be written AxB with whole numbers, got '{text}'") from exc
    lo, hi = bounds or (0, None)
    if a < lo or b < lo:
        raise ValueError(f"{what} must be at least {lo}x{lo}, got '{text}'" if lo else
                         f"{what} must be non-negative, got '{text}'")
    if hi is not None and (a > hi or b > hi):
        raise ValueError(f"{what} must be at most {hi}x{hi}, got '{text}' (limits: "
                         "graspsense.modeling.base.limits.OPTIONS)")
    return a, b


@dataclass
class RefineStep:
    """One touch: what the rules did and what the force model paid for it."""

    index: int
    kind: str
    consistent: bool | None
    removed: list
    added: list
    modified: list
    cells: int
    update_s: float


@dataclass
class RefineResult:
    __repr__ = short_repr

    model: PatchModel
    force: ForceModel3D
    steps: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)  # F after each step, step 0 = start


@dataclass(frozen=True)
class TouchDatum:
    """A touch as the model sees it (a sensor stream's touch record has these fields too).

    Attributes
    ----------
    point, normal : ndarray, shape (3,)
        The touched point (m) and the measured outward normal (unit).
    hit : bool
        The probe met the surface (otherwise ``point`` and ``normal`` are not used).
    origin, direction : ndarray, shape (3,), optional
        Where the probe started and its unit direction (for carving its free path).
    travel : float, optional
        How far a probe that met nothing went (m).
    """

    point: np.ndarray
    normal: np.ndarray
    hit: bool = True
    origin: np.ndarray | None = None
    direction: np.ndarray | None = None
    travel: float | None = None


def fold_touch(patches: PatchModel, touch, carve: bool = True, reach: float = 0.5,
               floor_z: float | None = None, cones=None, **touch_options) -> TouchUpdate:
    """Fold one touch into ``patches`` (in place).

    Parameters
    ----------
    patches : PatchModel
    touch : TouchDatum or a touch record with the same fields
    carve : bool
        For a hit: first remove the patches the probe's path to the point crossed well
        before it (:func:`~graspsense.modeling.spatial.touch.integrate_miss` with the hit
        point). A fingertip's contact has no path worth carving.
    reach : float
        For a miss: the probe's travel (m), cut to the touch's own ``travel``.
    floor_z : float, optional
        For a miss: the support's height; free space is never carved below it.
    cones : VisualCones, optional
    touch_options
        For :func:`~graspsense.modeling.spatial.touch.integrate_touch`.

    Returns
    -------
    TouchUpdate
        With ``removed`` including what the path carved (``carved``). A miss that would
        carve the whole model away changes nothing.

    Raises
    ------
    ValueError
        When carving the path would leave no patch to touch.
    """
    if touch.hit:
        cut = integrate_miss(patches, touch.origin, touch.direction, 1.0,
                             hit_point=touch.point) if carve else TouchUpdate("carve")
        if len(patches) == 0:
            raise ValueError("a touch carved the whole model away")
        upd = integrate_touch(patches, touch.point, touch.normal, cones=cones,
                              **touch_options)
        # what the carve left of a patch joins the model; the touch rules may have taken
        # such a piece again (then it never joined) or changed it (it joins as it is now)
        born = set(cut.added)
        upd.added = [i for i in cut.added if i not in upd.removed] + upd.added
        upd.removed = sorted(cut.removed + [i for i in upd.removed if i not in born])
        upd.modified = [i for i in upd.modified if i not in born]
        upd.carved = list(cut.removed)
        return upd
    # the probe swept free space: what the model has across it is not there (as far as
    # the probe went freely, and never below the support)
    d = np.asarray(touch.direction, dtype=np.float64)
    free = getattr(touch, "travel", None)
    reach = min(reach, 0.0 if free is None else float(free))
    if floor_z is not None and d[2] < -1e-9:
        reach = min(reach, (touch.origin[2] - floor_z) / -d[2])
    # never carve the whole model away
    return integrate_miss(patches, touch.origin, d, reach, keep_some=True) if reach > 1e-6 \
        else TouchUpdate("carve")


def force_change(patches: PatchModel, upd: TouchUpdate) -> dict:
    """A touch's change as a force model's incremental update takes it: the ids that
    leave (``removed``: removed and modified patches), and the ids, triangles (k, 3, 3)
    and normals (k, 3) that join (added and modified ones, as they are now); ``None``
    for the arrays when nothing joins."""
    changed = upd.added + upd.modified
    rows = [patches.index_of(pid) for pid in changed]
    return {"removed": upd.removed + upd.modified, "added_ids": changed,
            "added_tris": patches.triangles[rows] if rows else None,
            "added_normals": patches.normals[rows] if rows else None}


def build_force_model3d(patches: PatchModel, param: str = "spherical", grid=(64, 32),
                        harmonics=(8, 8), contact: ContactModel3D | None = None,
                        center=None) -> ForceModel3D:
    """Batch-build the force model of a patch model."""
    prm = make_param(param, patches.triangles, center)
    fm = ForceModel3D(prm, grid, harmonics, contact)
    fm.build(patches.ids, patches.triangles, patches.normals)
    return fm


def refine(patches: PatchModel, points: np.ndarray, normals: np.ndarray,
           force: ForceModel3D, cones=None, keep_history: bool = True,
           **touch_options) -> RefineResult:
    """Integrate touches in order, updating ``force`` incrementally after each.

    Parameters
    ----------
    patches : PatchModel
        Modified in place.
    points, normals : ndarray, shape (k, 3)
        Touched points (m) and measured outward normals.
    force : ForceModel3D
        Built from ``patches``; kept current.
    cones : VisualCones, optional
    keep_history : bool
        Keep a copy of the coefficients after every step.
    touch_options
        Passed to :func:`modeling.spatial.touch.integrate_touch`.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    if len(pts) != len(nrm):
        raise ValueError(f"{len(pts)} touch points but {len(nrm)} normals")
    res = RefineResult(patches, force)
    if keep_history:
        res.coefficients.append(force.F.copy())
    for k, (p, n) in enumerate(zip(pts, nrm, strict=True)):
        upd = fold_touch(patches, TouchDatum(p, n), carve=False, cones=cones,
                         **touch_options)
        change = force_change(patches, upd)
        t0 = time.perf_counter()
        out = force.update(**change)
        dt = time.perf_counter() - t0
        res.steps.append(RefineStep(k, upd.kind, upd.consistent, upd.removed, upd.added,
                                    upd.modified, int(len(out["cells"])), dt))
        if keep_history:
            res.coefficients.append(force.F.copy())
    return res


def write_refinement(patches: PatchModel, points, normals, out, truth=None,
                     param: str = "spherical", grid=(64, 32), harmonics=(8, 8),
                     contact: ContactModel3D | None = None, misses: int = 0) -> dict:
    """What ``graspsense model`` does: build the force model of ``patches``, fold the
    touches in (:func:`refine`) and write the result into ``out``.

    Parameters
    ----------
    patches : PatchModel
        Modified in place.
    points, normals : ndarray, shape (k, 3)
        The touches that met the surface (m) and their outward normals.
    out : str or Path
        ``model/`` (``patches_refined.npz``/``.obj``, ``coefficients.npz`` after every
        step, ``steps.jsonl``) and ``figures/`` (diagram, spectrum, patches before and
        after) go there.
    truth : ndarray, shape (m, 3, 3), optional
        The true surface: Chamfer and F-score before and after
        (:func:`graspsense.modeling.base.metrics.surface_metrics`).
    misses : int
        Probes that met nothing (counted in the record; they carry no surface point).

    Returns
    -------
    dict
        Counts, settings, timings, metrics and the figures written.
    """
    from pathlib import Path

    from graspsense.modeling.base.files import save_npz, write_text
    from graspsense.modeling.base.metrics import surface_metrics
    from graspsense.modeling.base.plots import patches_figure
    from graspsense.modeling.figures import diagram_figure, spectrum_figure

    out = Path(out)
    t0 = time.perf_counter()
    force = build_force_model3d(patches, param, grid, harmonics, contact)
    build_s = time.perf_counter() - t0
    start = patches.copy()
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    res = refine(patches, pts, normals, force)
    model_dir = out / "model"
    patches.save(model_dir / "patches_refined.npz")
    patches.export_obj(model_dir / "patches_refined.obj")
    save_npz(model_dir / "coefficients.npz", F=np.array(res.coefficients),
             grid=np.array(grid), harmonics=np.array(harmonics))
    steps = [{"index": s.index, "kind": s.kind, "consistent": s.consistent,
              "removed": s.removed, "added": s.added, "modified": s.modified,
              "cells": s.cells, "update_s": s.update_s} for s in res.steps]
    write_text(model_dir / "steps.jsonl", "".join(json.dumps(s) + "\n" for s in steps))
    metrics = {} if truth is None else {
        name: surface_metrics(m.triangles, truth, n=20000, seed=0)
        for name, m in (("before", start), ("after", patches))}
    figs = out / "figures"
    written = [diagram_figure(force, figs / "diagram.png"),
               spectrum_figure(force, figs / "spectrum.png"),
               patches_figure(start.triangles, start.uncertainty,
                              figs / "patches_before.png", truth=truth,
                              title=f"before touch: {len(start)} patches"),
               patches_figure(patches.triangles, patches.uncertainty,
                              figs / "patches_after.png", truth=truth, points=pts,
                              title=f"after {len(pts)} touches: {len(patches)} patches")]
    kinds = {k: sum(s.kind == k for s in res.steps)
             for k in ("local", "reposition", "subdivide", "new")}
    return {"patches_before": len(start), "patches_after": len(patches),
            "touches": len(pts), "misses": int(misses), "kinds": kinds, "param": param,
            "grid": list(grid), "harmonics": list(harmonics), "build_s": build_s,
            "update_median_s": float(np.median([s.update_s for s in res.steps]))
            if res.steps else None,
            "metrics": metrics, "out": str(out), "figures": [str(p) for p in written]}
