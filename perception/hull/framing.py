"""A camera path that frames the object (active vision), from a first look around it.

The workcell's default orbit has a fixed radius whatever the object: an 8 cm object then
spans a fifth of a 640 x 480 frame, a 3 cm one a few dozen pixels, and a 20 cm one may
leave the frame (and a voxel outside a frame is carved away). :func:`frame_object`
takes the silhouettes of a few first views from known poses (a quick look around, at
any resolution) and:

- carves a coarse visual hull with them (``voxel``, in a ``work_box`` larger than any
  object the workcell takes): its bounding box's centre is the orbit's centre, and the
  diameter ``S`` of the ball about it that holds the hull bounds the object's extent
  seen from any side (the hull of a few views only over-estimates it);
- places the orbit at the distance at which a ball of diameter ``S`` spans ``fill`` of
  the frame's smaller side: ``R = S f / (fill min(W, H))``, ``f`` the focal length in
  pixels; never closer than ``S`` (a camera inside the object sees nothing);
- reports a silhouette that touches its frame's border as ``cut``: the object was larger
  than that view, the hull is cut there, and the caller should look again from farther.

Perception never moves the camera: the caller (the CLI, the loop's live world) renders
the first views and the orbit (``sim.camera.orbit``) with what this returns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.reprs import short_repr

__all__ = ["Framing", "frame_object", "check_fill", "LOOK_BOX"]

#: Where the first look's hull is carved (m): above the table, wider than any object
#: the workcell's orbit could see whole from the first look's distance.
LOOK_BOX = ((-0.3, -0.3, 0.0), (0.3, 0.3, 0.4))


@dataclass
class Framing:
    """Where the orbit should be, from the first look.

    Attributes
    ----------
    centre_W : ndarray, shape (3,)
        The orbit's centre (world, m): the centre of the first look's hull.
    radius : float
        The orbit's radius (m) at which the object spans ``fill`` of the frame.
    size_m : float
        The diameter of the ball about ``centre_W`` that holds the first look's hull (m):
        the object's extent is at most this.
    fill : float
        The share of the frame's smaller side asked for.
    cut : bool
        Some silhouette touched its frame's border (the object is then larger than
        ``size_m`` may say).
    """

    __repr__ = short_repr

    centre_W: np.ndarray
    radius: float
    size_m: float
    fill: float
    cut: bool

    def to_json(self) -> dict:
        """The framing as a run's manifest and the CLI record it."""
        return {"radius_m": self.radius, "centre_m": self.centre_W.tolist(),
                "size_m": self.size_m, "fill": self.fill, "cut": self.cut}


def check_fill(fill, name: str = "fill") -> float:
    """``fill`` as a float in (0, 1], the share of the frame an object should span; a
    ValueError naming ``name`` (the option or argument) otherwise."""
    if not 0.0 < fill <= 1.0:
        raise ValueError(f"{name} must be a share of the frame in (0, 1], got {fill}")
    return float(fill)


def frame_object(K: np.ndarray, poses, masks, fill: float = 0.5, voxel: float = 0.004,
                 work_box=LOOK_BOX) -> Framing:
    """Frame the object from the silhouettes of a first look (module doc).

    Parameters
    ----------
    K : ndarray, shape (3, 3)
        Intrinsics of the look's views (pixels).
    poses : sequence of ndarray (4, 4)
        ``X_WC`` of each view (camera C in world W; +z looks forward).
    masks : sequence of ndarray (H, W), bool
        The object's silhouette in each view.
    fill : float
        Share of the frame's smaller side the object should span, in (0, 1].
    voxel : float
        The coarse hull's voxel (m).
    work_box : ((3,), (3,))
        Where the hull is carved (m).

    Returns
    -------
    Framing

    Raises
    ------
    ValueError
        For a fill outside (0, 1], poses and masks that do not pair up, or silhouettes
        that leave nothing of the work box (no object seen).
    """
    from graspsense.perception.hull.silhouettes import visual_hull

    fill = check_fill(fill)
    if len(poses) == 0 or len(poses) != len(masks):
        raise ValueError(f"frame_object needs one mask per pose and at least one, got "
                         f"{len(poses)} poses and {len(masks)} masks")
    masks = [np.asarray(m, dtype=bool) for m in masks]
    cut = any(m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any() for m in masks)
    hull = visual_hull(K, poses, masks, work_box[0], work_box[1], voxel)
    if not hull.occupied.any():
        raise ValueError("the first look's silhouettes leave nothing of the work box: no "
                         "object to frame")
    c = hull.centres()
    centre = (c.min(axis=0) + c.max(axis=0)) / 2
    size = 2 * float(np.linalg.norm(c - centre, axis=1).max()) + voxel
    h, w = masks[0].shape
    radius = max(size * float(K[0, 0]) / (fill * min(w, h)), size)
    return Framing(centre, float(radius), size, fill, bool(cut))
