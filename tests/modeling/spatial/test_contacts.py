"""modeling.spatial.contacts: spatial generators."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.modeling.spatial.contacts import ContactModel3D, cross_rows


def _at_top():
    # contact on top of a cube of side 2 at (0.5, 0, 1), pushing down
    return (np.array([[0.5, 0, 1.0]]), np.array([[0, 0, -1.0]]), np.array([[1.0, 0, 0]]),
            np.array([[0, 1.0, 0]]))


def test_frictionless_wrench():
    w = ContactModel3D().wrenches(*_at_top())
    # r x n = (0.5, 0, 1) x (0, 0, -1) = (0*-1 - 1*0, 1*0 - 0.5*-1, 0) = (0, 0.5, 0)
    np.testing.assert_allclose(w, [[[0, 0, -1, 0, 0.5, 0]]])


def test_friction_cone_edges():
    c = ContactModel3D("friction", mu=0.5, edges=8)
    w = c.wrenches(*_at_top())[0]
    assert w.shape == (8, 6)
    np.testing.assert_allclose(np.linalg.norm(w[:, :3], axis=1), 1.0)
    # every edge keeps the same normal component and their mean is the normal direction
    np.testing.assert_allclose(w[:, 2], -1 / np.sqrt(1.25))
    np.testing.assert_allclose(w[:, :3].mean(0), [0, 0, -1 / np.sqrt(1.25)], atol=1e-15)
    # the angle to the normal is atan(mu)
    np.testing.assert_allclose(np.arccos(-w[:, 2]), np.arctan(0.5))


def test_soft_finger_adds_torsion_about_the_normal():
    c = ContactModel3D("soft", gamma=0.01)
    w = c.wrenches(*_at_top())[0]
    assert w.shape == (10, 6) and c.n_generators == 10
    np.testing.assert_allclose(w[8, 3:] - w[9, 3:], [0, 0, -0.02])
    np.testing.assert_allclose(c.normal_weights[-2:], 1.0)


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["frictionless", "friction", "soft"]),
       mu=st.floats(0.0, 1.5), edges=st.integers(3, 12), seed=st.integers(0, 2**31))
def test_generators_follow_their_definition(kind, mu, edges, seed):
    # the module doc's definition written out edge by edge: e_j = (n + mu (cos a_j t1 +
    # sin a_j t2)) / sqrt(1 + mu^2) with moment r x e_j; soft adds (n, r x n +- gamma n)
    rng = np.random.default_rng(seed)
    r = rng.normal(size=(3, 3))
    n = rng.normal(size=(3, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t1 = np.cross(n, rng.normal(size=(3, 3)))
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    c = ContactModel3D(kind, mu=mu, edges=edges, gamma=0.02)
    w = c.wrenches(r, n, t1, t2)
    assert w.shape == (3, c.n_generators, 6)
    for i in range(3):
        ref = []
        if kind == "frictionless":
            ref.append(np.r_[n[i], np.cross(r[i], n[i])])
        else:
            for j in range(edges):
                a = 2 * np.pi * j / edges
                e = (n[i] + mu * (np.cos(a) * t1[i] + np.sin(a) * t2[i])) / np.sqrt(1 + mu**2)
                ref.append(np.r_[e, np.cross(r[i], e)])
        if kind == "soft":
            for sign in (1, -1):
                ref.append(np.r_[n[i], np.cross(r[i], n[i]) + sign * 0.02 * n[i]])
        np.testing.assert_allclose(w[i], ref, atol=1e-12)


@given(st.integers(0, 10_000))
@settings(max_examples=25, deadline=None)
def test_cross_rows_is_the_cross_product_over_the_last_axis(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(5, 4, 3))
    np.testing.assert_allclose(cross_rows(a[:2], b[:2, 0]), np.cross(a[:2], b[:2, 0]),
                               atol=1e-15)
    # broadcast (5, 1, 3) against (5, 4, 3), written into a view of a larger array
    big = np.zeros((5, 4, 6))
    cross_rows(a[:, None, :], b, out=big[:, :, 3:])
    np.testing.assert_allclose(big[:, :, 3:], np.cross(a[:, None, :], b), atol=1e-15)
    assert not big[:, :, :3].any()


@pytest.mark.parametrize(
    "kw, match",
    [({"kind": "magnet"}, "unknown contact type"), ({"mu": -1}, "mu must be"),
     ({"edges": 2}, "edges >= 3"), ({"gamma": -0.1}, "gamma must be")],
)
def test_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        ContactModel3D(**kw)
