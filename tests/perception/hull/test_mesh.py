"""The visual hull as triangles, and distances to triangles."""

import numpy as np
import pytest

from graspsense.perception.hull.mesh import distance_to_triangles, hull_triangles
from graspsense.perception.hull.silhouettes import VoxelHull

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


def test_distance_to_triangles_of_a_unit_square():
    # the square z = 0, 0 <= x, y <= 0.02 as two triangles: a point 5 mm above its middle
    # is 5 mm from it, one 3 mm beyond its edge in the plane is 3 mm from it (to within
    # the 1 mm spacing of the samples); no triangles: infinitely far
    sq = np.array([[[0, 0, 0], [0.02, 0, 0], [0.02, 0.02, 0]],
                   [[0, 0, 0], [0.02, 0.02, 0], [0, 0.02, 0]]], dtype=float)
    d = distance_to_triangles(np.array([[0.01, 0.01, 0.005], [0.023, 0.01, 0.0]]), sq)
    assert d[0] == pytest.approx(0.005, abs=5e-4) and d[1] == pytest.approx(0.003, abs=5e-4)
    assert np.isinf(distance_to_triangles(np.zeros((1, 3)), np.zeros((0, 3, 3)))).all()


def test_signed_distance_by_hand():
    # Beyond the grid is empty. A full 5 x 5 x 5 block: along its middle line the centres
    # are 1, 2, 3, 2, 1 voxels from the nearest empty one, so d - 1/2. A row of five with
    # only the first occupied: the empty ones are 1 to 4 voxels from it, so -(d - 1/2).
    from graspsense.perception.hull.mesh import signed_distance

    assert signed_distance(np.ones((5, 5, 5), bool))[2, 2].tolist() == \
        [0.5, 1.5, 2.5, 1.5, 0.5]
    occ = np.array([[[True, False, False, False, False]]])
    assert signed_distance(occ)[0, 0].tolist() == [0.5, -0.5, -1.5, -2.5, -3.5]


def test_hull_triangles_lie_a_quarter_voxel_inside_the_half_way_surface():
    # The box's top centres are at z = 0.02, the first empty ones at 0.022: the half-way
    # surface is at 0.021 and the iso-surface a quarter voxel in, at 0.0205 (the signed
    # distance is linear in z over the middle of the top, so the smoothing keeps it)
    t = hull_triangles(_box_hull(), target=10_000)  # not decimated: the top keeps vertices
    v = t.reshape(-1, 3)
    mid = v[(np.abs(v[:, 0]) < 0.01) & (np.abs(v[:, 1]) < 0.005) & (v[:, 2] > 0.015)]
    assert len(mid) > 0
    assert np.allclose(mid[:, 2], 0.02 + VOX / 2 - 0.25 * VOX, atol=1e-4)
    with pytest.raises(ValueError, match=r"inset must be in \[0, 0.5\) voxels, got 0.5"):
        hull_triangles(_box_hull(), inset=0.5)


def test_a_fin_one_voxel_thick_survives_the_smoothing():
    # A box with a fin: one layer of voxel centres (z = 10 mm) from its +x face (x = 20
    # mm) out to x = 36 mm, 20 mm wide. Across the layer the signed distance is 1/2 at
    # its centres and -1/2 above and below; a Gaussian of 0.75 voxels weighs the offsets
    # -1, 0, 1 by 0.22, 0.53, 0.22 (and +-2 by 0.015), so the fin's centres fall to about
    # 0.5 * 0.53 - 0.5 * 0.47 = 0.03, under the iso level of 0.25: without the thin rule
    # the fin is gone and its tip is 12 mm from the surface (the box's face). With it
    # the fin's centres stay at half way from 0.25 to 0.5 (0.375): its tip is within a
    # voxel of the triangles. The box alone (at least 10 voxels thick everywhere) comes
    # out the same either way.
    box = _box_hull()
    g = box.centres(np.ones_like(box.occupied)).reshape(box.occupied.shape + (3,))
    fin = (np.abs(g[..., 2] - 0.01) < VOX / 2) & (g[..., 0] > 0.02) & \
        (g[..., 0] <= 0.036 + 1e-9) & (np.abs(g[..., 1]) <= 0.01 + 1e-9)
    finned = VoxelHull(box.origin, VOX, box.occupied | fin)
    tip = np.array([[0.034, 0.0, 0.01]])
    gone = distance_to_triangles(tip, hull_triangles(finned, target=2000, thin=0.0))
    kept = distance_to_triangles(tip, hull_triangles(finned, target=2000))
    assert gone[0] > 0.01 and kept[0] < VOX
    np.testing.assert_array_equal(hull_triangles(box, target=200, thin=0.0),
                                  hull_triangles(box, target=200))
    with pytest.raises(ValueError, match="thin must be >= 0 voxels, got -1.0"):
        hull_triangles(box, thin=-1.0)
