"""Silhouettes from the images and the visual hull (stage 6 of docs/design.md section 8).

The workcell's background is known and plain: a run records, per view, the same view of
the empty workcell (``background/NNNN.png``). A pixel belongs to the object where the
frame differs from its background plate by more than ``threshold`` grey levels in some
channel (after a small opening and closing to remove speckle). The default, 6, suits the
noise-free renders of the workcell: at 12, the shaded white of a painted stripe came
within the threshold of the grey table and was lost from the silhouette (27,745 pixels
over 24 views of the striped box, against 40 at 6, with no false pixel at either).

Each silhouette gives a cone from the camera centre; the object lies inside every cone.
:func:`visual_hull` carves a voxel grid with them (a voxel survives when its centre
projects inside every silhouette: every view sees the whole object, as the camera path
is aimed at it); :func:`hull_surface_points` keeps the surviving voxels on the boundary,
for reconstruction metrics.
:func:`silhouette_polygons` turns masks into outline polygons for the visual cones that
touch is checked against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["silhouette", "silhouette_polygons", "VoxelHull", "visual_hull",
           "hull_surface_points"]


def silhouette(image: np.ndarray, background: np.ndarray, threshold: float = 6.0,
               kernel: int = 3) -> np.ndarray:
    """Object mask (H, W) bool: where ``image`` differs from its background plate."""
    import cv2

    a = np.asarray(image, dtype=np.int16)
    b = np.asarray(background, dtype=np.int16)
    if a.shape != b.shape:
        raise ValueError(f"image {a.shape} and background {b.shape} differ in shape")
    diff = np.abs(a - b)
    if diff.ndim == 3:
        diff = diff.max(axis=2)
    m = (diff > threshold).astype(np.uint8)
    if kernel > 1:
        k = np.ones((kernel, kernel), np.uint8)
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, k)
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, k)
    return m.astype(bool)


def silhouette_polygons(mask: np.ndarray) -> np.ndarray:
    """The outline (k, 2) of the largest region of a mask, in pixels (x, y)."""
    import cv2

    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return np.zeros((0, 2))
    c = max(contours, key=cv2.contourArea)
    return c.reshape(-1, 2).astype(np.float64)


@dataclass
class VoxelHull:
    """A carved voxel grid.

    Attributes
    ----------
    origin : ndarray, shape (3,)
        Centre of voxel (0, 0, 0), m.
    voxel : float
        Edge length, m.
    occupied : ndarray, shape (nx, ny, nz), bool
    """

    origin: np.ndarray
    voxel: float
    occupied: np.ndarray

    def centres(self, mask=None) -> np.ndarray:
        idx = np.argwhere(self.occupied if mask is None else mask)
        return self.origin + idx * self.voxel

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether points (n, 3) fall in occupied voxels."""
        idx = np.rint((np.asarray(points) - self.origin) / self.voxel).astype(int)
        shape = np.array(self.occupied.shape)
        ok = np.all((idx >= 0) & (idx < shape), axis=1)
        out = np.zeros(len(idx), dtype=bool)
        out[ok] = self.occupied[tuple(idx[ok].T)]
        return out


def visual_hull(K: np.ndarray, poses, masks, lo, hi, voxel: float = 0.002) -> VoxelHull:
    """Carve the box ``[lo, hi]`` (m) with the silhouette cones of every view.

    Parameters
    ----------
    poses : sequence of ndarray (4, 4)
        ``X_WC`` per view.
    masks : sequence of ndarray (H, W) bool
    """
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    n = np.maximum(np.ceil((hi - lo) / voxel).astype(int) + 1, 1)
    if np.prod(n) > 30_000_000:
        raise ValueError(f"voxel grid {tuple(n)} is too large; use a coarser voxel")
    g = np.stack(np.meshgrid(*[lo[i] + voxel * np.arange(n[i]) for i in range(3)],
                             indexing="ij"), -1).reshape(-1, 3)
    keep = np.ones(len(g), dtype=bool)
    for X, m in zip(poses, masks, strict=True):
        Xc = np.linalg.inv(X)
        pc = g[keep] @ Xc[:3, :3].T + Xc[:3, 3]
        z = pc[:, 2]
        uvw = pc @ K.T
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.rint(uvw[:, 0] / uvw[:, 2]).astype(np.int64, copy=False)
            v = np.rint(uvw[:, 1] / uvw[:, 2]).astype(np.int64, copy=False)
        h, w = m.shape
        inimg = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        # the camera path is aimed at the object, so every view sees all of it: a voxel
        # outside an image is not the object
        inside = np.zeros(len(pc), dtype=bool)
        inside[inimg] = m[v[inimg], u[inimg]]
        idx = np.flatnonzero(keep)
        keep[idx[~inside]] = False
    return VoxelHull(lo, voxel, keep.reshape(tuple(n)))


def hull_surface_points(hull: VoxelHull) -> np.ndarray:
    """Centres (k, 3) of occupied voxels with an empty 6-neighbour: the hull's surface."""
    o = hull.occupied
    p = np.pad(o, 1)
    interior = (p[2:, 1:-1, 1:-1] & p[:-2, 1:-1, 1:-1] & p[1:-1, 2:, 1:-1]
                & p[1:-1, :-2, 1:-1] & p[1:-1, 1:-1, 2:] & p[1:-1, 1:-1, :-2])
    return hull.centres(o & ~interior)
