"""The patch model built from the visual hull outward, so that it is not worse than the
hull where vision is wrong or silent (docs/design.md section 8, stage 7; measured in
docs/benchmarks.md, "Perception against its visual hull").

Perception's faces and strips are right where they exist, but they stop where the lines
stop, and a face proposed from lines can run through the inside of the object. The
visual hull is there everywhere and the object lies inside it. So the model is built from
the hull outward:

1. **The hull's surface** (:func:`~graspsense.perception.hull.mesh.hull_triangles`, a
   quarter of a voxel inside its half-way surface) is the model wherever vision says
   nothing.
2. **How far the hull may be off** (:func:`hull_bound`). A point ``c`` of the hull's
   surface lies on the boundary of some view's silhouette cone. That view's ray through
   ``c`` grazes the object (the pixel is on the silhouette's outline), so the object
   touches the ray somewhere inside the hull: some point of the true surface is within
   the ray's extent inside the hull of ``c``. That extent, over the views whose outline
   passes through ``c`` (within a voxel's projection and a pixel), bounds the hull's
   error there: short where many views graze it, long over a concavity no cone sees into
   or a top seen only from low elevations. It is the hull triangles' prism height, plus a
   voxel.
3. **Vision where it agrees with the hull** (:func:`agree_with_hull`). The vision patches
   are split to edges of at most ``piece`` and each piece is kept when it lies in a band
   about the hull's half-way surface, measured by the hull's signed distance
   (:meth:`HullFields.signed`, interpolated between voxel centres): its centroid at most
   ``slack`` (half a voxel) outside and two thirds of its corners at most ``2 slack``
   (nothing of the object is outside the hull), and its centroid at most ``depth`` (one
   voxel) deep. On 24 development objects (24 views, 2 mm voxels) 3-7% of the pieces'
   area in that band was more than 2% of the diagonal from the true surface, against 27%
   of the area 1-2 mm outside, 35% of that 2-3 mm deep and 55-80% deeper: a piece deep
   inside the hull is mostly a plane through the object.

   Deeper pieces stay in two cases, each only where some view sees the piece's front
   (:func:`facing`: a face no camera faces, under the object, was never seen as a
   surface; on two development objects such faces 4 mm deep were wrong over 90% of
   their area):

   - *No view sees it within ``unseen_deg`` of edge-on*, and it is no deeper than the
     nearest hull triangle's bound: the cones leave an excess over such a face that no
     outline bounds (the top of a box seen from above), unless an outline does.
     ``unseen_deg`` is 15 degrees because the default orbit (25 degrees up, around the
     object's mid-height) sees the top of a catalogue box 18-25 degrees from edge-on:
     at 20, half of the cube's top was dropped. Where some view sees a piece nearly
     edge-on, that view's cone is tight over the true surface and a deep piece
     contradicts it.
   - *Its face is unambiguous* (:func:`perception.faces.patches.unambiguous`): a face
     of a polyhedron may lie deep and be seen edge-on too, in a concavity the cones
     cannot see into (the L-prism's notch); what tells it from a plane through a curved
     object is its lines: each is the crease between two faces, while the planes
     proposed through a curved surface share lines among three to five. On the L-prism's
     renders the model's F@2% went from 0.93 to 0.99 with this rule. It too is held to
     the nearest hull triangle's bound. It is the weak rule (planes through flat
     procedurally generated objects pass it), which the images' test below checks.

   Given the images, the views judge a piece more than half a voxel deep
   (``compare_voxels``) against the hull (:func:`perception.hull.photo.prefer_vision`):
   it stays where, in the views that see it past the kept pieces and strips, it looks
   more consistent than the hull's surface straight out along its normal (on an
   unambiguous face: not less so by more than a grey level); one deeper than the band
   (``photo_voxels``) must also look the same in five views or more (a spread of at most
   ``photo``, 3 grey levels; at 2 the cylinder's F@2% fell from 1.000 to 0.982). Under
   the hull 24 views carve the wrong pieces were mostly planes 1-2 mm inside it, where
   the truth was on its surface (docs/benchmarks.md, "Vision judged against the hull").

   A parent triangle all of whose pieces agree is kept whole.
4. **The hull where vision does not explain it** (:func:`_explained`): a hull triangle
   gives way when all of its corners are within ``gap`` of a kept vision patch, or when
   the inward rays from its centroid and its corners, before they leave the hull
   (:func:`inward_extent`), all meet a kept vision patch facing the same way (vision has
   seen the surface the hull over-estimates there); a triangle only partly over vision
   is cut into pieces and only those over it give way (with the centroid alone, and
   4 mm, 2-5% of the true surface was left more than 2 mm from the model).
5. **The contour generators' strips** (:class:`StripRules`, from
   :mod:`perception.contours.strips`), where the outlines grazed the object: those that
   agree with the hull (in the same band) are kept, the hull triangles within
   ``StripRules.gap`` of them give way, a vision piece behind them gives way, and a
   strip on an unambiguous face is left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.geometry import split_long_edges, triangle_normals
from graspsense.perception.faces.patches import unambiguous
from graspsense.perception.hull.silhouettes import VoxelHull

__all__ = ["HullFields", "hull_fields", "hull_bound", "grazing_deg", "facing",
           "agree_with_hull", "inward_extent", "fuse_with_hull", "FusedModel", "StripRules"]


@dataclass
class HullFields:
    """The signed distance (m) of every voxel centre of a hull's grid to its half-way
    surface (:func:`perception.hull.mesh.signed_distance`, positive inside), shaped like
    ``hull.occupied``."""

    hull: VoxelHull
    grid: np.ndarray

    def signed(self, points: np.ndarray) -> np.ndarray:
        """The signed distance (m) of points (n, 3) to the hull's half-way surface,
        interpolated trilinearly between voxel centres (off the grid: its nearest face):
        (n,)."""
        from scipy import ndimage

        h = self.hull
        idx = (np.asarray(points, dtype=np.float64).reshape(-1, 3) - h.origin) / h.voxel
        return ndimage.map_coordinates(self.grid, idx.T, order=1, mode="nearest")


def hull_fields(hull: VoxelHull) -> HullFields:
    """The hull's signed distance grid (m); beyond the grid is empty (the hull was carved
    in it), so the hull's face on the grid's floor (the table) is its surface too."""
    from graspsense.perception.hull.mesh import signed_distance

    return HullFields(hull, signed_distance(hull.occupied) * hull.voxel)


def _inside_along(hull: VoxelHull, points: np.ndarray, dirs: np.ndarray,
                  steps: np.ndarray) -> np.ndarray:
    """Whether ``points + s dirs`` (points and unit dirs (n, 3), m) is in the hull, for
    each ``s`` of ``steps`` (k,) (m): (n, k) bool."""
    S = points[:, None, :] + steps[None, :, None] * dirs[:, None, :]
    return hull.contains(S.reshape(-1, 3)).reshape(S.shape[:2])


def extent_along(hull: VoxelHull, points: np.ndarray, dirs: np.ndarray,
                 reach: float) -> np.ndarray:
    """How far (m) the lines through ``points`` (n, 3) along unit ``dirs`` (n, 3) run
    inside the hull from each point: the largest ``|s|`` (both ways, at most ``reach``,
    every voxel) at which ``points + s dirs`` is occupied; 0 where only the point is:
    (n,)."""
    steps = np.arange(-int(reach / hull.voxel), int(reach / hull.voxel) + 1) * hull.voxel
    inside = _inside_along(hull, points, dirs, steps)
    return np.where(inside, np.abs(steps)[None, :], 0.0).max(axis=1)


def hull_bound(hull: VoxelHull, hull_tris: np.ndarray, K: np.ndarray, poses, masks,
               reach: float = 0.12, table_z: float | None = None) -> np.ndarray:
    """How far the true surface may be from each hull triangle (module doc, step 2).

    Parameters
    ----------
    hull : VoxelHull
    hull_tris : ndarray, shape (n, 3, 3)
        The hull's surface (world, m).
    K : ndarray, shape (3, 3)
        Camera intrinsics (pixels).
    poses : sequence of ndarray (4, 4)
        ``X_WC`` of each view.
    masks : sequence of ndarray (H, W) bool
        The silhouettes the hull was carved with.
    reach : float
        How far along each ray (m, both ways) the hull is searched.
    table_z : float, optional
        Height (m, world) of the table the object stands on. A triangle facing down
        (within 30 degrees) with all its corners within a voxel of it is bounded by the
        voxel alone: no outline passes under the object, but the object's bottom is on
        the table, so along the triangle's normal the truth is there or nowhere (where
        the hull's footprint is wider than the object's the error is sideways, which no
        prism height describes).

    Returns
    -------
    ndarray, shape (n,), float64
        The bound (m) plus one voxel; ``reach`` plus a voxel where no view's outline
        passes through the triangle's centroid (and it is not on the table).
    """
    from scipy import ndimage

    T = np.asarray(hull_tris, dtype=np.float64).reshape(-1, 3, 3)
    if len(poses) != len(masks):
        raise ValueError(f"hull_bound needs one mask per pose, got {len(poses)} poses "
                         f"and {len(masks)} masks")
    c = T.mean(axis=1)
    best = np.full(len(c), float(reach))
    for X_WC, m in zip(poses, masks, strict=True):
        m = np.asarray(m, dtype=bool)
        signed = np.where(m, ndimage.distance_transform_edt(m),
                          -ndimage.distance_transform_edt(~m))
        X_CW = np.linalg.inv(X_WC)
        p_C = c @ X_CW[:3, :3].T + X_CW[:3, 3]
        z = np.maximum(p_C[:, 2], 1e-6)
        uv = (p_C @ K.T)[:, :2] / z[:, None]
        h, w = m.shape
        u = np.clip(np.rint(uv[:, 0]).astype(np.int64), 0, w - 1)
        v = np.clip(np.rint(uv[:, 1]).astype(np.int64), 0, h - 1)
        # on this view's outline: within a voxel's projection and a pixel of it
        on = (p_C[:, 2] > 0) & (np.abs(signed[v, u]) <= hull.voxel * K[0, 0] / z + 1.0)
        if not on.any():
            continue
        d = c[on] - X_WC[:3, 3]
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        best[on] = np.minimum(best[on], extent_along(hull, c[on], d, reach))
    if table_z is not None and len(T):
        down = triangle_normals(T)[:, 2] <= -np.cos(np.radians(30.0))
        on_table = np.all(np.abs(T[:, :, 2] - float(table_z)) <= hull.voxel, axis=1)
        best[down & on_table] = 0.0
    return best + hull.voxel


def grazing_deg(points: np.ndarray, normals: np.ndarray, eyes: np.ndarray) -> np.ndarray:
    """The smallest angle (degrees) between each surface element (points (n, 3) with unit
    normals (n, 3), m) and the rays to it from the camera centres ``eyes`` (k, 3): 0 where
    some view sees it edge-on; 90 for no view."""
    if len(eyes) == 0:
        return np.full(len(points), 90.0)
    d = np.asarray(points)[:, None, :] - np.asarray(eyes)[None, :, :]
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    s = np.abs(np.einsum("nk,nvk->nv", np.asarray(normals), d)).min(axis=1)
    return np.degrees(np.arcsin(np.clip(s, 0.0, 1.0)))


def facing(points: np.ndarray, normals: np.ndarray, eyes: np.ndarray) -> np.ndarray:
    """Whether some camera centre of ``eyes`` (k, 3) sees the front of each surface
    element (points (n, 3) with unit outward normals (n, 3), m): (n,) bool."""
    d = np.asarray(eyes).reshape(1, -1, 3) - np.asarray(points)[:, None, :]
    return (np.einsum("nk,nvk->nv", np.asarray(normals), d) > 0).any(axis=1)


def agree_with_hull(tris: np.ndarray, fields: HullFields, slack: float, depth: float,
                    normals=None, eyes=None, unseen_deg: float = 90.0,
                    sure=None, bound=None) -> np.ndarray:
    """Which triangles (n,) bool agree with the hull (module doc, step 3).

    Depths are :meth:`HullFields.signed` distances (m) to the hull's half-way surface.
    A triangle agrees when its centroid is at most ``slack`` outside it, two thirds of
    its corners at most ``2 slack``, and its centroid at most ``depth`` deep; or deeper
    where no view sees it within ``unseen_deg`` of edge-on (:func:`grazing_deg` of its
    ``normals`` (n, 3) from the camera centres ``eyes`` (k, 3)), some view sees its
    front (:func:`facing`), and it is no deeper than ``bound`` (n,) (m; the hull's own
    error bound there, when given): the cones leave an excess there that no outline
    bounds; or where ``sure`` (n,) bool says vision's face is unambiguous, (with
    ``normals`` and ``eyes``) some view sees its front, and it is within ``bound`` too.
    """
    T = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    if slack < 0 or depth < 0:
        raise ValueError(f"slack and depth must be >= 0 m, got {slack} and {depth}")
    c = T.mean(axis=1)
    s_c = fields.signed(c)
    s_v = fields.signed(T.reshape(-1, 3)).reshape(-1, 3)
    shallow = s_c <= depth
    seen = eyes is not None and normals is not None
    front = facing(c, normals, eyes) if seen else np.ones(len(T), bool)
    if bound is not None:  # no deeper than the hull's own error there
        front &= s_c <= np.asarray(bound, dtype=np.float64)
    if seen and unseen_deg < 90.0:
        unseen = grazing_deg(c, normals, np.asarray(eyes).reshape(-1, 3)) >= unseen_deg
        shallow |= unseen & front
    if sure is not None:
        shallow |= np.asarray(sure, dtype=bool) & front
    return (s_c >= -slack) & ((s_v >= -2 * slack).mean(axis=1) >= 2 / 3) & shallow


@dataclass
class FusedModel:
    """The patch model perception hands on (module doc).

    Attributes
    ----------
    triangles : ndarray, shape (n, 3, 3)
        World frame, m, counterclockwise from outside.
    normals : ndarray, shape (n, 3)
        Outward unit normals.
    uncertainty : ndarray, shape (n,)
        Prism heights, m.
    from_hull : ndarray, shape (n,), bool
        The triangles that are the hull's surface (the rest are vision's patches).
    vision_dropped : int
        Vision triangles (after splitting) that disagreed with the hull or lay behind the
        contour strips.
    from_contours : ndarray, shape (n,), bool, or None
        The triangles that are contour generators' strips (None: all False).
    """

    triangles: np.ndarray
    normals: np.ndarray
    uncertainty: np.ndarray
    from_hull: np.ndarray
    vision_dropped: int = 0
    from_contours: np.ndarray | None = None

    def __post_init__(self):
        if self.from_contours is None:
            self.from_contours = np.zeros(len(self.triangles), bool)

    def __len__(self) -> int:
        return len(self.triangles)


def _kept_vision(patches, fields, piece, slack, depth, eyes, unseen_deg, H, prism,
                 photo=None):
    """The vision patches that agree with the hull: ``(triangles, normals, heights,
    dropped, sure)``, a parent kept whole when all its pieces agree; ``sure`` marks those
    of unambiguous faces. A piece deeper than the band may lie as deep as the ``prism``
    (n,) of the hull triangle ``H`` (n, 3, 3) nearest its centroid. With ``photo`` a
    piece more than ``compare`` (m) deep stays only where the images prefer it to the
    hull (:func:`perception.hull.photo.prefer_vision`, seen past the other kept pieces
    and the ``occluders`` (m, 3, 3)), one more than ``below`` deep also only where its
    grey-level spread is at most ``limit``."""
    from scipy.spatial import cKDTree

    T, parent = split_long_edges(patches.triangles, piece)
    sure = unambiguous(patches)
    bound = prism[cKDTree(H.mean(axis=1)).query(T.mean(axis=1))[1]]
    ok = agree_with_hull(T, fields, slack, depth, patches.normals[parent], eyes, unseen_deg,
                         sure[parent], bound)
    if photo is not None:  # (K, poses, images, masks, limit, below, compare, occluders)
        from graspsense.perception.hull.photo import prefer_vision

        K, poses, images, masks, limit, below, compare, more = photo
        s = fields.signed(T.mean(axis=1))
        test = np.flatnonzero(ok & (s > min(compare, below)))
        ok[test] = prefer_vision(T[test].mean(axis=1), patches.normals[parent[test]], s[test],
                                 sure[parent[test]], K, poses, images, masks,
                                 occluders=np.concatenate([T[ok], more]),
                                 limit=np.where(s[test] > below, limit, np.inf),
                                 compare=s[test] > compare)
    n_kids = np.bincount(parent, minlength=len(patches))
    n_ok = np.bincount(parent[ok], minlength=len(patches))
    whole = n_ok == n_kids
    part = ok & ~whole[parent]
    tris = np.concatenate([patches.triangles[whole], T[part]])
    src = np.concatenate([np.flatnonzero(whole), parent[part]])
    return (tris, patches.normals[src], patches.uncertainty[src], int((~ok).sum()),
            sure[src])


def inward_extent(hull: VoxelHull, points: np.ndarray, normals: np.ndarray,
                  reach: float = 0.12) -> np.ndarray:
    """How far (m) the hull goes in from each surface point (n, 3) against its outward
    normal (n, 3), sampled every voxel from a voxel in, up to ``reach``: (n,)."""
    steps = np.arange(1, int(reach / hull.voxel) + 1) * hull.voxel
    inside = _inside_along(hull, points, -normals, steps)
    first_out = np.where(inside.all(axis=1), len(steps), np.argmin(inside, axis=1))
    return np.r_[0.0, steps][first_out]


def _behind_strips(V, Vn, S, Sn, offset, radius=8e-3, within_deg=30.0):
    """Which vision triangles (n,) bool lie behind the contour strips: the strips within
    ``radius`` of the centroid facing within ``within_deg`` of its normal lie, on median,
    more than ``offset`` (m) out along that normal from its plane (a plane proposed
    through the object, under the surface the outlines saw)."""
    from scipy.spatial import cKDTree

    c, sc = V.mean(axis=1), S.mean(axis=1)
    out = np.zeros(len(V), bool)
    if not len(sc):
        return out
    near = cKDTree(sc).query_ball_point(c, radius)
    cos = np.cos(np.radians(within_deg))
    for i, idx in enumerate(near):
        if not idx:
            continue
        idx = np.asarray(idx)
        same = idx[Sn[idx] @ Vn[i] > cos]
        if len(same):
            out[i] = np.median((sc[same] - c[i]) @ Vn[i]) > offset
    return out


def _near(H, tris, gap):
    """Which triangles of ``H`` (n,) bool have all three corners within ``gap`` of
    ``tris`` (one whose centroid alone is near overhangs the patch's border: dropping it
    opens a hole there)."""
    from graspsense.perception.hull.mesh import distance_to_triangles

    if not len(tris):
        return np.zeros(len(H), bool)
    return np.all(distance_to_triangles(H.reshape(-1, 3), tris).reshape(-1, 3) <= gap,
                  axis=1)


def _inward_hits(H, hull, vision, vision_normals, gap, points):
    """How many of the ``points`` (n, k, 3) of each hull triangle of ``H`` (n, 3, 3) meet,
    along the triangle's inward normal and within the hull, a vision patch facing the
    same way (one facing the other way is the far side of the object): (n,) int."""
    from graspsense.modeling.base.rays import TrianglePlanes

    n = triangle_normals(H)
    reach = np.maximum(inward_extent(hull, H.mean(axis=1), n), gap)
    k = points.shape[1]
    N = np.repeat(n, k, axis=0)
    P = points.reshape(-1, 3)
    cross, _ = TrianglePlanes(vision).crossings(P + 1e-4 * N,
                                                P - np.repeat(reach, k)[:, None] * N)
    return (cross & (N @ vision_normals.T > 0)).any(axis=1).reshape(-1, k).sum(axis=1)


def _explained(H, hull, vision, vision_normals, gap):
    """The hull's surface less what vision explains (module doc, step 4), and how far
    each piece of it may be off: ``(triangles, index)``, ``index`` (m,) the hull triangle
    each comes from. A triangle goes when all its corners are within ``gap`` of vision,
    or when the inward rays from its centroid and its corners (drawn a tenth of the way
    in) all meet a vision patch; one only partly over vision is split to pieces of
    ``2 gap`` and those whose centroid's ray meets none stay (left whole, it would stand
    in front of vision; dropped, a hole would open beside it)."""
    out = _near(H, vision, gap)
    idx = np.flatnonzero(~out)
    part = np.zeros(len(H), bool)
    if len(idx):
        c = H[idx].mean(axis=1, keepdims=True)
        hits = _inward_hits(H[idx], hull, vision, vision_normals, gap,
                            np.concatenate([c, 0.9 * H[idx] + 0.1 * c], axis=1))
        out[idx] = hits == 4
        part[idx] = (hits > 0) & (hits < 4)
    whole = ~out & ~part
    pieces, parent = split_long_edges(H[part], 2 * gap)
    if len(pieces):
        parent = np.flatnonzero(part)[parent]
        stay = ~_near(pieces, vision, gap)
        stay[stay] = _inward_hits(pieces[stay], hull, vision, vision_normals, gap,
                                  pieces[stay].mean(axis=1, keepdims=True)) == 0
        pieces, parent = pieces[stay], parent[stay]
    return (np.concatenate([H[whole], pieces]),
            np.concatenate([np.flatnonzero(whole), parent]).astype(np.int64))


@dataclass(frozen=True)
class StripRules:
    """How the contour generators' strips join the model (:func:`fuse_with_hull`).

    Attributes
    ----------
    gap : float
        A hull triangle whose centroid, or every corner, is this close (m) to a kept strip
        is explained by it. Only nearness counts for strips, not the inward normal as for
        vision's patches: the strips are narrow bands all round the object, so nearly
        every hull triangle's inward normal meets one, and the hull between them went
        (on four development objects, hull and strips alone lost 0.02-0.12 of recall).
        Half a voxel: on those four the model's F@2% was from 0.001 lower to 0.004 higher
        than at 2 mm, its Chamfer the same to 0.04% of the diagonal lower.
    veto : float or None
        A vision piece gives way to the strips when those near it (8 mm) facing its way
        (30 degrees) lie, on median, more than this (m) out along its normal from its
        plane: a plane proposed through the object, under the surface the outlines saw.
        On four development objects, of the vision area more than 2% of the diagonal off
        the truth 13-96% had its strips more than 1.5 mm out, of the rest 4-33% (the
        33% mostly within 2-3 mm of the truth, where the hull does as well); the model's
        F@2% went from 0.953, 0.971, 0.981, 0.946 to 0.954, 0.974, 0.993, 0.958 (0.953,
        0.974, 0.991, 0.954 at 2.5 mm; 0.952, 0.973, 0.993, 0.958 at 1 mm). None: no veto.
    redundant : float or None
        A strip this close (m) to a kept piece of an unambiguous face (a polyhedron's,
        :func:`~graspsense.perception.faces.patches.unambiguous`) is left out: the face is
        the better surface there, and on a polyhedron the outlines' corners slide from
        edge to edge between views, so the strips cut across them. On the catalogue's
        square prism, hexagonal prism and box the strips took the Chamfer from 0.050,
        0.064, 0.066% of the diagonal to 0.057, 0.091, 0.081%; with this rule at one voxel
        it stays 0.050, 0.063, 0.066%, the cylinder keeps its gain (0.722 to 0.697%) and
        four development objects most of theirs (their faces are mostly ambiguous: planes
        through curved surfaces). None: every strip stays.
    """

    gap: float = 1e-3
    veto: float | None = 1.5e-3
    redundant: float | None = 2e-3


def fuse_with_hull(patches, hull: VoxelHull, K: np.ndarray, poses, masks,
                   target: int = 800, piece: float = 12e-3, gap: float = tol.HOLE_GAP,
                   depth_voxels: float = 1.0, unseen_deg: float = 15.0,
                   strips=None, strip_rules: StripRules | None = None,
                   slack_voxels: float = 0.5, table_z: float | None = None,
                   images=None, photo: float = 3.0, photo_voxels: float = 1.0,
                   compare_voxels: float = 0.5) -> FusedModel:
    """The hull's surface with vision's patches where they agree with it (module doc).

    Parameters
    ----------
    patches : PatchMesh
        Perception's faces, strips and closed support face (world, m).
    hull : VoxelHull
        The visual hull they are checked against.
    K, poses, masks, table_z
        The camera, ``X_WC`` per view, the silhouettes and the table's height (m, world;
        optional) for :func:`hull_bound`.
    target : int
        Triangles of the hull's surface (decimated marching cubes).
    piece : float
        Longest edge (m) vision patches are split to before the test.
    gap : float
        A hull triangle with all its corners this close (m) to kept vision gives way.
    depth_voxels : float
        How deep inside the hull's half-way surface (voxels) a vision patch or a strip
        may lie ...
    unseen_deg : float
        ... unless no view sees it within this angle (degrees) of edge-on (module doc).
    slack_voxels : float
        How far outside that surface (voxels) they may lie.
    strips : ContourStrips, optional
        The contour generators' strips (:func:`perception.contours.strips.contour_strips`):
        surface the outlines saw directly. Those that agree join by ``strip_rules``.
    strip_rules : StripRules, optional
        How (:class:`StripRules`; its defaults when None).
    images : sequence of ndarray (H, W, 3), optional
        The views' images: a vision piece more than ``compare_voxels`` deep then needs
        them to prefer it to the hull, and one more than ``photo_voxels`` deep (the
        band's depth) a grey level spread of at most ``photo`` (module doc, step 3).

    Returns
    -------
    FusedModel
    """
    from graspsense.perception.hull.mesh import hull_triangles

    _check_sizes(piece, gap, slack_voxels, depth_voxels, images,
                 (photo, photo_voxels, compare_voxels), poses)
    rules = strip_rules or StripRules()
    H = hull_triangles(hull, target=target) if hull.occupied.any() else np.zeros((0, 3, 3))
    prism = hull_bound(hull, H, K, poses, masks, table_z=table_z) if len(H) else np.zeros(0)
    band = (slack_voxels * hull.voxel, depth_voxels * hull.voxel)
    fields = hull_fields(hull) if len(H) else None
    test = None if images is None else (K, poses, images, masks, photo, photo_voxels * hull.voxel,
                                        compare_voxels * hull.voxel)
    has_strips = bool(strips is not None and len(strips) and len(H))
    strip_ok = agree_with_hull(strips.triangles, fields, *band) if has_strips else None
    V, Vn, Vu, dropped, sure = _vision(
        patches, fields, piece, band, poses, unseen_deg, H, prism, test,
        strips.triangles[strip_ok] if has_strips else np.zeros((0, 3, 3)))
    S = None
    if has_strips:
        S, behind = _agreeing_strips(strips, strip_ok, V, Vn, sure, rules)
        dropped += int(behind.sum())
        V, Vn, Vu = V[~behind], Vn[~behind], Vu[~behind]
    Hk, src = _hull_left(H, hull, V, Vn, gap, S, rules)
    n_vision = len(V)
    if S is not None:
        V, Vn, Vu = (np.concatenate([V, S[0]]), np.concatenate([Vn, S[1]]),
                     np.concatenate([Vu, S[2]]))
    return FusedModel(np.concatenate([V, Hk]),
                      np.concatenate([Vn, triangle_normals(Hk)]),
                      np.concatenate([Vu, prism[src]]),
                      np.r_[np.zeros(len(V), bool), np.ones(len(Hk), bool)],
                      vision_dropped=dropped,
                      from_contours=np.r_[np.zeros(n_vision, bool),
                                          np.ones(len(V) - n_vision, bool),
                                          np.zeros(len(Hk), bool)])


def _check_sizes(piece, gap, slack_voxels, depth_voxels, images, photos, poses):
    """:func:`fuse_with_hull`'s sizes, or a ValueError naming the one that is wrong."""
    if piece <= 0 or gap <= 0:
        raise ValueError(f"piece and gap must be positive, got {piece} and {gap}")
    if images is not None and (not all(x >= 0 for x in photos) or len(images) != len(poses)):
        raise ValueError(f"photo, photo_voxels and compare_voxels must be >= 0 with one image "
                         f"per pose, got {', '.join(map(str, photos))} and {len(images)} "
                         f"images for {len(poses)} poses")
    if slack_voxels < 0 or depth_voxels < 0:
        raise ValueError(f"slack_voxels and depth_voxels must be >= 0, got {slack_voxels} "
                         f"and {depth_voxels}")


def _vision(patches, fields, piece, band, poses, unseen_deg, H, prism, test, seen_strips):
    """The vision patches kept (:func:`_kept_vision`, the photo ``test`` seeing past the
    strips that agree, ``seen_strips`` (m, 3, 3); all of them without a hull):
    ``(triangles, normals, heights, dropped, sure)``."""
    if patches is None or not len(patches):
        return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0), 0, np.zeros(0, bool)
    if not len(H):
        return (patches.triangles, patches.normals, patches.uncertainty, 0,
                np.zeros(len(patches), bool))
    test = None if test is None else (*test, seen_strips)
    eyes = np.array([X[:3, 3] for X in poses]).reshape(-1, 3)
    return _kept_vision(patches, fields, piece, *band, eyes, unseen_deg, H, prism, test)


