"""The visual hull as triangles (docs/design.md section 8, stage 6), and distances to a
triangle set; :mod:`graspsense.perception.hull.fuse` builds the model from them.

:func:`hull_triangles` runs the occupied voxels (a float grid, lightly smoothed so that
the stair steps of the carving do not become the normals) through marching cubes at the
half level and decimates them to a set number of triangles; outward, counterclockwise
seen from outside, world frame (m). :func:`distance_to_triangles` measures how far points
are from a triangle set (through dense samples of it).
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import sample_surface, triangle_areas
from graspsense.perception.hull.silhouettes import VoxelHull

__all__ = ["hull_triangles", "distance_to_triangles"]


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


def distance_to_triangles(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Distance (m,) of each point (m, 3) to the nearest triangle of (k, 3, 3), m, to
    within the spacing of the triangles' samples (1 mm, up to 200,000 samples, plus the
    corners); ``inf`` for no triangles."""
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
