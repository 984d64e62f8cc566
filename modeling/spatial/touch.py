"""Touch integration into the patch model, and visual cones (docs/design.md section 8).

A touch datum is a surface point ``p`` and the measured outward normal ``n`` there (and a
force, kept for the record). :func:`integrate_touch` applies the rules:

1. ``p`` inside a patch's uncertainty volume and the normals agree within
   ``agree_deg``: the patch is *repositioned*: translated along its normal so that its
   plane passes through ``p``, and its prism height shrinks to the probe's noise.
2. ``p`` inside a patch's volume but the normals disagree: the patch is *subdivided* at
   ``p`` into three triangles that share ``p`` as a corner (an edge or a crease runs there).
3. ``p`` outside every volume: a new small equilateral triangle perpendicular to ``n`` is
   centred at ``p``, with a truncated-tetrahedron uncertainty (``noise`` along the normal,
   ``tilt`` in orientation) and provenance ``touch``.

The way a probe went is evidence too: the tube its sphere (radius ``PROBE_RADIUS``) swept
before it met anything is free space, so :func:`integrate_miss` cuts that tube out of every
patch its axis crosses (``carve``): along the whole travel of a probe that met nothing,
and up to the touched point (less each patch's own uncertainty) for one that met the
surface. A crossed patch is subdivided around the crossing and only the pieces inside the
tube go; the rest of it stays, as the probe said nothing about it. A phantom patch (the
visual hull's over-estimate beside a corner or across a concavity, say) is holed where
the probe went, and a planner can no longer put a contact there. (Removing the whole
crossed patch, as before, took away correct surface centimetres from the probe: on one
development object two misses doubled the model's Chamfer.)

When visual cones are given, every datum is also checked against them: a point outside
any cone contradicts the images. Such a touch is flagged ``consistent = False`` and still
integrated: a probe that touched there is evidence too, and nothing is silently dropped.
Every integration reports the ids it removed, added and modified, which is what the
force model's incremental update needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.geometry import (
    point_triangle_distance,
    tangent_basis,
    triangle_normals,
)
from graspsense.modeling.base.rays import TrianglePlanes
from graspsense.modeling.spatial.patches import PatchModel

__all__ = ["TouchUpdate", "integrate_touch", "integrate_miss", "VisualCones", "touch_triangle",
           "TOUCH_RULES", "PROBE_RADIUS"]

#: The probe's sphere radius (m): the free space a probe sweeps is a tube this wide
#: around its path (``sim.probe`` drives a sphere of this radius).
PROBE_RADIUS = 0.003


@dataclass
class TouchUpdate:
    """What one touch did to the patch model.

    Attributes
    ----------
    kind : str
        ``local`` (the local estimate), ``reposition``, ``subdivide``, ``new``, or
        ``carve`` (a miss).
    removed, added, modified : list of int
        Patch ids.
    consistent : bool or None
        Against the visual cones (None when there are none).
    row : int or None
        The patch the touch fell in (before the change), if any.
    carved : list of int
        Ids removed because the probe's path crossed them (a subset of ``removed``); the
        pieces of them outside the probe's tube are in ``added``.
    """

    kind: str
    removed: list = field(default_factory=list)
    added: list = field(default_factory=list)
    modified: list = field(default_factory=list)
    consistent: bool | None = None
    row: int | None = None
    carved: list = field(default_factory=list)


def _unit(v):
    v = np.asarray(v, dtype=np.float64).reshape(3)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError("touch normal must be a finite non-zero vector")
    return v / n


def touch_triangle(point: np.ndarray, normal: np.ndarray, size: float) -> np.ndarray:
    """The equilateral triangle (3, 3) of circumradius ``size`` centred at ``point``,
    perpendicular to the unit ``normal`` and counterclockwise about it."""
    t1, t2 = tangent_basis(normal)
    ang = 2 * np.pi * np.arange(3) / 3
    return point + size * (np.cos(ang)[:, None] * t1 + np.sin(ang)[:, None] * t2)


#: how a touch changes the model: the local estimate, or the rules taken literally
TOUCH_RULES = ("local", "literal")


def integrate_touch(model: PatchModel, point, normal, noise: float = 5e-4,
                    agree_deg: float = 20.0, new_size: float = 4e-3,
                    new_tilt_deg: float = 10.0, cones=None, rules: str = "local",
                    estimate=None) -> TouchUpdate:
    """Fold one touch into ``model`` (in place).

    With ``rules="literal"`` the module's three rules as they are written. With
    ``"local"`` (the default) a touch whose normal agrees with its surroundings goes into
    the local surface estimate (:func:`modeling.spatial.surface_estimate.fuse_touch`:
    the patches in a window around it subdivided, moved toward it by a Gaussian process's
    posterior mean, their prisms its posterior spread; kind ``local``); a touch in a prism
    whose normal disagrees still subdivides it (an edge runs there) when it lies within
    ``new_size`` of that patch's triangle and no piece of the subdivision turns further
    from the patch than the touch's normal does (else the touch goes to the estimate),
    and one with no agreeing patch near still makes a touch-born triangle, as does one
    the fused surface does not cover.

    Parameters
    ----------
    model : PatchModel
    point : array_like, shape (3,)
        Touched surface point (m).
    normal : array_like, shape (3,)
        Measured outward surface normal there.
    noise : float
        Probe position noise (m): the prism height a touched patch keeps.
    agree_deg : float
        Normals within this angle agree.
    new_size : float
        Circumradius (m) of a touch-born triangle.
    new_tilt_deg : float
        Orientation uncertainty of a touch-born triangle.
    cones : VisualCones, optional
    rules : str
        One of :data:`TOUCH_RULES`.
    estimate : modeling.spatial.surface_estimate.LocalEstimate, optional
        The local estimate's settings (``rules="local"``).

    Raises
    ------
    ValueError
        Non-finite point, zero normal or unknown rules.
    """
    if rules not in TOUCH_RULES:
        raise ValueError(f"unknown touch rules '{rules}'; expected one of "
                         f"{', '.join(TOUCH_RULES)}")
    p = np.asarray(point, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(p)):
        raise ValueError("touch point must be finite")
    n = _unit(normal)
    consistent = None if cones is None else bool(cones.contains(p[None])[0])
    agree = np.cos(np.radians(agree_deg))
    row = _touched_row(model, p, n, agree, edge=new_size if rules == "local" else None)
    if rules == "local" and (row is None or float(model.normals[row] @ n) >= agree):
        return _local(model, p, n, noise, agree_deg, new_size, new_tilt_deg, consistent,
                      estimate)
    if row is not None:
        pid = int(model.ids[row])
        cosang = float(model.normals[row] @ n)
        if cosang >= agree:
            nr = model.normals[row]
            shift = float((p - model.triangles[row, 0]) @ nr)
            model.replace(row, model.triangles[row] + shift * nr, max(noise, 0.0))
            return TouchUpdate("reposition", modified=[pid], consistent=consistent, row=row)
        added = _subdivide(model, row, p, cosang if rules == "local" else None)
        if added is None:
            return _local(model, p, n, noise, agree_deg, new_size, new_tilt_deg,
                          consistent, estimate)
        return TouchUpdate("subdivide", removed=[pid], added=added, consistent=consistent,
                           row=row)
    tri = touch_triangle(p, n, new_size)
    added = model.add(tri[None], noise, np.radians(new_tilt_deg), 1).tolist()
    return TouchUpdate("new", added=added, consistent=consistent)


def _subdivide(model: PatchModel, row: int, p: np.ndarray,
               turn: float | None) -> list | None:
    """Split the patch at ``row`` at the touch ``p`` (3,) into three (in place) and return
    the pieces' ids. With ``turn``, the cosine of the angle between the patch's normal and the
    touch's, nothing is done (None) when a piece would turn further from the patch than
    the touch does: no edge runs so (random:630: a hull triangle 25 degrees off the touch
    and 1.4 mm from it became slivers 73 and 82 degrees off)."""
    pieces = _tent(model.triangles[row], p)
    if turn is not None and np.any(triangle_normals(pieces) @ model.normals[row]
                                   < turn - 1e-9):
        return None
    h, tilt, prov = model.uncertainty[row], model.tilt[row], model.provenance[row]
    model.remove(row)
    return model.add(pieces, h, tilt, prov).tolist()


def _tent(tri: np.ndarray, p: np.ndarray) -> np.ndarray:
    """A triangle (3, 3) split at ``p`` (3,) into the three pieces (k, 3, 3) that have
    ``p`` as a corner, wound as the triangle; pieces of no area are left out."""
    a, b, c = tri
    pieces = np.array([[a, b, p], [b, c, p], [c, a, p]])
    nrm = np.cross(pieces[:, 1] - pieces[:, 0], pieces[:, 2] - pieces[:, 0])
    return pieces[np.linalg.norm(nrm, axis=1) > 1e-14]


def _touched_row(model: PatchModel, p: np.ndarray, n: np.ndarray, agree: float,
                 edge: float | None) -> int | None:
    """The row of the patch whose prism holds the touch at ``p`` (3,) with normal ``n``
    and whose plane passes closest to it, or None. With ``edge`` (m), a patch whose normal
    disagrees (cosine below ``agree``) counts only within ``edge`` of its triangle: an
    edge runs between the touch and that patch only where the touch is at it, and a tall
    prism (the hull's, up to a concavity's depth) also holds points of the surface across
    the object, facing the other way."""
    rows = model.prisms_containing(p) if len(model) else np.zeros(0, int)
    if edge is not None and len(rows):
        near = point_triangle_distance(p, model.triangles[rows]) <= edge
        rows = rows[near | (model.normals[rows] @ n >= agree)]
    if not len(rows):
        return None
    d = np.abs(np.einsum("ij,j->i", model.normals[rows], p) -
               np.einsum("ij,ij->i", model.normals[rows], model.triangles[rows, 0]))
    return int(rows[np.argmin(d)])


def _local(model, p, n, noise, agree_deg, new_size, new_tilt_deg, consistent, estimate):
    """``rules="local"`` for a touch with no disagreeing prism (integrate_touch)."""
    from graspsense.modeling.spatial.surface_estimate import fuse_touch

    out = fuse_touch(model, p, n, noise=noise, agree_deg=agree_deg, estimate=estimate)
    removed, added, row = ([], [], None) if out is None else \
        (out["removed"], out["added"], out["row"])
    # covered: within some patch's reach of its triangle (a touch on a piece's corner,
    # as the fused pieces have, is inside the prisms there however they tilt)
    if out is None or not np.any(point_triangle_distance(p, model.triangles)
                                 <= model.reach() + 1e-9):
        added = added + model.add(touch_triangle(p, n, new_size)[None], noise,
                                  np.radians(new_tilt_deg), 1).tolist()
    return TouchUpdate("local" if out is not None else "new", removed=removed, added=added,
                       consistent=consistent, row=row)


def integrate_miss(model: PatchModel, origin, direction, reach: float,
                   hit_point=None, slack: float = 1e-3,
                   radius: float | None = PROBE_RADIUS, keep_some: bool = False) -> TouchUpdate:
    """Fold the free space a probe swept into ``model`` (in place): it went ``reach`` (m)
    from ``origin`` (3,) along the unit ``direction`` (3,) and met nothing, so the patches
    that segment crosses are not there where it went (``carve``). With ``hit_point``
    (3,) the probe met the surface there: the segment runs to it, and a patch it crosses
    is carved only when the crossing lies farther before the point than the patch's own
    uncertainty (prism reach) plus ``slack`` (m), so that the patch the probe landed on
    stays for the touch rules.

    A crossed patch is split around the crossing into pieces of at most ``radius``
    (:func:`~graspsense.modeling.spatial.surface_estimate.subdivide_near`), and the
    pieces whose centroid lies within ``radius`` (m, the probe's sphere) of the segment
    are removed; the others replace it, with its uncertainty, tilt and provenance.
    ``radius=None`` removes every crossed patch whole (the seed's rule). With
    ``keep_some``, a carve that would leave no patch at all changes nothing.

    Raises
    ------
    ValueError
        Non-finite origin, zero direction or a non-positive reach.
    """
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(o)):
        raise ValueError("probe origin must be finite")
    d = _unit(direction)
    if hit_point is not None:
        reach = float(np.linalg.norm(np.asarray(hit_point, dtype=np.float64) - o))
    if not reach > 0:
        raise ValueError(f"probe reach must be positive, got {reach}")
    if len(model) == 0:
        return TouchUpdate("carve")
    cross, s = TrianglePlanes(model.triangles).crossings(o, o + reach * d)
    cross, s = cross[0], s[0]
    if hit_point is not None:
        before = (1.0 - s) * reach  # how far before the touched point each crossing is
        cross &= before > model.reach() + slack
    rows = np.flatnonzero(cross)
    if radius is not None and not radius > 0:
        raise ValueError(f"probe radius must be positive or None, got {radius}")
    keep = [np.zeros((0, 3, 3)) if radius is None else
            _outside_tube(model.triangles[r], o + s[r] * reach * d, o, o + reach * d, radius)
            for r in rows]
    if keep_some and len(rows) == len(model) and not any(len(k) for k in keep):
        return TouchUpdate("carve")
    owner = np.repeat(rows, [len(k) for k in keep])  # each piece's crossed patch
    pieces = np.concatenate(keep) if len(keep) else np.zeros((0, 3, 3))
    h, tilt, prov = model.uncertainty[owner], model.tilt[owner], model.provenance[owner]
    removed = model.remove_rows(rows)
    added = model.add(pieces, h, tilt, prov).tolist() if len(pieces) else []
    return TouchUpdate("carve", removed=removed, added=added, carved=list(removed))


def _outside_tube(tri, crossing, a, b, radius: float) -> np.ndarray:
    """The pieces (k, 3, 3) of triangle ``tri`` (3, 3), split near ``crossing`` (3,), whose
    centroids lie farther than ``radius`` (m) from the segment ``a -> b`` (3,)."""
    from graspsense.modeling.spatial.surface_estimate import subdivide_near

    pieces = subdivide_near(tri, crossing, 2.0 * radius, radius, max_pieces=4096)
    c = pieces.mean(axis=1)
    ab = b - a
    t = np.clip((c - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    dist = np.linalg.norm(c - (a + t[:, None] * ab), axis=1)
    return pieces[dist > radius]


class VisualCones:
    """The cones from camera centres through each view's silhouette (the visual hull).

    Parameters
    ----------
    K : ndarray, shape (3, 3)
        Intrinsics (OpenCV convention: x right, y down, z forward).
    X_WC : ndarray, shape (k, 4, 4)
        Camera poses (camera in world).
    silhouettes : list of ndarray, each (s_i, 2)
        Silhouette outline polygons in pixels, one per view.
    tol_px : float
        A point within this many pixels of an outline counts as inside (a touch on the
        occluding contour projects onto the outline itself).
    """

    def __init__(self, K, X_WC, silhouettes, tol_px: float = 1.5):
        self.K = np.asarray(K, dtype=np.float64)
        self.X_WC = np.asarray(X_WC, dtype=np.float64)
        if self.K.shape != (3, 3):
            raise ValueError(f"K must be (3, 3), got {self.K.shape}")
        if self.X_WC.ndim != 3 or self.X_WC.shape[1:] != (4, 4):
            raise ValueError(f"X_WC must be (k, 4, 4), got {self.X_WC.shape}")
        if len(silhouettes) != len(self.X_WC):
            raise ValueError(f"{len(silhouettes)} silhouettes for {len(self.X_WC)} views")
        self.silhouettes = [np.asarray(s, dtype=np.float64) for s in silhouettes]
        self.tol = float(tol_px)

    def project(self, points: np.ndarray, view: int):
        """Pixels (m, 2) and depths (m,) of world points in one view."""
        X = self.X_WC[view]
        pc = (points - X[:3, 3]) @ X[:3, :3]
        z = pc[:, 2]
        uvw = pc @ self.K.T
        with np.errstate(divide="ignore", invalid="ignore"):
            px = uvw[:, :2] / uvw[:, 2:3]
        return px, z

    def contains(self, points) -> np.ndarray:
        """Whether each point (m, 3) lies inside every cone: (m,) bool."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        ok = np.ones(len(pts), dtype=bool)
        for v, poly in enumerate(self.silhouettes):
            px, z = self.project(pts, v)
            inside = (z > 0) & (_in_polygon(px, poly) | (_edge_distance(px, poly) <= self.tol))
            ok &= inside
        return ok


def _in_polygon(px: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule, vectorised over points (m, 2) against one polygon (s, 2)."""
    x, y = px[:, 0:1], px[:, 1:2]
    a = poly
    b = np.roll(poly, -1, axis=0)
    cond = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1])
    return (np.sum(cond & (x < xc), axis=1) % 2) == 1


def _edge_distance(px: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a = poly[None]
    e = np.roll(poly, -1, axis=0)[None] - a
    d = px[:, None, :] - a
    t = np.clip(np.sum(d * e, axis=2) / np.maximum(np.sum(e * e, axis=2), 1e-300), 0, 1)
    return np.min(np.linalg.norm(d - t[..., None] * e, axis=2), axis=1)
