"""modeling.spatial.surface_coords: spherical and prism coordinates, tangent frames."""

import numpy as np
import pytest

from graspsense.modeling.fixtures import object_mesh
from graspsense.modeling.spatial.surface_coords import (
    PrismParam,
    SphericalParam,
    make_param,
    tangent_frame,
)


def test_spherical_coordinates():
    p = SphericalParam(np.zeros(3))
    u, v = p.uv(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, 0, -1e-12],
                          [0, -2.0, 0]]))
    np.testing.assert_allclose(u, [0, np.pi / 2, 0, np.pi, 3 * np.pi / 2], atol=1e-9)
    np.testing.assert_allclose(v, [np.pi / 2, np.pi / 2, 0, np.pi / 2, np.pi / 2], atol=1e-9)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        p.uv(np.zeros((2, 2)))


def test_prism_coordinates_run_over_caps_and_sides():
    prm = make_param("prism", object_mesh("square"))
    assert isinstance(prm, PrismParam)
    z0, z1 = prm.z0, prm.z1
    pts = np.array([[0, 0, z0], [0.05, 0, z0], [0.05, 0, (z0 + z1) / 2], [0.05, 0, z1],
                    [0, 0, z1]])
    _, v = prm.uv(pts)
    rho = 0.05 / prm.rim
    np.testing.assert_allclose(v, [0, prm.cap * rho, 0.5, 1 - prm.cap * rho, 1.0])
    with pytest.raises(ValueError, match="z1 > z0"):
        PrismParam(np.zeros(3), 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown parameterisation"):
        make_param("cylindrical", object_mesh("square"))


def test_tangent_frame_is_orthonormal_even_at_the_poles(rng):
    pts = np.r_[rng.normal(size=(50, 3)), [[0, 0, 1.0], [0, 0, -1.0]]]
    n = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    t1, t2 = tangent_frame(pts, n, np.zeros(3))
    for a, b in ((t1, n), (t2, n), (t1, t2)):
        np.testing.assert_allclose(np.einsum("ij,ij->i", a, b), 0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), 1)
    np.testing.assert_allclose(np.linalg.norm(t2, axis=1), 1)
    # right-handed (t2 = n x t1) and, off the poles, t1 points along increasing azimuth
    np.testing.assert_allclose(t2, np.cross(n, t1), atol=1e-15)
    az = np.c_[-pts[:50, 1], pts[:50, 0], np.zeros(50)]
    assert (np.einsum("ij,ij->i", t1[:50], az) > 0).all()
