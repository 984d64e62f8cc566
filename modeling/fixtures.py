"""Ground-truth objects, vision-like patch models and synthetic touches.

Until perception lands (and afterwards as test fixtures), models start from ground-truth
meshes: :func:`vision_like_model` takes the object's *convex hull* (what silhouettes from
views around a prism can carve, so concavities such as the L's inner corner are missed,
as a visual hull misses them), cuts it into its natural triangles, and perturbs each
patch along its normal by up to ``perturb`` metres, with a prism height that covers the
perturbation. :func:`synthetic_touches` draws probe data from the true surface: points
weighted by area (optionally only inside a region), true outward normals, Gaussian
position noise. Both are seeded.

Objects (metres, footprint centred at the origin, base at z = 0):

==============  ====================================================================
name            object
==============  ====================================================================
``lshape``      the planar L (``modeling.planar.contours``) at 5 cm per unit: 10 cm outer
                sides, 5 cm arms, 6 cm tall; its inner corner is a concavity
``square``      a 10 cm square prism, 6 cm tall
``hexprism``    a regular hexagonal prism, circumradius 5 cm, 6 cm tall
``box``         10 x 6 x 4 cm
``cube``        6 cm cube
``sphere``      radius 5 cm, centred 5 cm above the base (icosphere, 5120 triangles)
==============  ====================================================================
"""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.geometry import sample_surface, triangle_normals
from graspsense.modeling.meshes import box_mesh, prism_mesh, sphere_mesh
from graspsense.modeling.planar.contours import make_contour
from graspsense.modeling.spatial.patches import PatchModel

__all__ = ["OBJECTS", "object_mesh", "vision_like_model", "synthetic_touches", "in_notch"]

OBJECTS = ("lshape", "square", "hexprism", "box", "cube", "sphere")


def object_mesh(name: str) -> np.ndarray:
    """Ground-truth triangles (n, 3, 3) of a fixture object (see the module table)."""
    if name == "lshape":
        return prism_mesh(make_contour("lshape"), 0.05, 0.06)
    if name == "square":
        return prism_mesh(make_contour("square"), 0.05, 0.06)
    if name == "hexprism":
        return prism_mesh(make_contour("ngon:6"), 0.05, 0.06)
    if name == "box":
        return box_mesh((0.10, 0.06, 0.04))
    if name == "cube":
        return box_mesh((0.06, 0.06, 0.06))
    if name == "sphere":
        return sphere_mesh(0.05, 4) + np.array([0.0, 0.0, 0.05])
    raise ValueError(f"unknown fixture object '{name}'; expected one of {', '.join(OBJECTS)}")


def in_notch(points: np.ndarray) -> np.ndarray:
    """Points (n, 3) of the L fixture's inner corner region: its convex hull minus the L."""
    # the L at 5 cm per unit, centred on its centroid (5/6, 5/6) units: the notch is
    # x, y in [1, 2] units, i.e. [1/6, 7/6] x 5 cm about the centroid
    lo, hi = (1 - 5 / 6) * 0.05, (2 - 5 / 6) * 0.05
    x, y = points[:, 0], points[:, 1]
    return (x > lo - 1e-9) & (y > lo - 1e-9) & (x + y < lo + hi + 1e-9) & (x < hi) & (y < hi)


def vision_like_model(truth: np.ndarray, perturb: float = 3e-3, seed: int = 0,
                      margin: float = 1.5) -> PatchModel:
    """A patch model as vision would deliver it: the convex hull, faces perturbed.

    Parameters
    ----------
    truth : ndarray, shape (n, 3, 3)
    perturb : float
        Largest offset (m) of a patch along its normal (uniform in ``[-perturb, perturb]``).
    margin : float
        Prism height = ``margin * perturb`` (the estimate covers its error).
    """
    import trimesh

    rng = np.random.default_rng(seed)
    hull = trimesh.Trimesh(truth.reshape(-1, 3), np.arange(truth.size // 3).reshape(-1, 3),
                           process=True).convex_hull
    tris = np.asarray(hull.vertices)[np.asarray(hull.faces)].astype(np.float64)
    n = triangle_normals(tris)
    off = rng.uniform(-perturb, perturb, len(tris))
    tris = tris + off[:, None, None] * n[:, None, :]
    return PatchModel(tris, margin * perturb, n, 0.0, "vision")


def synthetic_touches(truth: np.ndarray, n: int, seed: int = 0, noise: float = 2e-4,
                      region=None) -> tuple[np.ndarray, np.ndarray]:
    """Probe data from the true surface.

    Parameters
    ----------
    truth : ndarray, shape (k, 3, 3)
    n : int
        Number of touches.
    noise : float
        Standard deviation of the position noise (m).
    region : callable(points (m, 3)) -> bool (m,), optional
        Only touch where this holds (a directed probing campaign).

    Returns
    -------
    points, normals : ndarray, shape (n, 3)
        Touched points (with noise) and true outward normals.
    """
    rng = np.random.default_rng(seed)
    nrm = triangle_normals(truth)
    if region is not None:
        keep = region(truth.mean(axis=1))
        if not np.any(keep):
            raise ValueError("the touch region contains no surface")
        truth, nrm = truth[keep], nrm[keep]
    pts, k = sample_surface(truth, n, rng, return_index=True)
    return pts + rng.normal(0, noise, (n, 3)), nrm[k]

