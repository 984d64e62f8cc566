"""3-D lines from matched segments and tracks (stage 3 of docs/design.md section 8).

A segment in a view with projection ``P = K [R | t]`` (world to pixels) back-projects to
the plane ``pi = P^T l`` through the camera centre (``l`` the segment's image line). Two
views' planes meet in the 3-D line; the segment endpoints' viewing rays cut the other
view's plane at the 3-D endpoints. Over a track of many views the line is refined by
least squares: its direction is the null direction of the stacked unit plane normals,
its point the least-squares point on all planes (nearest the planes' centroid along the
direction), its extent the span of every view's back-projected endpoints. The spread of
the pairwise triangulations is kept as evidence (fixed features agree, sliding contours
do not).

A sliding contour (the occluding contour of a curved surface) has no common 3-D line: its
back-projected planes are tangent planes of the surface. :func:`fit_envelope` fits the
Giblin-Weiss envelope of a track's planes for a locally cylindrical patch: the planes share
the direction ``a`` of the surface's generators (the null direction of their normals), and
in the plane across ``a`` each is a tangent line ``m_i . x + d_i = 0`` of one circle, so
``m_i . c + d_i = -r`` for its centre ``c`` and signed radius ``r`` (normals oriented
consistently along the track): a linear least-squares problem in ``(c, r)``. The contour
generator seen in view ``i`` is the foot ``c + r m_i`` of the perpendicular from ``c``,
swept along ``a``; ``|r|`` is the radius of curvature across the generators (a crease, all
planes through one line, has ``r = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.geometry import tangent_basis

__all__ = ["projection", "backproject_plane", "triangulate_pair", "Line3D", "fit_line",
           "fit_envelope", "chain_tracks", "grow_tracks", "tangent_basis"]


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
        Largest distance (m), across the line, of a pairwise triangulation of a view's
        segment midpoint from their median, over pairs of views whose planes meet at 20
        degrees or more.
    label : str
        Set by classification (``unknown`` until then): ``crease``, ``marking`` (fixed
        features) or ``extremal``.
    radius, radius_sigma : float
        Envelope radius of curvature across the line and its standard error (m); zero for
        lines fitted as fixed.
    generators : ndarray, shape (k, 2, 3) or None
        For an envelope fit: the contour generator (a surface segment, m) seen in each of
        the k views.
    centre : ndarray, shape (3,) or None
        For an envelope fit: a point of the axis of the osculating cylinder (m), on the
        object's side of the generators.
    evidence : dict
        What the label rests on (filled by classification).
    """

    endpoints: np.ndarray
    direction: np.ndarray
    views: list = field(default_factory=list)
    plane_residual: float = 0.0
    spread: float = 0.0
    label: str = "unknown"
    radius: float = 0.0
    radius_sigma: float = 0.0
    generators: np.ndarray | None = None
    centre: np.ndarray | None = None
    evidence: dict = field(default_factory=dict)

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
        # across the line only: each view sees its own stretch of it, so the midpoints
        # slide along it even for a perfect fixed feature
        w = np.array(mids) - x0
        w -= np.outer(w @ direction, direction)
        spread = float(np.max(np.linalg.norm(w - np.median(w, axis=0), axis=1)))
    return Line3D(ends, direction, list(views), float(np.sqrt(np.mean(res**2))), spread)


