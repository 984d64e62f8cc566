"""Photo-consistency: whether a surface point looks the same in every view that sees it.

The workcell lights the object from a fixed direction and its materials are diffuse, so
a point of the true surface has one grey level in every view that sees it (to the
renderer's rounding and a little specular). A point proposed *inside* the object (a
plane through it, which the hull cannot rule out) is not on any surface: each view's
ray through it shows whatever true surface lies in front, and those differ from view to
view. :func:`photo_spread` measures the spread of the grey levels over the views that
face a point, see it inside their silhouette and are not blocked by the rest of the
model (``occluders``); the fusion (:mod:`perception.hull.fuse`, step 3) keeps a vision
piece deeper than its band about the hull only where the spread is small.

Measured on 24 development objects (24 views at 640x480; docs/benchmarks.md): of the
deep pieces the fusion's unseen rule kept before this test (seen from all 24 views), the
correct ones (within 2% of the diagonal of the truth) had a median grey-level standard
deviation of 1.8, the wrong ones 4.9. The spread is the median absolute deviation
(scaled by 1.4826 to a standard deviation for Gaussian noise), which a few views that
see a stripe's edge or a highlight do not move: the standard deviation cut the striped
box's top.

A spread alone cannot tell a plane through the object from the surface where the
object's faces are uniformly grey: each view then sees the same grey whatever lies in
front. :func:`prefer_vision` therefore asks the images the comparative question, where
the hull is the other answer: does the piece look more consistent where vision puts it
than at the hull's surface straight out along its normal? Where they tie (nothing in
the images tells the two places apart, or, for a face's piece, less than a grey level)
the face's own evidence decides: an unambiguous face of a polyhedron
(:func:`perception.faces.patches.unambiguous`) keeps its piece, a plane proposed through
a curved surface gives way to the hull.
"""

from __future__ import annotations

import numpy as np

__all__ = ["grey_levels", "photo_spread", "prefer_vision", "MIN_VIEWS", "MAD_TO_SD"]

#: Scale of the median absolute deviation to a standard deviation (Gaussian noise).
MAD_TO_SD = 1.4826

#: Fewer views than this say nothing (:func:`photo_spread`). In the fusion, on 24
#: development objects, the wrong deep area kept went from 30% to 19% with 5 against 3,
#: the right from 71% to 67%, and the catalogue's stayed.
MIN_VIEWS = 5


def grey_levels(images) -> list:
    """Each image (H, W, 3) or (H, W), uint8 or float, as a grey level (H, W) float64
    (the mean of its channels, 0-255)."""
    out = []
    for k, im in enumerate(images):
        a = np.asarray(im, dtype=np.float64)
        if a.ndim == 3:
            a = a.mean(axis=2)
        if a.ndim != 2:
            raise ValueError(f"image {k}: expected shape (H, W, 3) or (H, W), got "
                             f"{np.shape(im)}")
        out.append(a)
    return out


def _visible_to(points, normals, eye, occluders_scene, offset):
    """Whether each point (n, 3) faces ``eye`` (3,) and (with an open3d raycasting
    scene) nothing of the scene lies between them: (n,) bool."""
    d = eye[None, :] - points
    dist = np.linalg.norm(d, axis=1)
    front = np.einsum("nk,nk->n", normals, d) > 0
    if occluders_scene is None or not front.any():
        return front
    import open3d as o3d

    u = d / np.maximum(dist, 1e-12)[:, None]
    rays = np.c_[points + offset * u, u].astype(np.float32)
    t = occluders_scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    return front & ~(t < dist - offset)


