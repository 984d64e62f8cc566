"""modeling.planar.contacts: generator wrenches and their surface derivatives."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour


def _frame():
    # contact on the +x edge of the square at (1, 0.5): inward normal -x, tangent +y
    return np.array([[1.0, 0.5]]), np.array([[-1.0, 0.0]]), np.array([[0.0, 1.0]])


def test_frictionless_is_the_unit_normal_with_its_moment():
    r, n, t = _frame()
    w = ContactModel("frictionless").wrenches(r, n, t)
    # mz = r x n = 1 * 0 - 0.5 * (-1) = 0.5
    np.testing.assert_allclose(w, [[[-1.0, 0.0, 0.5]]])


def test_friction_cone_edges_are_unit_and_symmetric():
    r, n, t = _frame()
    mu = 0.5
    c = ContactModel("friction", mu=mu)
    w = c.wrenches(r, n, t)[0]
    s = 1 / np.sqrt(1 + mu**2)
    np.testing.assert_allclose(w[:, :2], [[-s, mu * s], [-s, -mu * s]])
    np.testing.assert_allclose(np.linalg.norm(w[:, :2], axis=1), 1.0)
    # moments r x f: 1 * fy - 0.5 * fx
    np.testing.assert_allclose(w[:, 2], 1 * w[:, 1] - 0.5 * w[:, 0])
    np.testing.assert_allclose(c.normal_weights, [s, s])


def test_soft_patch_adds_plus_minus_gamma_times_normal_force():
    r, n, t = _frame()
    mu, gamma = 0.5, 0.2
    f = ContactModel("friction", mu=mu).wrenches(r, n, t)[0]
    w = ContactModel("soft", mu=mu, gamma=gamma).wrenches(r, n, t)[0]
    s = 1 / np.sqrt(1 + mu**2)
    assert w.shape == (4, 3)
    np.testing.assert_allclose(w[:2, 2], f[:, 2] + gamma * s)
    np.testing.assert_allclose(w[2:, 2], f[:, 2] - gamma * s)
    np.testing.assert_allclose(w[:2, :2], w[2:, :2])


@pytest.mark.parametrize("kind", ["frictionless", "friction", "soft"])
@given(u=st.floats(0.0, 9.0, allow_nan=False))
def test_derivatives_match_finite_differences_on_a_curved_contour(kind, u):
    # the ellipse has varying curvature: dn/du = -kappa t and dt/du = kappa n matter
    c = make_contour("ellipse:2,1")
    m = ContactModel(kind)
    h = 1e-6

    def w(x):
        g = c.evaluate([x])
        return m.wrenches(g.points, g.normals, g.tangents)[0]

    g = c.evaluate([u])
    d = m.wrench_derivatives(g.points, g.normals, g.tangents, g.curvature)[0]
    np.testing.assert_allclose(d, (w(u + h) - w(u - h)) / (2 * h), atol=2e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"kind": "sticky"}, "unknown contact type"),
        ({"kind": "friction", "mu": -0.1}, "mu must be"),
        ({"kind": "soft", "gamma": -1.0}, "gamma must be"),
        ({"kind": "friction", "mu": float("nan")}, "mu must be"),
    ],
)
def test_invalid_contact_models(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ContactModel(**kwargs)