def fit_envelope(K, poses, segs_p: list, lines: list, views: list,
                 max_direction_sine: float = 0.02) -> Line3D | None:
    """Envelope of a sliding contour's tangent planes (see the module doc).

    Parameters
    ----------
    poses : list of ndarray (4, 4)
        ``X_WC`` of each of the k >= 4 observations.
    segs_p : list of ndarray (2, 2)
        Segment endpoints (pixels) in each view.
    lines : list of ndarray (3,)
        Their image lines.
    max_direction_sine : float
        The planes must share a direction: the smallest singular value of their stacked
        unit normals, per view, at most this.

    Returns
    -------
    Line3D or None
        ``endpoints`` the generator of the middle view, ``radius`` ``|r|`` (m),
        ``radius_sigma`` its least-squares standard error, ``plane_residual`` the RMS
        tangency residual (m), ``generators`` (k, 2, 3); None when the planes share no
        direction or the fit is singular (fewer than 4 views, too little turn).
    """
    k = len(poses)
    if k < 4:
        return None
    planes = np.vstack([backproject_plane(K, X, ln[None]) for X, ln in zip(poses, lines,
                                                                         strict=True)])
    for i in range(1, k):  # orient consistently along the track
        if planes[i, :3] @ planes[i - 1, :3] < 0:
            planes[i] = -planes[i]
    N = planes[:, :3]
    _, sv, vt = np.linalg.svd(N)
    if sv[-1] > max_direction_sine * np.sqrt(k):
        return None
    a = vt[-1]
    e1, e2 = tangent_basis(a)
    m = np.c_[N @ e1, N @ e2]
    nm = np.linalg.norm(m, axis=1)
    m /= nm[:, None]
    d = planes[:, 3] / nm
    A = np.c_[m, np.ones(k)]
    AtA = A.T @ A
    if np.linalg.cond(AtA) > 1e10:
        return None
    x = np.linalg.solve(AtA, -A.T @ d)
    res = A @ x + d
    rss = float(res @ res)
    sigma = float(np.sqrt(max(rss / (k - 3), 0.0) * np.linalg.inv(AtA)[2, 2]))
    c3 = x[0] * e1 + x[1] * e2
    r = float(x[2])
    feet = c3[None] + r * (m[:, :1] * e1 + m[:, 1:] * e2)  # (k, 3), generator points
    gens = []
    for X, sp, g in zip(poses, segs_p, feet, strict=True):
        ts = []
        for px in sp:
            o, dr = _ray(K, X, px)
            w0 = g - o
            b, dd, e = a @ dr, a @ w0, dr @ w0
            den = 1.0 - b * b
            if abs(den) > 1e-12:
                ts.append((b * e - dd) / den)
        if len(ts) < 2:
            return None
        gens.append([g + min(ts) * a, g + max(ts) * a])
    gens = np.array(gens)
    t_all = np.einsum("kpd,d->kp", gens, a)
    mid = gens[k // 2]
    t0 = float(mid[0] @ a)
    ends = np.array([mid[0] + (t_all.min() - t0) * a, mid[0] + (t_all.max() - t0) * a])
    return Line3D(ends, a, list(views), float(np.sqrt(rss / k)), 0.0, radius=abs(r),
                  radius_sigma=sigma, generators=gens, centre=c3)


def chain_tracks(pair_matches: dict, min_views: int = 2) -> list:
    """Chain matches of successive frames into tracks.

    Parameters
    ----------
    pair_matches : dict
        ``(i, j) -> (m, 2)`` index pairs between frames i and j (j > i). Matches between
        successive frames take precedence; one to a later frame links a segment that has
        no successor in the next frame.

    Returns
    -------
    list of list of (frame, segment)
        Each track in frame order, at least ``min_views`` long; a segment is in one track.
    """
    nxt = {}
    has_prev = set()
    # successive frames first; a match to a later frame only bridges a segment that has
    # no successor in the next one (LSD missed it there)
    for (i, j), m in sorted(pair_matches.items(), key=lambda kv: (kv[0][1] - kv[0][0],
                                                                   kv[0])):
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


class _Views:
    """Every frame's segments as the fits take them: pose, end points, image line."""

    def __init__(self, K, poses, segments):
        self.K, self.poses, self.segments = K, poses, segments
        self.lines_px = [s.homogeneous_lines() for s in segments]

    def fit(self, track, fn=None):
        fn = fit_line if fn is None else fn
        X, sp, ln = zip(*((self.poses[f], np.stack([self.segments[f].p0[s],
                                                    self.segments[f].p1[s]]),
                           self.lines_px[f][s]) for f, s in track), strict=True)
        return fn(self.K, list(X), list(sp), list(ln), list(track))

    def off(self, line, view, max_residual: float) -> bool:
        """Whether ``view``'s back-projected plane misses the fitted ``line`` (or the
        distance is not a number)."""
        f, s = view
        plane = backproject_plane(self.K, self.poses[f], self.lines_px[f][s][None])[0]
        return not float(np.max(np.abs(line.endpoints @ plane[:3] + plane[3]))) <= max_residual


def _fixed_lines(chains, views: _Views, max_residual, min_views) -> list:
    """Tracks grown along the chains while each new view's plane passes near the line so
    far; a view that does not ends the track and starts the next."""
    out = []
    for track in chains:
        cur = track[:2]
        for nxt in track[2:]:
            line = views.fit(cur)
            if line is not None and not views.off(line, nxt, max_residual):
                cur.append(nxt)
            else:
                if len(cur) >= min_views and line is not None:
                    out.append(line)
                cur = [cur[-1], nxt] if line is None else [nxt]
        if len(cur) >= min_views:
            line = views.fit(cur)
            if line is not None:
                out.append(line)
    return out


def _free_runs(track, used) -> list:
    """The runs of a chain's views that no fixed line took."""
    runs, run = [], []
    for v in track:
        if v in used:
            runs.append(run)
            run = []
        else:
            run.append(v)
    runs.append(run)
    return runs


def _envelopes(run, views: _Views, max_residual, envelope_views, keep) -> list:
    """Envelopes grown along one run while they stay tangent; those ``keep`` accepts."""
    out, i = [], 0
    while i + envelope_views <= len(run):
        cur = run[i:i + envelope_views]
        best = views.fit(cur, fit_envelope)
        if best is None or best.plane_residual > max_residual:
            i += 1
            continue
        j = i + envelope_views
        while j < len(run):
            E = views.fit(cur + [run[j]], fit_envelope)
            if E is None or E.plane_residual > max_residual:
                break
            cur, best = cur + [run[j]], E
            j += 1
        if keep(best):
            out.append(best)
        i = j
    return out


def grow_tracks(K, poses, segments, pair_matches: dict, max_residual: float = 1e-3,
                min_views: int = 3, envelope_views: int = 4, min_radius: float = 2e-3,
                max_radius: float = 0.5) -> list:
    """Chain matches into tracks that stay geometrically consistent, and fit each.

    A track grows along successive-frame matches while the new view's back-projected
    plane passes within ``max_residual`` (m) of the line fitted to the views so far;
    otherwise it ends there and the new observation starts a track of its own (a match
    that jumped to a neighbouring edge, or a contour that slides). The observations no
    fixed line took are then grown, run by run, as sliding contours: while the envelope
    of :func:`fit_envelope` stays tangent within ``max_residual``. An envelope of at
    least ``envelope_views`` views whose radius exceeds ``min_radius`` and three standard
    errors (and stays under ``max_radius``) is kept.

    Parameters
    ----------
    poses : list of ndarray (4, 4)
        ``X_WC`` per frame.
    segments : list of Segments
    pair_matches : dict
        ``(i, j) -> (m, 2)``, j > i (see :func:`chain_tracks`).

    Returns
    -------
    list of Line3D
        Fixed-line fits first (``radius`` 0), then envelope fits (``generators`` set).
    """
    views = _Views(K, poses, segments)
    chains = chain_tracks(pair_matches, min_views=2)
    out = _fixed_lines(chains, views, max_residual, min_views)
    used = {v for L in out for v in L.views}

    def envelope_ok(E):
        return (E is not None and E.plane_residual <= max_residual
                and min_radius < E.radius < max_radius and E.radius > 3 * E.radius_sigma)

    for track in chains:
        for run in _free_runs(track, used):
            out += _envelopes(run, views, max_residual, envelope_views, envelope_ok)
    return out
