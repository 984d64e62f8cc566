"""The visual hull as triangles and the holes of a patch model it fills."""

import numpy as np
import pytest

from graspsense.perception.hull.mesh import fill_holes, hull_triangles
from graspsense.perception.hull.silhouettes import VoxelHull
from graspsense.sim.objects import make_object

VOX = 0.002


def _box_hull(dx=0.04, dy=0.03, dz=0.02, extra_top=0.0) -> VoxelHull:
    # the voxel grid of a box standing on z = 0: centres inside the box are occupied
    lo = np.array([-0.04, -0.04, 0.0])
    n = (41, 41, 26)
    g = lo + VOX * np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), -1)
    occ = (np.abs(g[..., 0]) <= dx / 2) & (np.abs(g[..., 1]) <= dy / 2) & \
        (g[..., 2] <= dz + extra_top)
    return VoxelHull(lo, VOX, occ)


def _normals(t):
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_hull_triangles_of_a_box_are_outward_and_fit_it():
    t = hull_triangles(_box_hull(), target=200)
    assert 0 < len(t) <= 200
    v = t.reshape(-1, 3)
    # the iso-surface at the half level runs between the last occupied centre and the
    # first empty one: within one voxel of the true faces
    assert np.all(v.min(0) > [-0.02 - VOX, -0.015 - VOX, -VOX])
    assert np.all(v.max(0) < [0.02 + VOX, 0.015 + VOX, 0.02 + VOX])
    out = np.einsum("ij,ij->i", _normals(t), t.mean(1) - [0, 0, 0.01])
    assert np.mean(out > 0) > 0.98


def test_hull_triangles_empty_and_bad_target():
    empty = VoxelHull(np.zeros(3), VOX, np.zeros((4, 4, 4), bool))
    assert hull_triangles(empty).shape == (0, 3, 3)
    with pytest.raises(ValueError, match="at least 4 triangles"):
        hull_triangles(_box_hull(), target=2)


def test_fill_holes_covers_exactly_the_missing_face():
    box = make_object("box:0.04,0.03,0.02").triangles
    n = _normals(box)
    without_py = box[n[:, 1] < 0.9]  # perception missed the +y face
    H = hull_triangles(_box_hull(), target=300)
    keep = fill_holes(without_py, H)
    assert keep.any()
    kn = _normals(H[keep])
    # what fills the hole faces +y (rims of the decimated hull bend a little)
    assert np.median(kn[:, 1]) > 0.9
    assert np.all(H[keep].mean(1)[:, 1] > 0.015 - 0.004)
    # nothing where the model already has its faces
    assert not fill_holes(box, H).any()


def test_hull_above_a_seen_face_is_not_a_hole():
    # the hull over-estimates the top by 6 mm (sparse views): hidden behind the top face
    # from the centre, so not a hole, while a missing face still is
    box = make_object("box:0.04,0.03,0.02").triangles
    H = hull_triangles(_box_hull(extra_top=0.006), target=300)
    assert fill_holes(box, H, center=[0, 0, 0.01]).sum() == 0
    n = _normals(box)
    keep = fill_holes(box[n[:, 0] < 0.9], H, center=[0, 0, 0.01])
    assert keep.any() and np.median(_normals(H[keep])[:, 0]) > 0.9


def test_fill_holes_validation_and_empty_input():
    with pytest.raises(ValueError, match="gap must be positive"):
        fill_holes(np.zeros((0, 3, 3)), np.zeros((1, 3, 3)), gap=0.0)
    assert fill_holes(np.zeros((0, 3, 3)), np.zeros((0, 3, 3))).shape == (0,)
    # with no patches at all every hull triangle is a hole
    H = hull_triangles(_box_hull(), target=50)
    assert fill_holes(np.zeros((0, 3, 3)), H).all()
