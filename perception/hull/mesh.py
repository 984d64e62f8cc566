"""The visual hull as triangles (docs/design.md section 8, stage 6), and distances to a
triangle set; :mod:`graspsense.perception.hull.fuse` builds the model from them.

:func:`hull_triangles` runs the hull's signed distance (:func:`signed_distance`, lightly
smoothed so that the stair steps of the carving do not become the normals) through
marching cubes a quarter of a voxel inside the hull's half-way surface, and decimates them
to a set number of triangles; outward, counterclockwise seen from outside, world frame
(m). :func:`distance_to_triangles` measures how far points
are from a triangle set (through dense samples of it).
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import sample_surface, triangle_areas
from graspsense.perception.hull.silhouettes import VoxelHull

__all__ = ["hull_triangles", "signed_distance", "distance_to_triangles"]


def signed_distance(occupied: np.ndarray) -> np.ndarray:
    """The signed distance (voxels) of every voxel centre of ``occupied`` (a bool grid)
    to the surface half-way between its occupied and its empty centres: positive inside,
    ``d - 1/2`` for an occupied centre ``d`` voxels from the nearest empty one, and
    ``-(d - 1/2)`` for an empty centre ``d`` voxels from the nearest occupied one. Beyond
    the grid is empty. Same shape as ``occupied``, float64."""
    from scipy import ndimage

    occ = np.pad(np.asarray(occupied, dtype=bool), 1)
    inner = (slice(1, -1),) * occ.ndim
    inside = ndimage.distance_transform_edt(occ)[inner]
    outside = ndimage.distance_transform_edt(~occ)[inner]
    return np.where(occ[inner], inside - 0.5, 0.5 - outside)


def hull_triangles(hull: VoxelHull, target: int = 200, smooth: float = 0.75,
                   inset: float = 0.25, thin: float = 1.5) -> np.ndarray:
    """Triangles (n, 3, 3) of the hull's surface, outward (world, m).

    Parameters
    ----------
    hull : VoxelHull
    target : int
        Triangle count to decimate to (quadric decimation, Open3D).
    smooth : float
        Gaussian sigma (voxels) applied to the signed distance before the iso-surface. The
        distance transform of a carved grid is itself stepped, and at 0.5 its steps came
        through as creases: on the 12-view renders of four development objects the hull's
        800 triangles had 71-107 concave creases (over 30 degrees) at 0.5, 12-25 at 0.75
        and 5-15 at 1.0; the grasp planner keeps a fingertip's radius from each, and on
        two of those objects no start was left. At 0.75 and 1.0 the model's F@2% on 12
        development objects was the same as at 0.5 (median 0.973), its Chamfer 0.92% and
        0.94% of the diagonal against 0.89%.
    inset : float
        How far inside the half-way surface (voxels) the iso-surface is taken. The object
        lies inside its hull, so a surface a little inside is nearer it: on the renders of
        24 development objects the F@2% of the hull's surface alone had a median of 0.942
        at 0, 0.966 at 0.25 and 0.961 at 0.45 voxels (the surface points of the hull, the
        centres of its outer voxels, half a voxel in: 0.969, but points, not a surface).
    thin : float
        The smoothing erases parts of the hull thinner than its kernel (a fin one voxel
        thick falls below the iso level). Where no voxel within two of an occupied one is
        more than ``thin`` (voxels) inside, the field there is kept at least half way from
        the iso level to its own unsmoothed value, so the part stays. On the 12-view
        renders of 40 development objects the hull's surface had lost parts that its
        voxels held (on random:135 8% of the true surface was more than 2% of the diagonal
        from it, 0.7% from the voxels); with this the model is at least the hull's F@2% on
        30 of the 40, not 24. It brings back steps where it acts: a median of 46 concave
        creases over 30 degrees on 800 triangles, not 24 (the loop held 72 of 80 runs
        either way). 0: off.

    Returns
    -------
    ndarray, shape (n, 3, 3), float64
        Empty (0, 3, 3) when the hull is empty.
    """
    from skimage.measure import marching_cubes

    if target < 4:
        raise ValueError(f"target must be at least 4 triangles, got {target}")
    if not 0.0 <= inset < 0.5:
        raise ValueError(f"inset must be in [0, 0.5) voxels, got {inset}")
    if not thin >= 0:
        raise ValueError(f"thin must be >= 0 voxels, got {thin}")
    occ = np.asarray(hull.occupied, dtype=bool)
    if not occ.any():
        return np.zeros((0, 3, 3))
    idx = np.argwhere(occ)
    lo = np.maximum(idx.min(0) - 3, 0)
    hi = np.minimum(idx.max(0) + 4, np.array(occ.shape))
    # padded with empty voxels all round, so the surface closes (also on the table)
    sub = np.pad(occ[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], 3)
    field = _smoothed(signed_distance(sub), smooth, inset, thin)
    verts, faces, _, _ = marching_cubes(field, level=float(inset))
    verts = hull.origin + (verts - 3 + lo) * hull.voxel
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
    return _outward(tris, field, (tris.mean(1) - hull.origin) / hull.voxel + 3 - lo)


def _outward(tris: np.ndarray, field: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``tris`` (n, 3, 3) turned to face outward: the signed distance ``field`` falls
    outward, so each normal must point down its gradient, interpolated at ``at`` (n, 3),
    the centroids in the field's voxel coordinates (probing the hull a voxel and a half
    out and in left rounded corners facing in)."""
    from scipy.ndimage import map_coordinates

    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    grad = np.stack([map_coordinates(g, at.T, order=1, mode="nearest")
                     for g in np.gradient(field)], axis=1)
    flip = np.einsum("ij,ij->i", n, grad) > 0
    tris[flip] = tris[flip][:, ::-1]
    return tris


def _smoothed(field: np.ndarray, smooth: float, inset: float, thin: float) -> np.ndarray:
    """The signed distance grid (voxels) smoothed by a Gaussian of ``smooth`` voxels,
    its thin parts held (:func:`hull_triangles`' ``thin``)."""
    if smooth <= 0:
        return field
    from scipy.ndimage import gaussian_filter, maximum_filter

    out = gaussian_filter(field, smooth)
    if thin > 0:
        part = (field > 0) & (maximum_filter(field, size=5) <= thin)
        out[part] = np.maximum(out[part], 0.5 * (inset + field[part]))
    return out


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
