"""Surface points, normals and curvature from the apparent contours of successive views.

An object's silhouette outline is its *apparent contour*: each outline point back-projects
to a ray from the camera centre ``c`` that grazes the surface at a point of the *contour
generator*, ``r = c + lambda p`` (unit ray ``p``, depth ``lambda``). The plane through the
ray and the outline's tangent is the surface's tangent plane there, so the outline gives
the surface normal ``n`` outright (pointing away from the object). The depth it does not
give: it comes from how the outline moves as the camera moves.

*Epipolar parameterisation.* A point of view ``i`` is followed to the neighbouring views
along its epipolar plane (the plane through both camera centres and the ray): in view
``j`` it is the outline point whose ray lies in that plane (two such points on a closed
outline; the one whose tangent plane faces the same way). Along this correspondence the
surface point moves along the ray, and differentiating ``n . (r - c) = 0`` gives the
depth ``lambda = -(c_t . n) / (p_t . n)`` (``c_t``, ``p_t``: the camera centre's and the
ray's derivatives along the path, here central differences over the views before and
after, :func:`path_neighbours`).

*Curvature from three views.* In the epipolar plane of view ``i`` the three tangent planes
cut three lines; the circle tangent to all three (its centre inside every plane) is the
osculating circle of the surface's section there. Its radius ``R`` is the section's radius
of curvature, and by Meusnier the normal radius of curvature along the ray is
``R / cos(phi)``, ``phi`` the angle between the surface normal and the epipolar plane.
The circle's tangent point is the depth the surface point takes (the discrete form of the
formula above, from three tangent planes in the epipolar plane: on synthetic silhouettes
of a sphere and an ellipsoid it is the nearer of the two, a median 0.16-0.28 mm against
0.2-1 mm at 24 views); the two depths agree on a smooth surface and their difference is
kept as the estimate's spread. A fixed feature (a crease) comes out with a radius near 0
and its point on the crease.

*Where it fails.* Where the epipolar plane is nearly tangent to the outline (the frontier
points, at the top and bottom of an outline under an orbit about a vertical axis) the
match along it is ill-conditioned; those points are left out (``min_crossing_deg``).

Frames: ``X_WC`` per view is camera C in the world W (OpenCV axes: x right, y down, z
forward); pixels ``(u, v)`` are ``K p_C`` with pixel centres at whole numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.checks import check_array
from graspsense.modeling.base.geometry import polygon_signed_area
from graspsense.modeling.base.reprs import short_repr

__all__ = ["Outline", "ContourPoints", "outline_from_mask", "outline_rays",
           "tangent_planes", "match_along_epipolar", "path_neighbours", "apparent_contour"]


@dataclass
class Outline:
    """A closed silhouette outline, sub-pixel.

    Attributes
    ----------
    points_px : ndarray, shape (k, 2), float64
        Outline points ``(u, v)`` (pixels), in order round the outline.
    tangents_px : ndarray, shape (k, 2), float64
        Unit tangents (pixels), in that order's direction.
    outward_px : ndarray, shape (k, 2), float64
        Unit normals in the image pointing out of the silhouette.
    """

    __repr__ = short_repr

    points_px: np.ndarray
    tangents_px: np.ndarray
    outward_px: np.ndarray


@dataclass
class ContourPoints:
    """Points of one view's contour generator.

    Attributes
    ----------
    p_W : ndarray, shape (m, 3), float64
        Surface points (world, m): ``c + depth_m * ray_W``.
    n_W : ndarray, shape (m, 3), float64
        Outward unit surface normals (world).
    ray_W : ndarray, shape (m, 3), float64
        Unit viewing rays (world).
    after_ray_W : ndarray, shape (m, 3), float64
        Each point's match in the view after (world rays): where its epipolar plane
        crosses that view's outline (the strips join the generators there).
    depth_m : ndarray, shape (m,), float64
        Depth along the ray (m): the three-view circle's tangent point.
    motion_depth_m : ndarray, shape (m,), float64
        Depth along the ray from the contour's motion, ``lambda = -(c_t . n) / (p_t . n)``
        (m).
    radius_m : ndarray, shape (m,), float64
        Normal radius of curvature of the surface along the ray (m; negative where the
        section is concave).
    spread_m : ndarray, shape (m,), float64
        ``|depth_m - motion_depth_m|`` (m): how far the two estimates disagree.
    px : ndarray, shape (m, 2), float64
        The outline points (pixels) they come from.
    index : ndarray, shape (m,), int
        Their indices on the view's outline (in its order).
    samples : int
        How many points that outline has.
    view : int
        The view.
    """

    __repr__ = short_repr

    p_W: np.ndarray
    n_W: np.ndarray
    ray_W: np.ndarray
    after_ray_W: np.ndarray
    depth_m: np.ndarray
    motion_depth_m: np.ndarray
    radius_m: np.ndarray
    spread_m: np.ndarray
    px: np.ndarray
    index: np.ndarray
    samples: int
    view: int


def _smooth_closed(x: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing (sigma in samples) of a closed sequence (k, d), wrapping."""
    if sigma <= 0:
        return x.copy()
    k = len(x)
    half = int(min(np.ceil(3 * sigma), (k - 1) // 2))
    t = np.arange(-half, half + 1)
    w = np.exp(-0.5 * (t / sigma) ** 2)
    w /= w.sum()
    idx = (np.arange(k)[:, None] + t[None, :]) % k
    return np.einsum("kt,ktd->kd", np.broadcast_to(w, idx.shape), x[idx])


def outline_from_mask(mask, smooth_px: float = 3.0) -> Outline:
    """The largest region's outline of a silhouette mask, sub-pixel.

    The boundary pixels' centres are traced (every pixel, no run compressed), smoothed
    along the outline (Gaussian, ``smooth_px`` samples) and moved out by half a pixel: a
    pixel is in the mask when its centre is, so the silhouette's edge lies on average
    half a pixel beyond the last centre inside.

    Parameters
    ----------
    mask : ndarray, shape (H, W), bool
    smooth_px : float
        The smoothing's sigma, in outline samples (about pixels); 0 for none.

    Raises
    ------
    ValueError
        A mask that is not 2-D, or whose largest region has fewer than 8 outline points.
    """
    import cv2

    m = np.asarray(mask)
    if m.ndim != 2:
        raise ValueError(f"mask must be 2-D (H, W), got shape {m.shape}")
    contours, _ = cv2.findContours(m.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise ValueError("mask has no region to outline")
    c = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    if len(c) < 8:
        raise ValueError(f"the mask's largest region has {len(c)} outline points, "
                         "at least 8 needed")
    x = _smooth_closed(c, smooth_px)
    d = np.roll(x, -1, axis=0) - np.roll(x, 1, axis=0)
    t = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    # interior on the left of the tangent when the outline runs counterclockwise
    out = np.c_[t[:, 1], -t[:, 0]] if polygon_signed_area(x) > 0 else np.c_[-t[:, 1], t[:, 0]]
    return Outline(x + 0.5 * out, t, out)


def outline_rays(K, X_WC, px) -> np.ndarray:
    """Unit world rays (k, 3) through pixels ``px`` (k, 2) of the camera ``X_WC``."""
    px = np.asarray(px, dtype=np.float64).reshape(-1, 2)
    d = np.c_[px, np.ones(len(px))] @ np.linalg.inv(K).T @ np.asarray(X_WC)[:3, :3].T
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def tangent_planes(K, X_WC, px, tangents_px, outward_px) -> tuple[np.ndarray, np.ndarray]:
    """Rays and outward unit normals (world) of the tangent planes an outline back-projects.

    The plane through the camera centre, the ray through ``px`` and the outline's image
    tangent there; its normal points the way the outline's outward normal does.

    Parameters
    ----------
    px, tangents_px, outward_px : ndarray, shape (k, 2)
        Outline points, unit tangents and outward normals (pixels).

    Returns
    -------
    rays, normals : ndarray, shape (k, 3)
    """
    Kinv = np.linalg.inv(K)
    R = np.asarray(X_WC, dtype=np.float64)[:3, :3]
    p = outline_rays(K, X_WC, px)
    zeros = np.zeros((len(p), 1))
    t_W = np.c_[np.asarray(tangents_px, float), zeros] @ Kinv.T @ R.T
    o_W = np.c_[np.asarray(outward_px, float), zeros] @ Kinv.T @ R.T
    n = np.cross(p, t_W)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    n *= np.where(np.einsum("ij,ij->i", n, o_W) < 0, -1.0, 1.0)[:, None]
    return p, n


def match_along_epipolar(K, X_a, rays_a, normals_a, X_b, outline_b: Outline):
    """Follow view a's outline points into view b along their epipolar planes.

    Parameters
    ----------
    X_a, X_b : ndarray, shape (4, 4)
        The two cameras ``X_WC``.
    rays_a, normals_a : ndarray, shape (m, 3)
        View a's rays and tangent-plane normals (:func:`tangent_planes`).
    outline_b : Outline

    Returns
    -------
    rays_b, normals_b : ndarray, shape (m, 3)
        The matched points' rays and tangent-plane normals in view b (interpolated
        between the two outline points the epipolar plane passes between; NaN where it
        crosses no facing part of the outline).
    crossing : ndarray, shape (m,)
        ``|e . n_b|``, e the epipolar plane's unit normal: near 1 where the plane is
        nearly tangent to the outline and the match ill-conditioned.
    """
    base = np.asarray(X_b)[:3, 3] - np.asarray(X_a)[:3, 3]
    e = np.cross(rays_a, base)
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12)
    q, nb = tangent_planes(K, X_b, outline_b.points_px, outline_b.tangents_px,
                           outline_b.outward_px)
    # each outline point's side of each epipolar plane (k, m), from rays not normalised:
    # linear in the pixel, so that the crossing interpolated between two outline points
    # lies on the epipolar line exactly
    d = np.c_[outline_b.points_px, np.ones(len(q))] @ np.linalg.inv(K).T \
        @ np.asarray(X_b)[:3, :3].T
    S = d @ e.T
    S1 = np.roll(S, -1, axis=0)
    cross = (S * S1 <= 0) & (S != S1)
    a = np.where(cross, S / np.where(cross, S - S1, 1.0), 0.0)
    D = nb @ normals_a.T
    score = np.where(cross, (1 - a) * D + a * np.roll(D, -1, axis=0), -np.inf)
    k = np.argmax(score, axis=0)  # (m,)
    cols = np.arange(len(k))
    ok = np.isfinite(score[k, cols]) & (score[k, cols] > 0)
    f = a[k, cols][:, None]
    k1 = (k + 1) % len(q)
    ob = outline_b
    px = (1 - f) * ob.points_px[k] + f * ob.points_px[k1]
    t = (1 - f) * ob.tangents_px[k] + f * ob.tangents_px[k1]
    o = (1 - f) * ob.outward_px[k] + f * ob.outward_px[k1]
    rb, nb_m = tangent_planes(K, X_b, px, t, o)
    rb[~ok] = np.nan
    nb_m[~ok] = np.nan
    crossing = np.abs(np.einsum("ij,ij->i", e, nb_m))
    return rb, nb_m, crossing


def _check_poses(poses) -> np.ndarray:
    X = np.asarray(poses, dtype=np.float64)
    if X.ndim != 3 or X.shape[1:] != (4, 4):
        raise ValueError(f"poses must be X_WC matrices of shape (n, 4, 4), got {X.shape}")
    return X


def path_neighbours(poses, max_deg: float = tol.PAIR_MAX_DEG,
                    min_opposite: float = 0.8) -> list:
    """Each view's neighbours on the camera path, whatever the order of the views.

    A view's first neighbour is the view whose camera centre is nearest; its second the
    nearest of those on the other side (their offsets from the view's centre point
    against each other, cosine below ``-min_opposite``), so that the two straddle the view
    as central differences want. Views from several circles, or in any order, are paired
    along their own circle. A neighbour must look within ``max_deg`` of the view's own
    direction (its optical axis): the estimates' error grows as the square of the spacing
    (0.1-0.3 mm at 15 degrees on the synthetic ellipsoid), and 8 views 45 degrees apart
    are too far for them.

    Parameters
    ----------
    poses : ndarray, shape (n, 4, 4)
        ``X_WC`` per view.
    max_deg : float
        The largest angle between a view's optical axis and a neighbour's (degrees).

    Returns
    -------
    list of (int, int) or None
        Per view ``(before, after)``, ``after`` the one counterclockwise about the path's
        axis (the centres' least spread direction, its sign as the SVD gives it: the same
        sense for every view), or None when it has no such pair.
    """
    X = _check_poses(poses)
    c = X[:, :3, 3]
    z = X[:, :3, 2]
    n = len(c)
    d = np.linalg.norm(c[:, None] - c[None], axis=2)
    d[z @ z.T < np.cos(np.radians(max_deg))] = np.inf
    np.fill_diagonal(d, np.inf)
    mid = c.mean(axis=0)
    # the path's axis: the least spread direction of the centres (a circle's normal; the
    # common axis of circles stacked at several elevations)
    axis = np.linalg.svd(c - mid)[2][-1] if n >= 3 else np.array([0.0, 0.0, 1.0])
    pairs = []
    for v in range(n):
        j1 = int(np.argmin(d[v]))
        if not np.isfinite(d[v, j1]):
            pairs.append(None)
            continue
        off = c - c[v]
        cos = off @ off[j1] / np.maximum(np.linalg.norm(off, axis=1) * d[v, j1], 1e-12)
        other = np.flatnonzero((cos < -min_opposite) & np.isfinite(d[v]))
        if not len(other):
            pairs.append(None)
            continue
        j2 = int(other[np.argmin(d[v, other])])
        # oriented the same way round the axis for every view
        if np.cross(c[v] - mid, c[j1] - c[v]) @ axis >= 0:
            pairs.append((j2, j1))
        else:
            pairs.append((j1, j2))
    return pairs


def apparent_contour(K, poses, outlines, view: int, spacing: int = 1,
                     min_crossing_deg: float = 20.0, neighbours=None) -> ContourPoints:
    """One view's contour generator from its outline and its neighbours'.

    Parameters
    ----------
    K : ndarray, shape (3, 3)
        Intrinsics (pixels).
    poses : ndarray, shape (n, 4, 4)
        ``X_WC`` per view, in the order of the camera path.
    outlines : sequence of Outline
        One per view.
    view : int
        The view (it needs a neighbour ``spacing`` views on either side: on a closed
        orbit the indices wrap).
    spacing : int
        How many views away the neighbours are.
    min_crossing_deg : float
        Points whose epipolar plane meets a neighbour's outline within this angle of its
        tangent plane are left out (ill-conditioned matches).
    neighbours : (int, int), optional
        The views before and after ``view`` on the camera path (:func:`path_neighbours`),
        instead of ``view -+ spacing``.

    Returns
    -------
    ContourPoints
        Only the points with both matches and a finite depth.

    Raises
    ------
    ValueError
        Poses not (n, 4, 4), fewer than 3 views, a view out of range, outlines not one
        per view, or a spacing below 1.
    """
    X = _check_poses(poses)
    K = check_array(K, "K (3x3 intrinsics)", (3, 3))
    n = len(X)
    if n < 3:
        raise ValueError(f"apparent contours need at least 3 views, got {n}")
    if len(outlines) != n:
        raise ValueError(f"outlines must be one per view ({n}), got {len(outlines)}")
    if not 0 <= view < n:
        raise ValueError(f"view must be in 0..{n - 1}, got {view}")
    if spacing < 1 or 2 * spacing >= n:
        raise ValueError(f"spacing must be 1..{(n - 1) // 2} for {n} views, got {spacing}")
    lo, hi = (view - spacing) % n, (view + spacing) % n
    if neighbours is not None:
        lo, hi = (int(x) for x in neighbours)
        if not (0 <= lo < n and 0 <= hi < n) or view in (lo, hi) or lo == hi:
            raise ValueError(f"neighbours must be two other views in 0..{n - 1}, got "
                             f"{neighbours}")
    o = outlines[view]
    p0, n0 = tangent_planes(K, X[view], o.points_px, o.tangents_px, o.outward_px)
    pm, nm, xm = match_along_epipolar(K, X[view], p0, n0, X[lo], outlines[lo])
    pp, npl, xp = match_along_epipolar(K, X[view], p0, n0, X[hi], outlines[hi])
    c0, cm, cp = X[view][:3, 3], X[lo][:3, 3], X[hi][:3, 3]
    limit = np.cos(np.radians(min_crossing_deg))
    with np.errstate(invalid="ignore"):
        good = np.isfinite(pm).all(1) & np.isfinite(pp).all(1) & (xm < limit) & (xp < limit)
    # depth from the contour's motion: lambda = -(c_t . n) / (p_t . n)
    c_t = 0.5 * (cp - cm)
    p_t = 0.5 * (pp - pm)
    den = np.einsum("ij,ij->i", p_t, n0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = -(n0 @ c_t) / den
    lam_c, rad = _three_view_circle(p0, n0, c0, (nm, n0, npl), (cm, c0, cp), c_t)
    good &= np.isfinite(lam) & np.isfinite(lam_c) & (lam_c > 0)
    lam, lam_c, rad = lam[good], lam_c[good], rad[good]
    p0, n0 = p0[good], n0[good]
    return ContourPoints(c0 + lam_c[:, None] * p0, n0, p0, pp[good], lam_c, lam, rad,
                         np.abs(lam - lam_c), o.points_px[good], np.flatnonzero(good),
                         len(o.points_px), int(view))


def _three_view_circle(p0, n0, c0, normals, centres, c_t):
    """The circle tangent to three tangent planes' lines in view 0's epipolar plane.

    Parameters
    ----------
    p0, n0 : ndarray, shape (m, 3)
        View 0's rays and normals.
    normals : three ndarrays (m, 3)
        The tangent-plane normals of views -1, 0, +1.
    centres : three ndarrays (3,)
        Their camera centres.
    c_t : ndarray, shape (3,)
        The direction of the camera's motion (the epipolar planes contain it).

    Returns
    -------
    depth : ndarray, shape (m,)
        The tangent point's distance along ``p0`` (NaN where the lines do not fix a
        circle).
    radius : ndarray, shape (m,)
        ``R / cos(phi)``: the section's radius over the cosine of the angle between the
        surface normal and the plane (the normal radius of curvature along the ray).
    """
    e = np.cross(p0, c_t)
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12)
    w = np.cross(e, p0)
    m = len(p0)
    A = np.empty((m, 3, 3))
    b = np.empty((m, 3))
    s0 = None
    for j, (nj, cj) in enumerate(zip(normals, centres, strict=True)):
        ne = np.einsum("ij,ij->i", nj, e)
        mj = nj - ne[:, None] * e
        s = np.linalg.norm(mj, axis=1)
        mh = mj / np.maximum(s, 1e-12)[:, None]
        # the line: points y of the plane with mh . y = d; the centre y = c0 + a p0 + b w
        d = (nj @ cj - ne * (e @ c0)) / np.maximum(s, 1e-12)
        A[:, j] = np.c_[np.einsum("ij,ij->i", mh, p0), np.einsum("ij,ij->i", mh, w),
                        np.ones(m)]
        b[:, j] = d - mh @ c0
        if j == 1:
            s0 = s
    ok = np.isfinite(A).all(axis=(1, 2)) & np.isfinite(b).all(axis=1)
    ok &= np.abs(np.linalg.det(np.where(ok[:, None, None], A, np.eye(3)))) > 1e-12
    sol = np.full((m, 3), np.nan)
    if ok.any():
        sol[ok] = np.linalg.solve(A[ok], b[ok][..., None])[..., 0]
    return sol[:, 0], sol[:, 2] / np.maximum(s0, 1e-12)