def photo_spread(points: np.ndarray, normals: np.ndarray, K: np.ndarray, poses, images,
                 masks, occluders=None, min_views: int = MIN_VIEWS,
                 offset: float = 5e-4) -> tuple[np.ndarray, np.ndarray]:
    """How much the grey level of each surface point varies over the views that see it.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Surface points (world, m).
    normals : ndarray, shape (n, 3)
        Their outward unit normals (world).
    K : ndarray, shape (3, 3)
        Camera intrinsics (pixels).
    poses : sequence of ndarray (4, 4)
        ``X_WC`` of each view (camera looking along its +z).
    images : sequence of ndarray (H, W, 3) or (H, W)
        The views' images (:func:`grey_levels`), one per pose.
    masks : sequence of ndarray (H, W) bool
        The object's silhouette in each view.
    occluders : ndarray, shape (m, 3, 3), optional
        Triangles (world, m) that hide a point from a view when they lie between them
        (the rest of the model): a face in a concavity is seen only from where the
        concavity's walls do not hide it.
    min_views : int
        A point seen by fewer views has an infinite spread (nothing says it is a surface).
    offset : float
        The ray to a camera starts this far (m) from the point, past its own triangle.

    Returns
    -------
    spread : ndarray, shape (n,), float64
        Median absolute deviation of the grey levels (0-255) over the views that see
        the point, scaled to a standard deviation; ``inf`` below ``min_views``.
    views : ndarray, shape (n,), int
        How many views see it: facing its front, its pixel inside the image and the
        silhouette, nothing of ``occluders`` in between.
    """
    P = np.asarray(points, dtype=np.float64)
    N = np.asarray(normals, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or N.shape != P.shape:
        raise ValueError(f"points and normals must both have shape (n, 3), got "
                         f"{np.shape(points)} and {np.shape(normals)}")
    if not len(poses) == len(images) == len(masks):
        raise ValueError(f"expected one image and one mask per pose, got {len(poses)} "
                         f"poses, {len(images)} images and {len(masks)} masks")
    if min_views < 1:
        raise ValueError(f"min_views must be at least 1, got {min_views}")
    from graspsense.modeling.base.rays import open3d_scene

    grey = grey_levels(images)
    scene = open3d_scene(occluders)
    G = np.full((len(P), len(poses)), np.nan)
    for i, (X, g, m) in enumerate(zip(poses, grey, masks, strict=True)):
        if g.shape != np.shape(m):
            raise ValueError(f"view {i}: image {g.shape} and mask {np.shape(m)} differ "
                             "in size")
        X = np.asarray(X, dtype=np.float64)
        p_C = (P - X[:3, 3]) @ X[:3, :3]
        z = p_C[:, 2]
        uvw = p_C @ np.asarray(K, dtype=np.float64).T
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.round(uvw[:, 0] / uvw[:, 2])
            v = np.round(uvw[:, 1] / uvw[:, 2])
        inside = (z > 0) & (u >= 0) & (u < g.shape[1]) & (v >= 0) & (v < g.shape[0])
        ui = np.where(inside, u, 0).astype(np.int64)
        vi = np.where(inside, v, 0).astype(np.int64)
        ok = inside & np.asarray(m, dtype=bool)[vi, ui]
        if ok.any():
            ok[ok] = _visible_to(P[ok], N[ok], X[:3, 3], scene, offset)
        G[ok, i] = g[vi[ok], ui[ok]]
    views = np.isfinite(G).sum(axis=1)
    spread = np.full(len(P), np.inf)
    seen = views >= min_views
    if seen.any():
        Gs = G[seen]
        med = np.nanmedian(Gs, axis=1)
        spread[seen] = MAD_TO_SD * np.nanmedian(np.abs(Gs - med[:, None]), axis=1)
    return spread, views


def prefer_vision(points: np.ndarray, normals: np.ndarray, depths: np.ndarray,
                  sure: np.ndarray, K: np.ndarray, poses, images, masks, occluders=None,
                  limit: float = np.inf, margin: float = 1.0,
                  compare: np.ndarray | None = None) -> np.ndarray:
    """Which vision pieces the images keep against the hull (module doc).

    Parameters
    ----------
    points, normals : ndarray, shape (n, 3)
        The pieces' centroids (world, m) and outward unit normals.
    depths : ndarray, shape (n,)
        How far (m) inside the hull's surface each lies: the hull's answer there is
        ``points + depths * normals``.
    sure : ndarray, shape (n,), bool
        Whether each is a piece of an unambiguous face (ties keep it, and near-ties:
        ``margin``).
    K, poses, images, masks, occluders
        As for :func:`photo_spread`.
    limit : float or ndarray, shape (n,)
        Besides, a piece whose own spread is above this (grey levels) goes.
    margin : float
        A piece of an unambiguous face goes only where the hull's point looks more
        consistent by more than this (grey levels): the median absolute deviation of
        whole grey levels moves in steps of 0.74, and at 0 the catalogue's polyhedra lost
        face pieces to differences of one step (the shipped 12-view run of the 6 cm cube:
        its Chamfer before touch from 0.211 to 0.229 mm).
    compare : ndarray, shape (n,), bool, optional
        Which pieces are compared with the hull (all when None); the others only face
        ``limit``.

    Returns
    -------
    ndarray, shape (n,), bool
        Kept: the piece's spread is below the hull point's, or (``sure``) not above it by
        more than ``margin``; and at most ``limit``. A piece fewer than
        :data:`MIN_VIEWS` views see has an infinite spread: the images cannot judge it,
        and only a finite ``limit`` takes it out (a short orbit sees a true face in a
        concavity past the rest from fewer than five views).
    """
    P = np.asarray(points, dtype=np.float64)
    N = np.asarray(normals, dtype=np.float64)
    d = np.asarray(depths, dtype=np.float64)
    s = np.asarray(sure, dtype=bool)
    c = np.ones(len(P), bool) if compare is None else np.asarray(compare, dtype=bool)
    if d.shape != (len(P),) or s.shape != (len(P),) or c.shape != (len(P),):
        raise ValueError(f"depths, sure and compare must have shape ({len(P)},) like "
                         f"points, got {d.shape}, {s.shape} and {c.shape}")
    if not margin >= 0:
        raise ValueError(f"margin must be >= 0 grey levels, got {margin}")
    grey = grey_levels(images)  # once: photo_spread takes grey (H, W) floats as they are
    here, _ = photo_spread(P, N, K, poses, grey, masks, occluders=occluders)
    there = np.full(len(P), np.inf)
    there[c], _ = photo_spread(P[c] + d[c, None] * N[c], N[c], K, poses, grey, masks,
                               occluders=occluders)
    keep = np.where(s, ~(there < here - margin), here < there) | np.isinf(here) | ~c
    return keep & (here <= limit)