def _hull_left(H, hull, V, Vn, gap, S, rules):
    """The hull's surface that neither vision ``V`` (:func:`_explained`) nor the kept
    strips ``S`` (within ``rules.gap``) explain: ``(triangles, index into H)``."""
    if len(V) and len(H):
        Hk, src = _explained(H, hull, V, Vn, gap)
    else:
        Hk, src = H, np.arange(len(H))
    if S is not None:
        far = ~_near(Hk, S[0], rules.gap)
        Hk, src = Hk[far], src[far]
    return Hk, src


def _agreeing_strips(strips, ok, V, Vn, sure, rules):
    """The strips that agree with the hull (``ok`` (m,) bool, :func:`agree_with_hull` in
    the band), less those ``rules.redundant`` leaves out (``(triangles, normals,
    heights)``), and which vision triangles (n,) bool lie behind them (``rules.veto``)."""
    S = (strips.triangles[ok], strips.normals[ok], strips.uncertainty[ok])
    behind = np.zeros(len(V), bool)
    if rules.veto is not None and len(V):
        behind = _behind_strips(V, Vn, S[0], S[1], rules.veto)
    face = sure & ~behind
    if rules.redundant is not None and face.any():  # a polyhedron's face stays
        own = ~_near(S[0], V[face], rules.redundant)
        S = (S[0][own], S[1][own], S[2][own])
    return S, behind
