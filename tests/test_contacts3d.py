"""modeling.contacts3d: spatial generators."""

import numpy as np
import pytest

from modeling import ContactModel3D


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


@pytest.mark.parametrize(
    "kw, match",
    [({"kind": "magnet"}, "unknown contact type"), ({"mu": -1}, "mu must be"),
     ({"edges": 2}, "edges >= 3"), ({"gamma": -0.1}, "gamma must be")],
)
def test_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        ContactModel3D(**kw)
