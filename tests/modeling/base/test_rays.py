"""modeling.base.rays: first hits and segment crossings, by hand and against a
Moeller-Trumbore reference written here."""

import numpy as np
import pytest

from graspsense.modeling.base.rays import TrianglePlanes

TRI = np.array([[[0.0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]])


def _moeller_trumbore(o, d, tris):
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    pv = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pv)
    ok = np.abs(det) > 1e-18
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tv = o - tris[:, 0]
    u = np.einsum("ij,ij->i", tv, pv) * inv
    qv = np.cross(tv, e1)
    v = (qv @ d) * inv
    t = np.einsum("ij,ij->i", e2, qv) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.where(hit, t, np.inf)


def test_crossings_by_hand():
    # from (0.02, 0.02, 1) down to z = -1 the segment pierces TRI halfway; stopping at
    # z = 0.5 it does not; beside the triangle (x + y > 0.1) neither
    planes = TrianglePlanes(TRI)
    starts = [[0.02, 0.02, 1], [0.02, 0.02, 1], [0.08, 0.08, 1]]
    hit, s = planes.crossings(starts, [[0.02, 0.02, -1], [0.02, 0.02, 0.5], [0.08, 0.08, -1]])
    assert hit[:, 0].tolist() == [True, False, False]
    assert s[0, 0] == pytest.approx(0.5)
    # only the part of the segment asked for counts
    assert not planes.crossings([0.02, 0.02, 1], [0.02, 0.02, -1], 0.0, 0.4)[0].any()


def test_first_hits_against_moeller_trumbore(rng):
    from graspsense.modeling.meshes import box_mesh

    tris = box_mesh((0.1, 0.06, 0.04)) - [0, 0, 0.02]
    planes = TrianglePlanes(tris)
    o = rng.normal(0, 0.2, (300, 3))
    d = -o / np.linalg.norm(o, axis=1, keepdims=True) + rng.normal(0, 0.1, (300, 3))
    t, k = planes.first_hits(np.c_[o, d])
    for i in range(len(o)):
        ref = _moeller_trumbore(o[i], d[i], tris)
        assert t[i] == pytest.approx(ref.min(), rel=1e-9, abs=1e-12) if np.isfinite(
            ref.min()) else np.isinf(t[i])
        if np.isfinite(t[i]):
            assert ref[k[i]] == pytest.approx(t[i], rel=1e-9)
        else:
            assert k[i] == -1


def test_parallel_rays_degenerate_and_empty_triangles_miss():
    planes = TrianglePlanes(np.r_[TRI, np.zeros((1, 3, 3))])
    t, k = planes.first_hits(np.array([[0.02, 0.02, 1, 1, 0, 0], [0.02, 0.02, 1, 0, 0, -1]]))
    assert np.isinf(t[0]) and k[0] == -1 and k[1] == 0 and t[1] == pytest.approx(1.0)
    t, k = TrianglePlanes(np.zeros((0, 3, 3))).first_hits(np.zeros((2, 6)))
    assert np.isinf(t).all() and (k == -1).all()
    hit, s = TrianglePlanes(np.zeros((0, 3, 3))).crossings(np.zeros(3), np.ones((2, 3)))
    assert hit.shape == (2, 0)


def test_open3d_scene_of_triangles_and_of_none():
    import open3d as o3d

    from graspsense.modeling.base.rays import open3d_scene

    # the unit right triangle in z = 0: a point 0.3 above its corner (0.1, 0.1) is 0.3
    # from it, and one at (2, 0, 0) is 1 from its corner (1, 0, 0)
    scene = open3d_scene(np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=float))
    q = o3d.core.Tensor(np.array([[0.1, 0.1, 0.3], [2.0, 0, 0]], dtype=np.float32))
    np.testing.assert_allclose(scene.compute_distance(q).numpy(), [0.3, 1.0], atol=1e-6)
    assert open3d_scene(None) is None and open3d_scene(np.zeros((0, 3, 3))) is None
