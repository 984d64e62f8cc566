"""Matching line segments between views with the epipolar constraint (stage 2).

With known poses the fundamental matrix of views 1 and 2 is
``F = K^-T [t]_x R K^-1`` for ``X_C2C1 = X_WC2^-1 X_WC1 = (R, t)``, so that
``x2^T F x1 = 0``. A segment ``a -> b`` of view 1 constrains its match in view 2 to the
band between the epipolar lines ``F a`` and ``F b``: cutting the candidate's supporting
line with them predicts where ``a`` and ``b`` land. The *epipolar overlap* is the
length the predicted and the detected segment share over the length they span together
(1 for a perfect match). Candidates must also agree in appearance (the grey levels on
either side, with the side order kept: segments are oriented bright-left) and in where
the ends fall (predicted ``a`` near the candidate's ``p0``). Matches are assigned one to
one (Hungarian), and pairs above a cost threshold are rejected as outliers. Segments
nearly parallel to the epipolar lines carry no depth and are skipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.perception.lines.segments import Segments

__all__ = ["fundamental", "MatchParams", "epipolar_overlap", "match_segments"]


def _skew(t):
    return np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0.0]])


def fundamental(K: np.ndarray, X_WC1: np.ndarray, X_WC2: np.ndarray) -> np.ndarray:
    """Fundamental matrix (3, 3) with ``x2^T F x1 = 0`` (pixels, homogeneous)."""
    X21 = np.linalg.inv(X_WC2) @ X_WC1
    R, t = X21[:3, :3], X21[:3, 3]
    Ki = np.linalg.inv(K)
    F = Ki.T @ _skew(t) @ R @ Ki
    return F / max(np.linalg.norm(F), 1e-300)


@dataclass(frozen=True)
class MatchParams:
    min_overlap: float = 0.5
    max_appearance: float = 40.0  # grey levels, summed over both sides
    min_epipolar_angle_deg: float = 8.0
    max_cost: float = 1.0
    appearance_weight: float = 1.0 / 80.0


def _intersect(l1, l2):
    """Intersections of lines l1 (..., 3) and l2 (..., 3) as inhomogeneous points."""
    p = np.cross(l1, l2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return p[..., :2] / p[..., 2:3]


def epipolar_overlap(F: np.ndarray, s1: Segments, s2: Segments):
    """Overlap score (n1, n2), predicted endpoints (n1, n2, 2, 2) and the angle (n1, n2)
    between each candidate and the epipolar line through it (rad)."""
    a = np.c_[s1.p0, np.ones(len(s1))]
    b = np.c_[s1.p1, np.ones(len(s1))]
    la, lb = a @ F.T, b @ F.T  # epipolar lines in view 2, (n1, 3)
    L2 = s2.homogeneous_lines()  # (n2, 3)
    pa = _intersect(la[:, None, :], L2[None, :, :])  # (n1, n2, 2)
    pb = _intersect(lb[:, None, :], L2[None, :, :])
    d2 = s2.direction  # (n2, 2)
    o2 = s2.p0
    ta = np.einsum("ijk,jk->ij", pa - o2[None], d2)
    tb = np.einsum("ijk,jk->ij", pb - o2[None], d2)
    tc, td = np.zeros(len(s2)), s2.length
    lo = np.maximum(np.minimum(ta, tb), tc[None])
    hi = np.minimum(np.maximum(ta, tb), td[None])
    inter = np.maximum(hi - lo, 0.0)
    union = np.maximum(np.maximum(ta, tb), td[None]) - np.minimum(np.minimum(ta, tb), tc[None])
    score = np.where(np.isfinite(inter) & (union > 0), inter / np.maximum(union, 1e-12), 0.0)
    # angle between the candidate and the epipolar lines of the segment
    e_dir = np.stack([la[:, 1], -la[:, 0]], -1)  # direction of each epipolar line
    e_dir = e_dir / np.maximum(np.linalg.norm(e_dir, axis=1, keepdims=True), 1e-12)
    cosang = np.abs(e_dir @ d2.T)
    angle = np.arccos(np.clip(cosang, 0, 1))
    return score, np.stack([pa, pb], axis=2), angle


def match_segments(F: np.ndarray, s1: Segments, s2: Segments,
                   params: MatchParams | None = None) -> np.ndarray:
    """One-to-one matches (m, 2) of segment indices (view 1, view 2)."""
    from scipy.optimize import linear_sum_assignment

    prm = params or MatchParams()
    if len(s1) == 0 or len(s2) == 0:
        return np.zeros((0, 2), dtype=int)
    score, pred, angle = epipolar_overlap(F, s1, s2)
    app = np.abs(s1.left[:, None] - s2.left[None]) + np.abs(s1.right[:, None] - s2.right[None])
    # ends in the same order: predicted a nearer the candidate's p0 than its p1
    pa = pred[:, :, 0]
    same = (np.linalg.norm(pa - s2.p0[None], axis=2) <= np.linalg.norm(pa - s2.p1[None],
                                                                         axis=2))
    ok = ((score >= prm.min_overlap) & (app <= prm.max_appearance) & same
          & (angle >= np.radians(prm.min_epipolar_angle_deg)))
    cost = (1.0 - score) + prm.appearance_weight * app
    big = 1e6
    c = np.where(ok, cost, big)
    rows, cols = linear_sum_assignment(c)
    keep = (c[rows, cols] < big) & (c[rows, cols] <= prm.max_cost)
    return np.c_[rows[keep], cols[keep]].astype(int)
