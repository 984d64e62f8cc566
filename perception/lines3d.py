"""3-D lines from matched segments and tracks (stage 3 of DESIGN.md section 8).

A segment in a view with projection ``P = K [R | t]`` (world to pixels) back-projects to
the plane ``pi = P^T l`` through the camera centre (``l`` the segment's image line). Two
views' planes meet in the 3-D line; the segment endpoints' viewing rays cut the other
view's plane at the 3-D endpoints. Over a track of many views the line is refined by
least squares: its direction is the null direction of the stacked unit plane normals,
its point the least-squares point on all planes (nearest the planes' centroid along the
direction), its extent the span of every view's back-projected endpoints. The spread of
the pairwise triangulations is kept as evidence (fixed features agree, sliding contours
do not).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["projection", "backproject_plane", "triangulate_pair", "Line3D", "fit_line",
           "chain_tracks", "grow_tracks"]


def projection(K: np.ndarray, X_WC: np.ndarray) -> np.ndarray:
    """``P = K [R | t]`` (3, 4) mapping world points to pixels (homogeneous)."""
    X_CW = np.linalg.inv(X_WC)
    return K @ X_CW[:3, :]


def backproject_plane(K, X_WC, line_px: np.ndarray) -> np.ndarray:
    """Planes (n, 4) ``(n, d)`` with unit ``n``: ``n . X + d = 0`` for image lines (n, 3)."""
    pi = np.atleast_2d(line_px) @ projection(K, X_WC)
    return pi / np.linalg.norm(pi[:, :3], axis=1, keepdims=True)


def _ray(K, X_WC, px):
    d = X_WC[:3, :3] @ (np.linalg.inv(K) @ np.r_[px, 1.0])
    return X_WC[:3, 3], d / np.linalg.norm(d)


def _ray_plane(o, d, plane):
    den = plane[:3] @ d
    if abs(den) < 1e-12:
        return None
    return o - (plane[:3] @ o + plane[3]) / den * d


def triangulate_pair(K, X1, X2, seg1_p, seg2_line):
    """3-D endpoints (2, 3) of a view-1 segment (2, 2) cut by view 2's line (3,); None if
    the planes are (nearly) parallel."""
    plane2 = backproject_plane(K, X2, seg2_line[None])[0]
    out = []
    for px in seg1_p:
        o, d = _ray(K, X1, px)
        p = _ray_plane(o, d, plane2)
        if p is None:
            return None
        out.append(p)
    return np.array(out)


@dataclass
class Line3D:
    """A 3-D line segment with its evidence.

    Attributes
    ----------
    endpoints : ndarray, shape (2, 3)
        World points (m).
    direction : ndarray, shape (3,)
    views : list of (int, int)
        (frame index, segment index) of every observation.
    plane_residual : float
        RMS distance (m) of the endpoints from the observing planes.
    spread : float
        Largest distance (m) of a pairwise triangulation of the line's midpoint from their
        median, over pairs of views whose planes meet at 20 degrees or more.
    label : str
        Set by classification (``unknown`` until then).
    """

    endpoints: np.ndarray
    direction: np.ndarray
    views: list = field(default_factory=list)
    plane_residual: float = 0.0
    spread: float = 0.0
    label: str = "unknown"

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.endpoints[1] - self.endpoints[0]))


def fit_line(K, poses, segs_p: list, lines: list, views: list,
             min_pair_angle_deg: float = 20.0) -> Line3D | None:
    """Least-squares 3-D line over several views.

    Parameters
    ----------
    poses : list of ndarray (4, 4)
        ``X_WC`` of each observation.
    segs_p : list of ndarray (2, 2)
        Segment endpoints (pixels) in each view.
    lines : list of ndarray (3,)
        Their image lines.
    """
    planes = np.vstack([backproject_plane(K, X, ln[None]) for X, ln in zip(poses, lines,
                                                                         strict=True)])
    N = planes[:, :3]
    _, sv, vt = np.linalg.svd(N)
    if len(sv) < 2 or sv[1] < 1e-3 * sv[0]:
        return None  # all planes (nearly) the same: no baseline
    direction = vt[-1]
    # point: least squares on n . x = -d, minimal along the direction
    x0, *_ = np.linalg.lstsq(np.vstack([N, direction]), np.r_[-planes[:, 3], 0.0], rcond=None)
    ts = []
    for X, sp in zip(poses, segs_p, strict=True):
        for px in sp:
            o, d = _ray(K, X, px)
            # the point of the 3-D line nearest this endpoint's viewing ray
            w0 = x0 - o
            a, b, c = direction @ direction, direction @ d, d @ d
            dd, e = direction @ w0, d @ w0
            den = a * c - b * b
            if abs(den) > 1e-12:
                ts.append((b * e - c * dd) / den)
    if not ts:
        return None
    ts = np.array(ts)
    ends = np.array([x0 + ts.min() * direction, x0 + ts.max() * direction])
    res = np.abs(ends @ N.T + planes[:, 3][None])
    mids = []
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            if abs(N[i] @ N[j]) > np.cos(np.radians(min_pair_angle_deg)):
                continue  # too little baseline between these two planes to triangulate
            tri = triangulate_pair(K, poses[i], poses[j], segs_p[i], lines[j])
            if tri is not None:
                mids.append(tri.mean(axis=0))
    spread = 0.0
    if len(mids) > 1:
        m = np.array(mids)
        spread = float(np.max(np.linalg.norm(m - np.median(m, axis=0), axis=1)))
    return Line3D(ends, direction, list(views), float(np.sqrt(np.mean(res**2))), spread)


def chain_tracks(pair_matches: dict, min_views: int = 2) -> list:
    """Chain matches of successive frames into tracks.

    Parameters
    ----------
    pair_matches : dict
        ``(i, j) -> (m, 2)`` index pairs between frames i and j (j > i).

    Returns
    -------
    list of list of (frame, segment)
        Each track in frame order, at least ``min_views`` long; a segment is in one track.
    """
    nxt = {}
    has_prev = set()
    for (i, j), m in sorted(pair_matches.items()):
        for a, b in np.asarray(m, dtype=int).reshape(-1, 2):
            key, val = (i, int(a)), (j, int(b))
            if key not in nxt and val not in has_prev:
                nxt[key] = val
                has_prev.add(val)
    tracks = []
    for start in sorted(k for k in nxt if k not in has_prev):
        t = [start]
        while t[-1] in nxt:
            t.append(nxt[t[-1]])
        if len(t) >= min_views:
            tracks.append(t)
    return tracks


def grow_tracks(K, poses, segments, pair_matches: dict, max_residual: float = 1e-3,
                min_views: int = 3) -> list:
    """Chain matches into tracks that stay geometrically consistent, and fit each.

    A track grows along successive-frame matches while the new view's back-projected
    plane passes within ``max_residual`` (m) of the line fitted to the views so far;
    otherwise it ends there and the new observation starts a track of its own (a match
    that jumped to a neighbouring edge, or a contour that slides).

    Parameters
    ----------
    poses : list of ndarray (4, 4)
        ``X_WC`` per frame.
    segments : list of Segments
    pair_matches : dict
        ``(i, i + 1) -> (m, 2)``.

    Returns
    -------
    list of Line3D
    """
    lines_px = [s.homogeneous_lines() for s in segments]

    def obs(f, s):
        return (poses[f], np.stack([segments[f].p0[s], segments[f].p1[s]]), lines_px[f][s])

    def fit(track):
        X, sp, ln = zip(*(obs(f, s) for f, s in track), strict=True)
        return fit_line(K, list(X), list(sp), list(ln), track)

    out = []
    for track in chain_tracks(pair_matches, min_views=2):
        cur = track[:2]
        for nxt in track[2:]:
            line = fit(cur)
            ok = False
            if line is not None:
                plane = backproject_plane(K, poses[nxt[0]], lines_px[nxt[0]][nxt[1]][None])[0]
                ok = float(np.max(np.abs(line.endpoints @ plane[:3] + plane[3]))) <= max_residual
            if ok:
                cur.append(nxt)
            else:
                if len(cur) >= min_views and line is not None:
                    out.append(line)
                cur = [cur[-1], nxt] if line is None else [nxt]
        if len(cur) >= min_views:
            line = fit(cur)
            if line is not None:
                out.append(line)
    return out
