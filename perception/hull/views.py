"""Next-best views (active vision): the camera positions whose silhouettes would bound
the model where it is least certain.

Where lines and contours say nothing, the model is the visual hull's surface, and its
prism height is :func:`~graspsense.perception.hull.fuse.hull_bound`'s: a hull point lies
on some view's outline, that view's ray through it grazes the object inside the hull,
so the true surface is within the ray's extent inside the hull. A new view bounds a
triangle the same way once the triangle lies on its outline, and then by the extent of
*its* ray through the triangle's centroid inside the hull as it stands. Where that ray
runs a long way inside, the triangle will not be on the new view's outline (the object
is in front of it or behind it) and the bound stays; where the ray grazes the hull there,
the triangle is either on the new outline, bounded that tightly, or outside the new
silhouette and carved away. So

    gain(v) = sum over triangles of area x max(0, bound - (extent_v + voxel))  (m^3)

is what view ``v`` can take off the model's uncertain volume, computed from the hull the
views so far carved and nothing else. :func:`next_best_views` takes views greedily by
gain, each time lowering the bounds to what the chosen view would make them (the
optimistic case: it cannot know which triangles the new outline will pass through).

Perception never moves the camera: the caller proposes the candidate camera centres
(``sim.camera.orbit`` around the hull, say), renders the chosen ones and perceives all
the views together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.checks import check_array
from graspsense.modeling.base.geometry import triangle_areas
from graspsense.modeling.base.reprs import short_repr

__all__ = ["ViewChoice", "ray_extents", "next_best_views"]


@dataclass
class ViewChoice:
    """The views :func:`next_best_views` chose.

    Attributes
    ----------
    chosen : ndarray, shape (k,), int
        Indices into the candidates, in the order taken.
    gains : ndarray, shape (k,)
        The uncertain volume (m^3: area x prism height) each would take off, given the
        ones before it.
    volume_before_m3, volume_after_m3 : float
        The model's uncertain volume now and as the chosen views would leave it (the
        optimistic prediction of the module doc).
    """

    __repr__ = short_repr

    chosen: np.ndarray
    gains: np.ndarray
    volume_before_m3: float
    volume_after_m3: float

    def to_json(self) -> dict:
        return {"chosen": self.chosen.tolist(), "gains_m3": self.gains.tolist(),
                "volume_before_m3": self.volume_before_m3,
                "volume_after_m3": self.volume_after_m3}


def ray_extents(hull, points: np.ndarray, eyes: np.ndarray, reach: float = 0.12) -> np.ndarray:
    """How far (m) the ray from each camera centre through each point runs inside the
    hull, from the point: the largest ``|s|`` (both ways, at most ``reach``) at which the
    point ``s`` along the ray is occupied; 0 where only the point itself is.

    Parameters
    ----------
    hull : VoxelHull
    points : ndarray, shape (n, 3)
        World points (m).
    eyes : ndarray, shape (c, 3)
        Camera centres (world, m).
    reach : float
        The search along each ray (m).

    Returns
    -------
    ndarray, shape (c, n), float64
    """
    from graspsense.perception.hull.fuse import extent_along

    p = check_array(points, "points", (None, 3))
    e = check_array(eyes, "eyes", (None, 3))
    out = np.zeros((len(e), len(p)))
    for i, eye in enumerate(e):
        d = p - eye
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        out[i] = extent_along(hull, p, d, reach)
    return out


def next_best_views(hull, triangles: np.ndarray, bound: np.ndarray, eyes: np.ndarray,
                    k: int, reach: float = 0.12) -> ViewChoice:
    """Choose ``k`` of the candidate camera centres ``eyes``, greedily by gain (module
    doc).

    Parameters
    ----------
    hull : VoxelHull
        The hull the views so far carved.
    triangles : ndarray, shape (n, 3, 3)
        The model's surface (world, m).
    bound : ndarray, shape (n,)
        Each triangle's prism height (m): how far the true surface may be from it.
    eyes : ndarray, shape (c, 3)
        Candidate camera centres (world, m), each looking at the object.
    k : int
        How many to choose, ``1 <= k <= c``.
    reach : float
        The search along each ray (m), as for the bound itself.

    Returns
    -------
    ViewChoice
    """
    T = check_array(triangles, "triangles", (None, 3, 3))
    b = check_array(bound, "bound", (len(T),))
    if np.any(b < 0):
        raise ValueError(f"bound: expected prism heights >= 0 m, got {b.min()}")
    e = check_array(eyes, "eyes", (None, 3))
    if int(k) != k or not 1 <= k <= len(e):
        raise ValueError(f"k must be a whole number from 1 to the {len(e)} candidates, "
                         f"got {k}")
    area = triangle_areas(T)
    after = ray_extents(hull, T.mean(axis=1), e, reach) + hull.voxel  # (c, n)
    left = b.copy()
    chosen, gains = [], []
    for _ in range(int(k)):
        gain = (area[None, :] * np.maximum(left[None, :] - after, 0.0)).sum(axis=1)
        gain[chosen] = -1.0
        v = int(np.argmax(gain))
        chosen.append(v)
        gains.append(float(max(gain[v], 0.0)))
        left = np.minimum(left, after[v])
    return ViewChoice(np.array(chosen, dtype=np.int64), np.array(gains),
                      float(area @ b), float(area @ left))
