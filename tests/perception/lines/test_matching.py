"""perception.lines.matching: the fundamental matrix and one-to-one epipolar matching."""

import numpy as np

from graspsense.perception.dataset.runs import CameraModel
from graspsense.perception.lines.matching import epipolar_overlap, fundamental, match_segments
from graspsense.perception.lines.segments import Segments
from graspsense.sim.camera import look_at

CAM = CameraModel.from_fov(50, 640, 480)
X1 = look_at([0.4, 0.0, 0.15], [0, 0, 0.03])
X2 = look_at([0.38, 0.12, 0.15], [0, 0, 0.03])


def _project(X, P):
    Xc = np.linalg.inv(X)
    pc = P @ Xc[:3, :3].T + Xc[:3, 3]
    return CAM.project(pc)


def _segments(X, ends, shades):
    a = _project(X, ends[:, 0])
    b = _project(X, ends[:, 1])
    return Segments(a, b, shades[:, 0].astype(float), shades[:, 1].astype(float))


# 3-D segments: a box's edges and a marking, in metres
ENDS = np.array([
    [[0.05, -0.03, 0.0], [0.05, 0.03, 0.0]],
    [[0.05, 0.03, 0.0], [0.05, 0.03, 0.04]],
    [[0.05, -0.03, 0.04], [-0.05, -0.03, 0.04]],
    [[0.05, -0.03, 0.0], [0.05, -0.03, 0.04]],
    [[-0.02, 0.0, 0.04], [0.03, 0.02, 0.04]],
])
SHADES = np.array([[200, 60], [180, 50], [150, 90], [210, 40], [120, 30]])


def test_fundamental_satisfies_the_epipolar_constraint(rng):
    F = fundamental(CAM.K, X1, X2)
    P = rng.uniform(-0.05, 0.05, (20, 3)) + [0, 0, 0.03]
    x1 = np.c_[_project(X1, P), np.ones(20)]
    x2 = np.c_[_project(X2, P), np.ones(20)]
    r = np.einsum("ij,jk,ik->i", x2, F, x1)
    assert np.max(np.abs(r)) < 1e-9
    assert np.linalg.matrix_rank(F, tol=1e-9) == 2


def test_true_correspondences_overlap_fully():
    s1, s2 = _segments(X1, ENDS, SHADES), _segments(X2, ENDS, SHADES)
    score, pred, _ = epipolar_overlap(fundamental(CAM.K, X1, X2), s1, s2)
    np.testing.assert_allclose(np.diag(score), 1.0, atol=1e-6)
    np.testing.assert_allclose(pred[np.arange(5), np.arange(5), 0], s2.p0, atol=1e-6)


def test_matching_recovers_the_permutation_and_rejects_outliers():
    rng = np.random.default_rng(1)
    perm = rng.permutation(5)
    s1 = _segments(X1, ENDS, SHADES)
    s2 = _segments(X2, ENDS[perm], SHADES[perm])
    m = match_segments(fundamental(CAM.K, X1, X2), s1, s2)
    found = dict(map(tuple, m))
    for i in range(5):
        if i in found:
            assert perm[found[i]] == i
    assert len(found) >= 4  # a segment nearly along its epipolar lines may be skipped
    # an unrelated segment and a wrong-appearance twin find no partner
    s2b = _segments(X2, ENDS[:1], np.array([[40, 220]]))
    assert len(match_segments(fundamental(CAM.K, X1, X2), s1.subset([0]), s2b)) == 0


def test_empty_inputs():
    s = _segments(X1, ENDS, SHADES)
    empty = s.subset(np.zeros(0, int))
    assert match_segments(fundamental(CAM.K, X1, X2), s, empty).shape == (0, 2)
