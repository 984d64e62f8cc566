"""planning.spatial.pka: the fingers' force axes as wrenches, and the behaviour aligning them."""

import numpy as np
import pytest

from graspsense.modeling.hand import HandSpec, finger_base, jacobian
from graspsense.planning.spatial.pka import align_pka, pka_error2, pka_wrenches
from graspsense.planning.spatial.reach import reach
from graspsense.planning.tasks import hypercube


def _ring():
    a = np.radians([0, 120, 240])
    p = np.c_[0.03 * np.cos(a), 0.03 * np.sin(a), np.full(3, 0.03)]
    return p, -np.c_[np.cos(a), np.sin(a), np.zeros(3)]


def test_force_axes_are_reciprocal_to_the_velocity_gains():
    hand = HandSpec()
    p, n = _ring()
    r = reach(p, n, hand)
    origin = np.array([0, 0, 0.03])
    w = pka_wrenches(hand, r.X_OH, p, r.assignment, r.joints, origin, 0.05)
    assert w.shape == (18, 6)
    f = int(np.flatnonzero(r.assignment >= 0)[0])
    s = np.linalg.svd(jacobian(hand, r.joints[f]), compute_uv=False)
    k = list(np.flatnonzero(r.assignment >= 0)).index(f)
    forces = w[6 * k:6 * k + 3, :3]
    # |f_i| = 1 / sigma_i along the principal axes, mutually orthogonal
    np.testing.assert_allclose(np.sort(np.linalg.norm(forces, axis=1)), np.sort(1 / s))
    np.testing.assert_allclose(np.abs(np.triu(forces @ forces.T, 1)), 0, atol=1e-9)
    # the moment is r x f over rho, about the origin, at the finger's contact
    c = r.assignment[f]
    np.testing.assert_allclose(w[6 * k, 3:], np.cross(p[c] - origin, w[6 * k, :3]) / 0.05)
    # the axes turn with the finger's base: rotated into the object frame
    R = (r.X_OH @ finger_base(hand, f))[:3, :3]
    assert np.allclose(R @ R.T, np.eye(3))


def test_pka_error_is_scale_free_and_the_behaviour_never_raises_it():
    task = hypercube(6)
    w = np.random.default_rng(0).normal(size=(12, 6))
    assert pka_error2(task, w) == pytest.approx(pka_error2(task, 10 * w))
    assert pka_error2(task, np.zeros((0, 6))) == np.inf
    hand = HandSpec()
    p, n = _ring()
    r = reach(p, n, hand)
    X, q, e, trace = align_pka(hand, task, r.X_OH, p, n, r.assignment, r.joints,
                               np.array([0, 0, 0.03]), 0.05, max_iters=4)
    assert e == trace[-1] and np.all(np.diff(trace) <= 1e-12)
    assert all(x is not None for x in q)
