"""Contour generators meshed into surface patches.

Every view's outline gives its contour generator (:func:`~graspsense.perception.contours.
apparent.apparent_contour`): surface points with normals. Consecutive generators are
joined where the epipolar matches land: generator ``i``'s point ``a_k`` is paired with the
point of generator ``i + 1`` nearest, in the image of view ``i + 1``, to where ``a_k``'s
epipolar plane crosses that view's outline (within ``pair_px``). Two pairs of neighbouring
samples bound a quad, split into two triangles. A quad is kept when its corners are
neighbouring samples on both outlines (it jumps over no part left out), its edges are at
most ``max_edge`` long, and its triangles face the way their corners' normals do.

Each triangle's prism height is its corners' largest spread (how far the two depth
estimates disagree) plus a pixel's footprint at its depth: how far it may be off.

Frames: world W, metres; ``X_WC`` per view (OpenCV axes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.reprs import short_repr

__all__ = ["ContourStrips", "contour_generators", "contour_strips"]


@dataclass
class ContourStrips:
    """Triangles between consecutive contour generators.

    Attributes
    ----------
    triangles : ndarray, shape (n, 3, 3), float64
        World, m.
    normals : ndarray, shape (n, 3), float64
        Outward unit normals.
    uncertainty : ndarray, shape (n,), float64
        Prism heights (m).
    points : int
        Contour points the generators held.
    """

    __repr__ = short_repr

    triangles: np.ndarray
    normals: np.ndarray
    uncertainty: np.ndarray
    points: int

    def __len__(self) -> int:
        return len(self.triangles)


def contour_generators(K, poses, masks, step_px: int = 4, min_crossing_deg: float = 20.0,
                       smooth_px: float = 3.0):
    """Every view's contour generator, from its outline sampled every ``step_px`` points.

    Parameters
    ----------
    K : ndarray, shape (3, 3)
    poses : ndarray, shape (n, 4, 4)
        ``X_WC`` per view, in any order (each view's neighbours on the camera path are
        found, :func:`~graspsense.perception.contours.apparent.path_neighbours`).
    masks : sequence of ndarray (H, W) bool
        The silhouettes.
    step_px, min_crossing_deg, smooth_px
        The sampling of each outline; the rest as :func:`apparent_contour` and
        :func:`outline_from_mask` take them.

    Returns
    -------
    generators : list of ContourPoints or None
        One per view (None where the view or a neighbour has no outline, or the view has
        no neighbours on both sides).
    outlines : list of Outline or None
        Every view's whole outline.
    neighbours : list of (int, int) or None
        Every view's neighbours ``(before, after)``.
    """
    from graspsense.perception.contours.apparent import (
        Outline,
        apparent_contour,
        outline_from_mask,
        path_neighbours,
    )

    if step_px < 1:
        raise ValueError(f"step_px must be >= 1, got {step_px}")
    if len(masks) != len(poses):
        raise ValueError(f"masks must be one per pose ({len(poses)}), got {len(masks)}")
    outlines = []
    for m in masks:
        try:
            outlines.append(outline_from_mask(m, smooth_px=smooth_px))
        except ValueError:  # no region, or too small to outline: no generator here
            outlines.append(None)
    pairs = path_neighbours(poses)
    gens = []
    for v, o in enumerate(outlines):
        pr = pairs[v]
        if o is None or pr is None or outlines[pr[0]] is None or outlines[pr[1]] is None:
            gens.append(None)
            continue
        mine = list(outlines)
        mine[v] = Outline(o.points_px[::step_px], o.tangents_px[::step_px],
                          o.outward_px[::step_px])
        gens.append(apparent_contour(K, poses, mine, v, neighbours=pr,
                                     min_crossing_deg=min_crossing_deg))
    return gens, outlines, pairs


def _project(K, X_WC, rays_W) -> np.ndarray:
    """Pixels (m, 2) of world directions (m, 3) seen from ``X_WC`` (NaN rows stay NaN)."""
    uvw = np.asarray(rays_W) @ np.asarray(X_WC)[:3, :3] @ K.T
    with np.errstate(divide="ignore", invalid="ignore"):
        return uvw[:, :2] / uvw[:, 2:]


def _pairs(K, X_b, a, b, ok_a, ok_b, pair_px):
    """For each point of generator a, its partner in generator b, the view after a's
    (-1: none): the point of b nearest, in b's image, to a's match there."""
    from scipy.spatial import cKDTree

    land = np.nan_to_num(_project(K, X_b, a.after_ray_W), nan=1e9)
    keep_b = np.flatnonzero(ok_b)
    d, idx = cKDTree(b.px[keep_b]).query(land, k=1)
    return np.where(ok_a & (d <= pair_px), keep_b[np.minimum(idx, len(keep_b) - 1)], -1)


def _quads(a, b, partner):
    """Corner indices ``(k, k1, p1, p)`` of the quads between generators a and b: k, k1
    neighbouring samples of a's outline, their partners p, p1 neighbouring samples of b's."""
    k = np.arange(len(a.p_W))
    k1 = (k + 1) % len(k)
    p, p1 = partner[k], partner[k1]
    ok = (p >= 0) & (p1 >= 0)
    ok &= (a.index[k1] - a.index[k]) % a.samples == 1
    pb, pb1 = b.index[np.maximum(p, 0)], b.index[np.maximum(p1, 0)]
    ok &= (pb1 - pb) % b.samples == 1
    return k[ok], k1[ok], p1[ok], p[ok]


def contour_strips(K, poses, masks, step_px: int = 4, pair_px: float = 6.0,
                   max_edge: float = 8e-3, max_spread: float = 2e-3,
                   **generator_args) -> ContourStrips:
    """Every view's generator (:func:`contour_generators`) joined to the next view's on
    the camera path (module doc).

    Parameters
    ----------
    pair_px : float
        How far (pixels, in the next view) a point's epipolar match may lie from the
        generator point it is paired with.
    max_edge : float
        Longest triangle edge (m).
    max_spread : float
        Contour points whose two depths disagree by more are left out (m).
    """
    K = np.asarray(K, dtype=np.float64)
    X = np.asarray(poses, dtype=np.float64)
    gens, _, pairs = contour_generators(K, X, masks, step_px=step_px, **generator_args)
    T, C, U = [], [], []
    for i, a in enumerate(gens):
        if a is None:
            continue
        j = pairs[i][1]
        b = gens[j]
        if b is None:
            continue
        ok_a, ok_b = a.spread_m <= max_spread, b.spread_m <= max_spread
        if ok_a.sum() < 2 or ok_b.sum() < 2:
            continue
        partner = _pairs(K, X[j], a, b, ok_a, ok_b, pair_px)
        k, k1, p1, p = _quads(a, b, partner)
        quad = np.stack([a.p_W[k], a.p_W[k1], b.p_W[p1], b.p_W[p]], axis=1)  # (q, 4, 3)
        qn = np.stack([a.n_W[k], a.n_W[k1], b.n_W[p1], b.n_W[p]], axis=1)
        edge = np.linalg.norm(quad - np.roll(quad, 1, axis=1), axis=2).max(axis=1)
        keep = edge <= max_edge
        s = np.max([a.spread_m[k], a.spread_m[k1], b.spread_m[p], b.spread_m[p1]], axis=0)
        foot = np.maximum(a.depth_m[k], b.depth_m[p]) / K[0, 0]
        for corners in ((0, 1, 2), (0, 2, 3)):
            T.append(quad[keep][:, corners])
            C.append(qn[keep][:, corners].sum(axis=1))
            U.append((s + foot)[keep])
    if not T:
        return ContourStrips(np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0),
                             sum(0 if g is None else len(g.p_W) for g in gens))
    tris, want, unc = np.concatenate(T), np.concatenate(C), np.concatenate(U)
    g = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    area2 = np.linalg.norm(g, axis=1)
    g /= np.maximum(area2, 1e-300)[:, None]
    flip = np.einsum("ij,ij->i", g, want) < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    g[flip] *= -1
    # kept: not degenerate, and facing the way its corners' normals do (within 60 deg)
    ok = (area2 > 1e-12) & (np.einsum("ij,ij->i", g, want)
                            >= 0.5 * np.linalg.norm(want, axis=1))
    return ContourStrips(tris[ok], g[ok], unc[ok],
                         sum(0 if x is None else len(x.p_W) for x in gens))
