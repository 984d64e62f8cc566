"""Refinement: fold touches into a patch model one by one, the force model kept current.

:func:`refine` is the loop behind ``graspsense model``: each touch goes through the touch
rules (:mod:`modeling.spatial.touch`) and the patches it changed go through the force model's
incremental update (:class:`modeling.spatial.force_model.ForceModel3D`), so the coefficients are
current after every step at a cost that depends on the change, not on the model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.force_model import ForceModel3D
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.modeling.spatial.surface_coords import make_param
from graspsense.modeling.spatial.touch import integrate_touch

__all__ = ["RefineStep", "RefineResult", "build_force_model3d", "refine", "parse_pair"]


def parse_pair(text: str, what: str) -> tuple[int, int]:
    """Parse ``AxB`` (e.g. ``8x8``) into two whole numbers."""
    parts = str(text).lower().split("x")
    try:
        a, b = (int(p) for p in parts)
    except ValueError as exc:
        raise ValueError(f"{what} must be written AxB with whole numbers, got '{text}'") from exc
    if a < 0 or b < 0:
        raise ValueError(f"{what} must be non-negative, got '{text}'")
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
    model: PatchModel
    force: ForceModel3D
    steps: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)  # F after each step, step 0 = start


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
        upd = integrate_touch(patches, p, n, cones=cones, **touch_options)
        changed = upd.added + upd.modified
        rows = [patches.index_of(pid) for pid in changed]
        t0 = time.perf_counter()
        out = force.update(removed=upd.removed + upd.modified, added_ids=changed,
                           added_tris=patches.triangles[rows] if rows else None,
                           added_normals=patches.normals[rows] if rows else None)
        dt = time.perf_counter() - t0
        res.steps.append(RefineStep(k, upd.kind, upd.consistent, upd.removed, upd.added,
                                    upd.modified, int(len(out["cells"])), dt))
        if keep_history:
            res.coefficients.append(force.F.copy())
    return res
