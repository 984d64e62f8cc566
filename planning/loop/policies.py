"""Where the exploration agent touches (docs/design.md section 8, "Where to touch"): the
touch policies and what they share (:mod:`planning.loop.agent` runs them).

- ``task``: at the planned contacts whose uncertainty is above ``touch_floor`` (the most
  uncertain first); then around them (the most uncertain patch within ``near`` of a
  contact); then patches inconsistent with the visual cones; then the largest prism;
- ``uncertainty``: the largest prism anywhere;
- ``random``: a seeded uniform point of the surface;
- ``even``: uniform coverage: the surface point farthest from every earlier touch.

Every probe approaches along the model's normal at the target from ``standoff`` outside;
a target already tried (within 2 mm) is not asked for again; only targets a probe can
come at (at least ``probe_min_height`` above the support, not facing down) are chosen.
``cfg`` is the agent's :class:`planning.loop.agent.AgentConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.geometry import sample_surface
from graspsense.planning.spatial.problem import SpatialProblem

__all__ = ["POLICIES", "TouchRequest", "TriedTargets", "contact_uncertainty", "patch_rows",
           "select_touch", "uncertainty_at"]

POLICIES = ("task", "uncertainty", "random", "even")


@dataclass
class TouchRequest:
    """A touch the agent asks for: approach ``origin`` (3,) toward ``target`` (3,)
    (world, m), ``reason`` (policy and why), ``contact`` (the planned contact it is for,
    or None)."""

    origin: np.ndarray
    target: np.ndarray
    reason: str
    contact: int | None = None



def contact_uncertainty(patches, rows: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Model uncertainty (k,) (m) at contacts ``points`` (k, 3) on patch ``rows`` (k,):
    the prism height plus tilt times the distance from the patch's centroid."""
    rows = np.asarray(rows, dtype=np.int64)
    out = np.full(len(rows), np.inf)
    ok = rows >= 0
    if ok.any():
        r = rows[ok]
        d = np.linalg.norm(points[ok] - patches.centroids[r], axis=1)
        out[ok] = patches.uncertainty[r] + d * np.tan(np.minimum(patches.tilt[r], 1.5))
    return out


def uncertainty_at(patches, problem: SpatialProblem):
    """:func:`contact_uncertainty` one hit at a time, in plain floats, for a judge asked at
    every ray hit (``SpatialProblem.surface_ok``).

    Returns
    -------
    callable(point (3,), triangle row of ``problem``) -> float
        The uncertainty (m) there; ``inf`` on a triangle with no patch. Valid while the
        problem's triangles and the patches stay as they were.
    """
    rows = patch_rows(patches, problem, np.arange(len(problem.triangles))).tolist()
    unc, cen = patches.uncertainty.tolist(), patches.centroids.tolist()
    slope = np.tan(np.minimum(patches.tilt, 1.5)).tolist()

    def at(p, tri) -> float:
        r = rows[tri]
        return math.inf if r < 0 else unc[r] + math.dist(p, cen[r]) * slope[r]
    return at


class TriedTargets:
    """Targets already asked for (a target within ``tol`` of one is not asked again)."""

    def __init__(self, tol: float = 2e-3):
        self.points: list = []
        self.tol = tol

    def has(self, p) -> bool:
        return any(np.linalg.norm(p - q) < self.tol for q in self.points)

    def add(self, p) -> None:
        self.points.append(np.asarray(p, dtype=np.float64))


def _probe_ok(patches, cfg, base_z: float) -> np.ndarray:
    """Patches a probe can come at: high enough, not facing the support."""
    c = patches.centroids
    return (c[:, 2] >= base_z + cfg.probe_min_height) & (patches.normals[:, 2] > -0.5)


def _request(p, n_out, cfg, reason, contact=None) -> TouchRequest:
    p = np.asarray(p, dtype=np.float64)
    return TouchRequest(p + cfg.standoff * np.asarray(n_out), p, reason, contact)


