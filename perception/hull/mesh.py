"""The visual hull as triangles, and the holes of a patch model it fills (docs/design.md
section 8, stage 6).

Perception's faces and strips cover what the lines saw; a face no line bounded (a side
seen only at grazing angles, a curved stretch between two contour generators) is a hole
in the patch model, and a planner cannot put a contact where the surface is missing. The
visual hull is there everywhere: the surface lies inside every silhouette cone. So:

1. :func:`hull_triangles`: the occupied voxels (a float grid, lightly smoothed so that
   the stair steps of the carving do not become the normals) through marching cubes at
   the half level, decimated to a few hundred triangles; outward, counterclockwise
   seen from outside, world frame (m).
2. :func:`fill_holes`: the hull triangles that lie farther than ``gap`` from every patch
   (at their centroid and corners) and that no patch hides from the model's centre (the
   segment from the centre to the triangle crosses no patch: a hull triangle outside a
   seen face is the hull's over-estimate there, not a hole), i.e. where the patch model
   has no surface; they join
   it with provenance ``hull`` and a prism height of :data:`tolerances.HULL_PRISM`
   (a visual hull over-estimates the object by up to a few voxels where the views are
   sparse; touch takes that uncertainty away where it matters).
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.geometry import sample_surface, triangle_areas
from graspsense.modeling.base.rays import TrianglePlanes
from graspsense.perception.hull.silhouettes import VoxelHull

__all__ = ["hull_triangles", "fill_holes"]


def hull_triangles(hull: VoxelHull, target: int = 200, smooth: float = 1.0) -> np.ndarray:
    """Triangles (n, 3, 3) of the hull's surface, outward (world, m).

    Parameters
    ----------
    hull : VoxelHull
    target : int
        Triangle count to decimate to (quadric decimation, Open3D).
    smooth : float
        Gaussian sigma (voxels) applied to the occupancy before the iso-surface.

    Returns
    -------
    ndarray, shape (n, 3, 3), float64
        Empty (0, 3, 3) when the hull is empty.
    """
    from scipy.ndimage import gaussian_filter
    from skimage.measure import marching_cubes

    if target < 4:
        raise ValueError(f"target must be at least 4 triangles, got {target}")
    occ = np.asarray(hull.occupied, dtype=bool)
    if not occ.any():
        return np.zeros((0, 3, 3))
    idx = np.argwhere(occ)
    lo = np.maximum(idx.min(0) - 3, 0)
    hi = np.minimum(idx.max(0) + 4, np.array(occ.shape))
    # padded with empty voxels all round, so the surface closes (also on the table)
    sub = np.pad(occ[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], 2).astype(np.float64)
    field = gaussian_filter(sub, smooth) if smooth > 0 else sub
    verts, faces, _, _ = marching_cubes(field, level=0.5)
    verts = hull.origin + (verts - 2 + lo) * hull.voxel
    tris = verts[faces]
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(verts),
                                     o3d.utility.Vector3iVector(faces.astype(np.int32)))
    if len(faces) > target:
        mesh = mesh.simplify_quadric_decimation(int(target))
        mesh.remove_degenerate_triangles()
        mesh.remove_unreferenced_vertices()
        tris = np.asarray(mesh.vertices)[np.asarray(mesh.triangles)]
    tris = tris[triangle_areas(tris) > 1e-10]
    # orient outward: the occupancy gradient points in, the normal must point out
    c = tris.mean(1)
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    probe = c + 1.5 * hull.voxel * n
    flip = hull.contains(probe) & ~hull.contains(c - 1.5 * hull.voxel * n)
    tris[flip] = tris[flip][:, ::-1]
    return tris


def _distance_to_triangles(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Distance (m,) of each point (m, 3) to the nearest triangle of (k, 3, 3)."""
    from scipy.spatial import cKDTree

    if len(tris) == 0:
        return np.full(len(points), np.inf)
    # dense samples of the patches; the gap tested is several times their spacing
    area = float(triangle_areas(tris).sum())
    n = int(np.clip(area / (1e-3) ** 2, 2000, 200_000))
    samples = np.concatenate([sample_surface(tris, n, np.random.default_rng(0)),
                              tris.reshape(-1, 3)])
    d, _ = cKDTree(samples).query(points)
    return d


def fill_holes(patch_triangles: np.ndarray, hull_tris: np.ndarray,
               gap: float = tol.HOLE_GAP, center=None) -> np.ndarray:
    """Which hull triangles (k,) bool lie where the patch model has no surface.

    A hull triangle fills a hole when its centroid and all three corners are farther than
    ``gap`` (m) from every patch triangle of ``patch_triangles`` (n, 3, 3), and the
    segment from ``center`` (3,) (default: the mean of the patch corners) to its centroid
    crosses no patch.
    """
    h = np.asarray(hull_tris, dtype=np.float64).reshape(-1, 3, 3)
    if gap <= 0:
        raise ValueError(f"gap must be positive, got {gap}")
    if len(h) == 0:
        return np.zeros(0, dtype=bool)
    pts = np.concatenate([h.mean(1), h.reshape(-1, 3)])
    d = _distance_to_triangles(pts, np.asarray(patch_triangles, dtype=np.float64))
    dc = d[:len(h)]
    dv = d[len(h):].reshape(-1, 3)
    keep = (dc > gap) & np.all(dv > 0.5 * gap, axis=1)
    P = np.asarray(patch_triangles, dtype=np.float64).reshape(-1, 3, 3)
    if len(P) and keep.any():
        c = P.reshape(-1, 3).mean(0) if center is None else np.asarray(center, float)
        idx = np.flatnonzero(keep)
        # the segment from the centre to each centroid, short of its last 1%
        cross, _ = TrianglePlanes(P).crossings(c, h[idx].mean(1), 0.0, 0.99, closed=False)
        keep[idx] = ~cross.any(axis=1)
    return keep
