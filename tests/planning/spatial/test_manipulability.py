"""planning.spatial.manipulability: indices against closed forms, the field and its cache, the
behaviour."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec
from graspsense.planning.spatial.manipulability import (
    build_field,
    finger_index,
    hand_index,
    improve_hand_pose,
    joint_limit_weight,
    load_field,
    principal_axes,
)
from graspsense.planning.spatial.reach import reach


def _two_link(l1, l2, t1, t2):
    # planar two-link finger: x = l1 c1 + l2 c12, y = l1 s1 + l2 s12
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t1 + t2), np.cos(t1 + t2)
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


@pytest.mark.parametrize("t2", [0.3, 1.0, np.pi / 2, 2.5])
def test_two_link_finger_index_is_l1_l2_sin_theta2(t2):
    # the closed form |det J| = l1 l2 |sin theta2| (Yoshikawa), whatever theta1
    J = _two_link(0.05, 0.04, 0.7, t2)
    assert finger_index(J) == pytest.approx(0.05 * 0.04 * abs(np.sin(t2)), rel=1e-12)
    s, axes = principal_axes(J)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=0), s)


def test_a_stretched_finger_is_singular():
    assert finger_index(_two_link(0.05, 0.04, 0.3, 0.0)) == pytest.approx(0.0, abs=1e-15)


def test_joint_limit_weight_at_nominal_and_limits():
    lo, hi = np.array([-0.6, -0.4]), np.array([0.6, 1.7])
    assert joint_limit_weight((lo + hi) / 2, lo, hi) == pytest.approx(1.0)
    # (q - nom) / range = 1/2 at a limit: cos(2 pi / 4) = 0
    assert joint_limit_weight(hi, lo, hi) == pytest.approx(0.0, abs=1e-12)
    assert joint_limit_weight([lo[0], 0.65], lo, hi) == pytest.approx(0.0, abs=1e-12)
    # a quarter range off nominal on one joint: cos(2 pi / 16)
    q = np.array([0.3, 0.65])
    assert joint_limit_weight(q, lo, hi) == pytest.approx(np.cos(2 * np.pi / 16))
    with pytest.raises(ValueError, match="upper > lower"):
        joint_limit_weight([0], [1], [0])


def test_hand_index_is_the_parallel_resistance():
    assert hand_index([2.0, 2.0]) == pytest.approx(1.0)
    assert hand_index([1.0, 2.0, 2.0]) == pytest.approx(0.5)
    assert hand_index([1.0, 0.0]) == 0.0
    with pytest.raises(ValueError, match="non-negative"):
        hand_index([])


def test_the_field_keeps_the_best_bin_and_is_cached_per_hand(tmp_path):
    spec = HandSpec()
    f = build_field(spec, bin_size=0.01, steps=5)
    assert f.index.max() > 0 and f.index.min() >= 0
    v, q = f.lookup(f.origin + 0.01 * np.array(np.unravel_index(np.argmax(f.index),
                                                                f.index.shape)))
    assert v[0] == f.index.max()
    assert f.lookup(np.array([[9.0, 9.0, 9.0]]))[0][0] == 0.0
    a = load_field(spec, tmp_path, bin_size=0.01, steps=5)
    assert len(list(tmp_path.glob("manipulability-*.npz"))) == 1
    b = load_field(spec, tmp_path, bin_size=0.01, steps=5)  # from the cache
    np.testing.assert_array_equal(a.index, b.index)
    load_field(HandSpec(link_lengths=(0.05, 0.05, 0.03)), tmp_path, bin_size=0.01, steps=5)
    assert len(list(tmp_path.glob("manipulability-*.npz"))) == 2  # a new hand, a new field
    # a damaged cache file is rebuilt, not a crash
    (cached,) = [p for p in tmp_path.glob("manipulability-*.npz") if a.key in p.name]
    cached.write_bytes(cached.read_bytes()[:100])
    c = load_field(spec, tmp_path, bin_size=0.01, steps=5)
    np.testing.assert_array_equal(a.index, c.index)
    assert load_field(spec, tmp_path, bin_size=0.01, steps=5).index.shape == a.index.shape


def test_the_behaviour_never_lowers_the_hand_index():
    a = np.radians([0, 120, 240])
    p = np.c_[0.03 * np.cos(a), 0.03 * np.sin(a), np.full(3, 0.03)]
    n = -np.c_[np.cos(a), np.sin(a), np.zeros(3)]
    r = reach(p, n)
    X, q, m, trace = improve_hand_pose(HandSpec(), r.X_OH, p, n, r.assignment, r.joints,
                                       max_iters=5)
    assert trace[-1] == m and np.all(np.diff(trace) >= -1e-15)
    assert m > 0 and all(x is not None for x in q)


def test_holding_contacts_from_many_poses_is_holding_from_each():
    # one IK batch over several palm poses gives each pose's own answer, None where a
    # finger cannot hold its contact (a pose moved far from the contacts)
    from graspsense.modeling.hand import HandSpec, palm_pose_for
    from graspsense.planning.spatial.manipulability import hold_contacts, hold_contacts_many

    spec = HandSpec()
    p = np.array([[0.03, 0, 0.03], [-0.03, 0.012, 0.03], [-0.03, -0.012, 0.03]])
    n_in = -np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    X, assign, sols = palm_pose_for(spec, p, -n_in)
    q0 = [None if s is None else s.q for s in sols]
    far = X.copy()
    far[2, 3] += 0.5
    poses = [X, X @ np.diag([1.0, 1.0, 1.0, 1.0]), far]
    poses[1][:3, 3] += [0.004, -0.003, 0.002]
    many = hold_contacts_many(spec, poses, p, n_in, assign, q0)
    assert many[2] is None
    for Y, got in zip(poses, many, strict=True):
        one = hold_contacts(spec, Y, p, n_in, assign, q0)
        assert (got is None) == (one is None)
        if got is not None:
            for a, b in zip(got, one, strict=True):
                np.testing.assert_allclose(a, b, atol=1e-12)
