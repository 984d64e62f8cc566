"""perception.faces.curved: strips between contour generators and their chord error.

The envelope is a cylinder of radius 3 cm seen as ten generators 20 degrees apart: the
strips' corners lie on the circle and a chord leaves it by ``r (1 - cos 10 degrees)``.
"""

import numpy as np
import pytest
from support import cylinder_envelope as _envelope

from graspsense.perception.faces.curved import cap_face, sagitta, strips


def test_strips_lie_on_the_cylinder_with_outward_normals():
    L = _envelope()
    t, n = strips(L, np.array([0, 0, 1.0, 0]))
    assert t.shape == (18, 3, 3)
    rad = np.linalg.norm(t[..., :2] - [0.01, 0.0], axis=2)
    np.testing.assert_allclose(rad, 0.03, atol=1e-12)  # chords: corners on the circle
    out = t.mean(axis=1)[:, :2] - [0.01, 0.0]
    assert np.all(np.einsum("kd,kd->k", out, n[:, :2]) > 0)
    # the chord of a 20 degree step leaves the circle by r (1 - cos 10 degrees)
    assert sagitta(L) == pytest.approx(0.03 * (1 - np.cos(np.radians(10))))


def test_a_cap_needs_coplanar_free_ends_off_the_support():
    L = _envelope(height=0.05)
    face, h = cap_face([L], np.array([0, 0, 1.0, 0]))
    np.testing.assert_allclose(face.plane, [0, 0, 1, -0.05], atol=1e-12)
    assert h >= 0
    # generators that end on the support plane itself leave nothing to cap there
    flat = _envelope(height=0.0)
    assert cap_face([flat], np.array([0, 0, 1.0, 0])) is None