def select_touch(policy: str, patches, problem: SpatialProblem, plan, cfg,
                 tried: TriedTargets, rng: np.random.Generator, cones=None) -> TouchRequest | None:
    """The next touch of ``policy`` (module doc), or None when it has nothing to ask."""
    if len(patches) == 0:
        return None
    ok = _probe_ok(patches, cfg, problem.base_z)
    cen = patches.centroids
    if policy == "task":
        h = problem.surface(plan.uv)
        rows = patch_rows(patches, problem, h.triangle)
        unc = contact_uncertainty(patches, rows, np.nan_to_num(h.points))
        for j in np.argsort(-unc, kind="stable"):
            if not (unc[j] > cfg.touch_floor and h.valid[j]):
                continue
            if not tried.has(h.points[j]):
                return _request(h.points[j], -h.normals[j], cfg,
                                f"task: contact {j} uncertain ({unc[j] * 1e3:.1f} mm)", int(j))
            r = rows[j]  # touched there already: the patch under it, at its centre
            if r >= 0 and ok[r] and not tried.has(cen[r]):
                return _request(cen[r], patches.normals[r], cfg,
                                f"task: the patch under contact {j} ({unc[j] * 1e3:.1f} mm)",
                                int(j))
        pts = h.points[h.valid]
        if len(pts):
            d = np.min(np.linalg.norm(cen[:, None] - pts[None], axis=2), axis=1)
            cand = np.flatnonzero(ok & (d < cfg.near) & (patches.uncertainty > cfg.touch_floor))
            for r in cand[np.argsort(-patches.uncertainty[cand], kind="stable")]:
                if not tried.has(cen[r]):
                    return _request(cen[r], patches.normals[r], cfg,
                                    f"task: near the contacts (prism "
                                    f"{patches.uncertainty[r] * 1e3:.1f} mm)")
        if cones is not None:
            bad = ~cones.contains(patches.triangles.reshape(-1, 3)).reshape(-1, 3).all(1)
            for r in np.flatnonzero(bad & ok):
                if not tried.has(cen[r]):
                    return _request(cen[r], patches.normals[r], cfg,
                                    "task: outside the visual cones")
        policy = "uncertainty"
    if policy == "uncertainty":
        order = np.lexsort((-patches.areas, -patches.uncertainty))
        for r in order:
            if ok[r] and not tried.has(cen[r]):
                return _request(cen[r], patches.normals[r], cfg,
                                f"uncertainty: largest prism "
                                f"({patches.uncertainty[r] * 1e3:.1f} mm)")
        return None
    samples, normals = _surface_samples(patches, ok, rng, 400)
    if len(samples) == 0:
        return None
    if policy == "random":
        for k in rng.permutation(len(samples)):
            if not tried.has(samples[k]):
                return _request(samples[k], normals[k], cfg, "random")
        return None
    if policy == "even":
        if not tried.points:
            d = np.linalg.norm(samples - samples.mean(0), axis=1)  # start: the farthest out
        else:
            T = np.array(tried.points)
            d = np.min(np.linalg.norm(samples[:, None] - T[None], axis=2), axis=1)
        k = int(np.argmax(d))
        if tried.has(samples[k]):
            return None
        return _request(samples[k], normals[k], cfg, "even: farthest from earlier touches")
    raise ValueError(f"unknown policy '{policy}'")


def _surface_samples(patches, ok, rng, n):
    """``n`` area-weighted points (n, 3) on the patches ``ok`` (bool rows) and the
    patches' outward normals (n, 3) there."""
    rows = np.flatnonzero(ok)
    if len(rows) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    p, k = sample_surface(patches.triangles[rows], n, rng, areas=patches.areas[rows],
                          return_index=True)
    return p, patches.normals[rows[k]]


def patch_rows(patches, problem: SpatialProblem, tri_rows) -> np.ndarray:
    """Patch-model rows of the problem's triangle rows (-1 stays -1)."""
    tri_rows = np.asarray(tri_rows, dtype=np.int64)
    out = np.full(len(tri_rows), -1, dtype=np.int64)
    pos = {int(i): k for k, i in enumerate(patches.ids.tolist())}
    for j, t in enumerate(tri_rows.tolist()):
        if t >= 0:
            out[j] = pos.get(int(problem.ids[t]), -1)
    return out
