"""Closed planar contours with an arc-length surface coordinate (docs/design.md section 6).

A contour is parameterised by arc length ``u`` in ``[0, L)``, counterclockwise. Every
contour states where ``u = 0`` lies:

========================  ==================================================================
shape                     definition and ``u = 0``
========================  ==================================================================
``square``                side 2, centred at the origin; ``u = 0`` at ``(1, 0)``, the midpoint
                          of the ``+x`` edge.
``ngon:N``                regular N-gon, circumradius 1, centred, one vertex at ``(1, 0)``;
                          ``u = 0`` at that vertex.
``triangle``              right isosceles triangle with vertices ``(-1, -1)``, ``(1, -1)``,
                          ``(-1, 1)`` (legs 2); ``u = 0`` at ``(-1, -1)``, first edge along +x.
``lshape``                an L: the square ``[0, 2] x [0, 2]`` without ``[1, 2] x [1, 2]``
                          (arms of width 1, outer sides 2); vertices ``(0,0) (2,0) (2,1)
                          (1,1) (1,2) (0,2)``; ``u = 0`` at ``(0, 0)``, first edge along +x.
``circle``                radius 1, centred; ``u = 0`` at ``(1, 0)``.
``ellipse:A,B``           semi-axes ``A`` (along x) and ``B``, centred; ``u = 0`` at ``(A, 0)``.
``polygon``               vertices from a JSON file ``{"vertices": [[x, y], ...]}``, either
                          orientation (normalised to counterclockwise); ``u = 0`` at the
                          first vertex of the file.
========================  ==================================================================

Normals are *inward* unit normals (the direction a contact pushes), tangents point in
the direction of increasing ``u``; for a counterclockwise contour the inward normal is
the tangent turned by +90 degrees. Curvature is positive where the contour is convex.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import read_json
from graspsense.modeling.base.geometry import polygon_signed_area
from graspsense.modeling.base.tolerances import CORNER_SNAP, MIN_AREA_FRACTION, MIN_EDGE_FRACTION

__all__ = [
    "ContourPoints",
    "Contour",
    "PolygonContour",
    "EllipseContour",
    "make_contour",
    "load_polygon_file",
    "SHAPE_NAMES",
    "random_polygon",
]

SHAPE_NAMES = ("square", "lshape", "triangle", "circle", "ngon:N", "ellipse:A,B", "polygon",
               "randpoly:SEED")


@dataclass(frozen=True)
class ContourPoints:
    """Geometry of a contour at a batch of surface coordinates.

    Attributes
    ----------
    u : ndarray, shape (m,), float64
        Surface coordinates (arc length, wrapped into ``[0, L)``).
    points : ndarray, shape (m, 2), float64
        Positions in the contour frame.
    normals : ndarray, shape (m, 2), float64
        Inward unit normals.
    tangents : ndarray, shape (m, 2), float64
        Unit tangents, direction of increasing ``u``.
    curvature : ndarray, shape (m,), float64
        Signed curvature ``dt/du = curvature * n`` (0 on polygon edges).
    """

    u: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    curvature: np.ndarray


def _as_u(u) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(u, dtype=np.float64))
    if arr.ndim != 1:
        raise ValueError(f"surface coordinates must be a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("surface coordinates must be finite")
    return arr


class Contour:
    """Base class: a closed counterclockwise planar curve with arc-length coordinate.

    Subclasses provide ``length``, ``centroid``, ``corners_u``, ``_evaluate`` and
    ``polyline``.
    """

    name: str
    length: float
    centroid: np.ndarray
    corners_u: np.ndarray

    def wrap(self, u) -> np.ndarray:
        """Wrap surface coordinates into ``[0, L)``; shape as given (m,)."""
        w = np.mod(_as_u(u), self.length)
        w[w >= self.length] = 0.0
        return w

    def evaluate(self, u) -> ContourPoints:
        """Positions, inward normals, tangents and curvature at surface coordinates.

        Parameters
        ----------
        u : array_like, shape (m,) or scalar
            Arc-length coordinates; any real value, wrapped modulo ``L``.
        """
        w = self.wrap(u)
        p, n, t, k = self._evaluate(w)
        return ContourPoints(w, p, n, t, k)

    def _evaluate(self, u: np.ndarray):  # pragma: no cover - abstract
        raise NotImplementedError

    def polyline(self, n: int = 512) -> np.ndarray:  # pragma: no cover - abstract
        """Closed outline for drawing and ray casting, shape (k, 2)."""
        raise NotImplementedError

    def max_radius(self, origin=None) -> float:
        """Largest distance from ``origin`` (default: centroid) to the contour."""
        o = self.centroid if origin is None else np.asarray(origin, dtype=np.float64)
        return float(np.max(np.linalg.norm(self.polyline(2048) - o, axis=1)))

    def ray_hit(self, origin, direction) -> float | None:
        """Surface coordinate of the first crossing of a ray with the contour.

        Parameters
        ----------
        origin : array_like, shape (2,)
            Ray origin in the contour frame.
        direction : array_like, shape (2,)
            Ray direction (need not be unit).

        Returns
        -------
        float or None
            ``u`` of the nearest hit at positive ray parameter, ``None`` on a miss.
        """
        u = self.ray_hits(np.asarray(origin, dtype=np.float64)[None, :],
                          np.asarray(direction, dtype=np.float64)[None, :])[0]
        return None if np.isnan(u) else float(u)

    def ray_hits(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """First crossings of many rays at once.

        Parameters
        ----------
        origins, directions : ndarray, shape (k, 2)

        Returns
        -------
        ndarray, shape (k,)
            ``u`` of each ray's nearest hit at positive parameter, NaN on a miss.
        """
        o = np.asarray(origins, dtype=np.float64)
        d = np.asarray(directions, dtype=np.float64)
        if o.ndim != 2 or o.shape[1] != 2 or d.shape != o.shape:
            raise ValueError(f"ray origins and directions must be (k, 2), got {o.shape}, {d.shape}")
        a = self._ray_polyline()  # (E, 2)
        e = np.roll(a, -1, axis=0) - a
        denom = d[:, 0:1] * e[None, :, 1] - d[:, 1:2] * e[None, :, 0]  # (k, E)
        ao = a[None, :, :] - o[:, None, :]  # (k, E, 2)
        ok = np.abs(denom) > 1e-15
        safe = np.where(ok, denom, 1.0)
        t_ray = (ao[..., 0] * e[None, :, 1] - ao[..., 1] * e[None, :, 0]) / safe
        s_seg = (ao[..., 0] * d[:, 1:2] - ao[..., 1] * d[:, 0:1]) / safe
        hit = ok & (t_ray > 1e-12) & (s_seg >= 0.0) & (s_seg < 1.0)
        t_ray = np.where(hit, t_ray, np.inf)
        i = np.argmin(t_ray, axis=1)
        rows = np.arange(len(o))
        out = np.full(len(o), np.nan)
        for r in np.flatnonzero(np.isfinite(t_ray[rows, i])):
            out[r] = self._polyline_u(int(i[r]), float(s_seg[r, i[r]]))
        return out

    # Ray casting runs on a polyline; subclasses map a hit on segment i back to u.
    def _ray_polyline(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _polyline_u(self, i: int, s: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError


class PolygonContour(Contour):
    """A simple polygon, normalised to counterclockwise order.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Vertices in order (either orientation), n >= 3, no repeated closing vertex.
    start_offset : float
        Arc length from the first vertex (after normalisation keeps it first) to the
        point where ``u = 0``.
    name : str
        Shape name for reports.

    Raises
    ------
    ValueError
        Wrong shape, non-finite values, a zero-length edge, zero area, or self-intersection.
    """

    def __init__(self, vertices, start_offset: float = 0.0, name: str = "polygon"):
        v = check_polygon(vertices)
        self.name = name
        self.vertices = v
        edges = np.roll(v, -1, axis=0) - v
        self.edge_lengths = np.linalg.norm(edges, axis=1)
        self.edge_tangents = edges / self.edge_lengths[:, None]
        # inward normal of a CCW polygon: tangent turned by +90 degrees
        self.edge_normals = np.stack([-self.edge_tangents[:, 1], self.edge_tangents[:, 0]], 1)
        self.cum = np.concatenate([[0.0], np.cumsum(self.edge_lengths)])
        self.length = float(self.cum[-1])
        self.start_offset = float(np.mod(start_offset, self.length))
        self.centroid = polygon_centroid(v)
        self.corners_u = np.sort(np.mod(self.cum[:-1] - self.start_offset, self.length))

    def _edge_index(self, u: np.ndarray):
        """Edge index and internal arc length for wrapped ``u``; corners go to the next edge."""
        s = np.mod(u + self.start_offset, self.length)
        snap = CORNER_SNAP * self.length
        idx = np.searchsorted(self.cum, s + snap, side="right") - 1
        idx = np.mod(idx, len(self.vertices))
        s = np.where(s > self.length - snap, 0.0, s)
        return idx, s

    def edge_of(self, u) -> np.ndarray:
        """Index of the edge each surface coordinate lies on, shape (m,), int."""
        return self._edge_index(self.wrap(u))[0]

    def _evaluate(self, u):
        idx, s = self._edge_index(u)
        along = np.maximum(s - self.cum[idx], 0.0)
        t = self.edge_tangents[idx]
        p = self.vertices[idx] + along[:, None] * t
        return p, self.edge_normals[idx], t, np.zeros(len(u))

    def polyline(self, n: int = 512) -> np.ndarray:
        return self.vertices.copy()

    def _ray_polyline(self):
        return self.vertices

    def _polyline_u(self, i, s):
        return float(np.mod(self.cum[i] + s * self.edge_lengths[i] - self.start_offset,
                            self.length))

    def max_radius(self, origin=None) -> float:
        o = self.centroid if origin is None else np.asarray(origin, dtype=np.float64)
        return float(np.max(np.linalg.norm(self.vertices - o, axis=1)))


class EllipseContour(Contour):
    """An ellipse with semi-axes ``a`` (x) and ``b`` (y), centred; ``u = 0`` at ``(a, 0)``.

    Arc length ``s(t)`` of the parametric angle ``t`` is tabulated with 8-point
    Gauss-Legendre quadrature per cell, and ``t(u)`` is found by interpolating that table
    and polishing with Newton steps on the exact speed (the circle, ``a == b``, is exact
    in closed form). Positions are accurate to about 1e-12 of the perimeter.
    """

    _TABLE = 1 << 10
    _GL_X, _GL_W = np.polynomial.legendre.leggauss(8)

    def __init__(self, a: float, b: float, name: str | None = None):
        a = float(a)
        b = float(b)
        if not (np.isfinite(a) and np.isfinite(b) and a > 0 and b > 0):
            raise ValueError(f"ellipse semi-axes must be positive and finite, got {a}, {b}")
        self.a, self.b = a, b
        self.name = name or f"ellipse:{a:g},{b:g}"
        self.centroid = np.zeros(2)
        self.corners_u = np.zeros(0)
        t = np.linspace(0.0, 2.0 * np.pi, self._TABLE + 1)
        self._t = t
        self._s = np.concatenate([[0.0], np.cumsum(self._arc(t[:-1], t[1:]))])
        self.length = 2 * np.pi * a if a == b else float(self._s[-1])
        self._poly_t = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)

    def _speed(self, t):
        return np.hypot(self.a * np.sin(t), self.b * np.cos(t))

    def _arc(self, t0, t1):
        """Arc length between parametric angles, elementwise (Gauss-Legendre)."""
        half = 0.5 * (t1 - t0)
        mid = 0.5 * (t1 + t0)
        nodes = mid[..., None] + half[..., None] * self._GL_X
        return half * (self._speed(nodes) @ self._GL_W)

    def _s_of_t(self, t):
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, self._TABLE - 1)
        return self._s[k] + self._arc(self._t[k], t)

    def _t_of_u(self, u):
        if self.a == self.b:
            return u / self.a
        t = np.interp(u, self._s, self._t)
        for _ in range(3):
            t = t - (self._s_of_t(t) - u) / self._speed(t)
        return t

    def _u_of_t(self, t):
        t = np.mod(t, 2 * np.pi)
        if self.a == self.b:
            return t * self.a
        return self._s_of_t(np.atleast_1d(t))[0] if np.ndim(t) == 0 else self._s_of_t(t)

    def _evaluate(self, u):
        t = self._t_of_u(u)
        c, s = np.cos(t), np.sin(t)
        p = np.stack([self.a * c, self.b * s], 1)
        d = np.stack([-self.a * s, self.b * c], 1)
        speed = np.linalg.norm(d, axis=1)
        tan = d / speed[:, None]
        nrm = np.stack([-tan[:, 1], tan[:, 0]], 1)
        curvature = self.a * self.b / speed**3
        return p, nrm, tan, curvature

    def polyline(self, n: int = 512) -> np.ndarray:
        t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return np.stack([self.a * np.cos(t), self.b * np.sin(t)], 1)

    def _ray_polyline(self):
        return self.polyline(len(self._poly_t))

    def _polyline_u(self, i, s):
        # refine the chord hit to the true curve: parametric angle of the hit point
        k = len(self._poly_t)
        t0 = 2 * np.pi * i / k
        t1 = 2 * np.pi * (i + 1) / k
        p = (1 - s) * np.array([self.a * np.cos(t0), self.b * np.sin(t0)]) + s * np.array(
            [self.a * np.cos(t1), self.b * np.sin(t1)]
        )
        t = np.arctan2(p[1] / self.b, p[0] / self.a)
        return float(np.mod(self._u_of_t(t), self.length))

    def max_radius(self, origin=None) -> float:
        if origin is None:
            return max(self.a, self.b)
        return super().max_radius(origin)


def polygon_centroid(v: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon, shape (2,)."""
    x, y = v[:, 0], v[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = 0.5 * np.sum(cross)
    cx = np.sum((x + np.roll(x, -1)) * cross) / (6 * a)
    cy = np.sum((y + np.roll(y, -1)) * cross) / (6 * a)
    return np.array([cx, cy])


def _segments_cross(p1, p2, q1, q2) -> bool:
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 < 0 and d3 * d4 < 0:
        return True

    def on(a, b, c):  # c on segment ab, given collinear
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(
            a[1], b[1]
        )

    eps = 1e-14
    return (
        (abs(d1) < eps and on(q1, q2, p1))
        or (abs(d2) < eps and on(q1, q2, p2))
        or (abs(d3) < eps and on(p1, p2, q1))
        or (abs(d4) < eps and on(p1, p2, q2))
    )


def _first_crossing(v: np.ndarray, rows: int = 256):
    """The first pair ``(i, j)``, ``i < j``, of non-adjacent edges of the closed polygon
    ``v`` (n, 2) that cross or touch (:func:`_segments_cross`, the same tests on whole
    blocks of edge pairs at once), or None.

    O(n^2) work but vectorised in blocks of ``rows`` edges: a 3,000-vertex polygon takes
    a fraction of a second.
    """
    n = len(v)
    p, q = v, np.roll(v, -1, axis=0)
    eps = 1e-14

    def orient(a, b, c):  # broadcasting (..., 2) -> (...)
        return ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    def on(a, b, c):  # c within the box of ab
        return ((np.minimum(a[..., 0], b[..., 0]) <= c[..., 0])
                & (c[..., 0] <= np.maximum(a[..., 0], b[..., 0]))
                & (np.minimum(a[..., 1], b[..., 1]) <= c[..., 1])
                & (c[..., 1] <= np.maximum(a[..., 1], b[..., 1])))

    j = np.arange(n)
    for i0 in range(0, n, rows):
        i = np.arange(i0, min(i0 + rows, n))[:, None]
        p1, p2 = p[i], q[i]                      # (r, 1, 2)
        q1, q2 = p[None, :], q[None, :]          # (1, n, 2)
        d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
        d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
        hit = (d1 * d2 < 0) & (d3 * d4 < 0)
        hit |= ((np.abs(d1) < eps) & on(q1, q2, p1)) | ((np.abs(d2) < eps) & on(q1, q2, p2))
        hit |= ((np.abs(d3) < eps) & on(p1, p2, q1)) | ((np.abs(d4) < eps) & on(p1, p2, q2))
        hit &= (j[None, :] > i + 1) & ~((i == 0) & (j[None, :] == n - 1))
        if hit.any():
            r, c = np.argwhere(hit)[0]
            return int(i[r, 0]), int(c)
    return None


def check_polygon(vertices) -> np.ndarray:
    """Validate polygon vertices and return them counterclockwise as float64 (n, 2).

    Raises
    ------
    ValueError
        If the array is not (n, 2) with n >= 3, has non-finite entries, a zero-length
        edge, (near) zero area, or two non-adjacent edges that intersect.
    """
    from graspsense.modeling.base.checks import check_array
    from graspsense.modeling.base.limits import POLYGON_VERTICES

    v = check_array(vertices, "polygon vertices", (None, 2), finite=False,
                    max_rows=POLYGON_VERTICES)
    if v.shape[0] < 3:
        raise ValueError(f"polygon vertices must have shape (n, 2) with n >= 3, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("polygon vertices must be finite")
    if np.allclose(v[0], v[-1]) and len(v) > 3:
        v = v[:-1]  # tolerate an explicitly closed ring
    edges = np.roll(v, -1, axis=0) - v
    lengths = np.linalg.norm(edges, axis=1)
    perimeter = float(np.sum(lengths))
    if perimeter <= 0 or np.min(lengths) < MIN_EDGE_FRACTION * perimeter:
        i = int(np.argmin(lengths))
        raise ValueError(f"degenerate polygon: edge {i} has zero length (repeated vertex)")
    crossing = _first_crossing(v)
    if crossing is not None:
        raise ValueError(f"self-intersecting polygon: edges {crossing[0]} and {crossing[1]} "
                         "cross")
    area = polygon_signed_area(v)
    if abs(area) < MIN_AREA_FRACTION * perimeter**2:
        raise ValueError("degenerate polygon: zero area (collinear vertices)")
    if area < 0:
        v = np.concatenate([v[:1], v[1:][::-1]])  # reverse, keeping the first vertex first
    return v


def load_polygon_file(path) -> np.ndarray:
    """Read ``{"vertices": [[x, y], ...]}`` and return the validated CCW vertices (n, 2).

    Raises
    ------
    ValueError
        Unreadable file, invalid JSON, missing ``vertices``, or an invalid polygon; the
        message names the file.
    """
    p = Path(path)
    data = read_json(p, "vertices")
    if not isinstance(data, dict) or "vertices" not in data:
        raise ValueError(f'vertices file {p} must hold an object with a "vertices" list')
    try:
        return check_polygon(data["vertices"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"vertices file {p}: {exc}") from exc


def _parse_numbers(text: str, count: int, shape: str) -> list[float]:
    parts = text.split(",")
    if len(parts) != count:
        raise ValueError(f"shape '{shape}' needs {count} number(s) after ':'")
    try:
        vals = [float(x) for x in parts]
    except ValueError as exc:
        raise ValueError(f"shape '{shape}': '{text}' is not a number list") from exc
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"shape '{shape}': '{text}' must be finite numbers")
    return vals


def random_polygon(seed: int) -> PolygonContour:
    """A seeded random polygon of 4 to 9 vertices, convex for even seeds and not
    necessarily convex (star-shaped about its centre) for odd ones, scaled so that its
    farthest vertex is 1 from its centroid (as ``ngon:N``).

    Vertices sit at sorted random angles (no gap over 120 degrees, no two within 10);
    the convex ones on the unit circle perturbed to radii 0.7-1 and then hulled (kept
    only if every vertex survives), the others at radii 0.35-1, each edge at least 0.15
    long and no interior angle under 20 degrees so that a contact fits on every edge.
    """
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng([int(seed), 0x9E37])
    convex = seed % 2 == 0
    for _ in range(10_000):
        n = int(rng.integers(4, 10))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
        if gaps.max() > np.radians(120) or gaps.min() < np.radians(10):
            continue
        r = rng.uniform(0.7, 1.0, n) if convex else rng.uniform(0.35, 1.0, n)
        v = np.c_[r * np.cos(ang), r * np.sin(ang)]
        if convex and len(ConvexHull(v).vertices) != n:
            continue
        e = np.roll(v, -1, axis=0) - v
        if np.linalg.norm(e, axis=1).min() < 0.15:
            continue
        prev = -np.roll(e, 1, axis=0)
        cosang = np.einsum("ij,ij->i", e, prev) / (np.linalg.norm(e, axis=1)
                                                   * np.linalg.norm(prev, axis=1))
        if np.degrees(np.arccos(np.clip(cosang, -1, 1))).min() < 20:
            continue
        c = PolygonContour(v)
        v = (c.vertices - c.centroid)
        v /= np.linalg.norm(v, axis=1).max()
        return PolygonContour(v, name=f"randpoly:{int(seed)}")
    raise RuntimeError(f"no random polygon for seed {seed}")  # pragma: no cover


def make_contour(shape: str, vertices_file=None) -> Contour:
    """Build a contour from a shape name of the command-line vocabulary.

    Parameters
    ----------
    shape : str
        One of ``square``, ``lshape``, ``triangle``, ``circle``, ``ngon:N``,
        ``ellipse:A,B``, ``polygon`` (with ``vertices_file``).
    vertices_file : path, optional
        JSON file of vertices for ``polygon``.

    Raises
    ------
    ValueError
        Unknown shape or bad parameters.
    """
    s = shape.strip().lower()
    if s == "square":
        return PolygonContour([[1, -1], [1, 1], [-1, 1], [-1, -1]], start_offset=1.0,
                              name="square")
    if s == "lshape":
        return PolygonContour([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], name="lshape")
    if s == "triangle":
        return PolygonContour([[-1, -1], [1, -1], [-1, 1]], name="triangle")
    if s == "circle":
        return EllipseContour(1.0, 1.0, name="circle")
    if s.startswith("ngon:"):
        (nf,) = _parse_numbers(s[5:], 1, "ngon:N")
        from graspsense.modeling.base.limits import OPTIONS

        lo, hi = OPTIONS["ngon"]
        if not np.isfinite(nf) or nf != int(nf) or not lo <= nf <= hi:
            raise ValueError(f"ngon:N needs a whole number N in [{lo}, {hi}], got '{s[5:]}'")
        n = int(nf)
        ang = 2 * np.pi * np.arange(n) / n
        return PolygonContour(np.stack([np.cos(ang), np.sin(ang)], 1), name=f"ngon:{n}")
    if s.startswith("ellipse:"):
        a, b = _parse_numbers(s[8:], 2, "ellipse:A,B")
        return EllipseContour(a, b, name=f"ellipse:{a:g},{b:g}")
    if s.startswith("randpoly:"):
        seed = s[9:]
        if not seed.isdigit():
            raise ValueError(f"randpoly:SEED needs a whole number SEED >= 0, got '{seed}'")
        return random_polygon(int(seed))
    if s == "polygon":
        if vertices_file is None:
            raise ValueError("shape 'polygon' needs --vertices FILE.json")
        return PolygonContour(load_polygon_file(vertices_file),
                              name=f"polygon:{Path(vertices_file).name}")
    raise ValueError(f"unknown shape '{shape}'; expected one of {', '.join(SHAPE_NAMES)}")
