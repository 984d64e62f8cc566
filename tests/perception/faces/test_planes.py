"""perception.faces.planes: planes fitted to line ends, which lines lie in a plane, and
when two planes are the same face (reference values by hand)."""

import numpy as np
import pytest

from graspsense.modeling.base import tolerances as tol
from graspsense.perception.faces.planes import fit_plane, in_plane, same_face
from graspsense.perception.lines.lines3d import Line3D


def _line(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return Line3D(np.array([a, b]), (b - a) / np.linalg.norm(b - a), label="fixed")


def test_fit_plane_of_points_on_z_equals_2_cm():
    pts = np.array([[0, 0, 0.02], [0.05, 0, 0.02], [0, 0.05, 0.02], [0.05, 0.05, 0.02]])
    plane, rms = fit_plane(pts)
    assert abs(plane[2]) == pytest.approx(1.0) and plane[3] / plane[2] == pytest.approx(-0.02)
    assert rms == pytest.approx(0.0, abs=1e-12)
    assert fit_plane(np.array([[0, 0, 0], [0.01, 0, 0], [0.02, 0, 0.0]])) is None  # a line


def test_in_plane_takes_distance_and_direction():
    z = np.array([0, 0, 1.0, -0.02])
    lines = [_line([0, 0, 0.02], [0.05, 0, 0.02]),              # in it
             _line([0, 0, 0.02 + 2 * tol.COPLANAR_TOL], [0.05, 0, 0.02 + 2 * tol.COPLANAR_TOL]),
             _line([0, 0, 0.0], [0, 0, 0.05])]                  # crosses it
    assert in_plane(lines, z).tolist() == [True, False, False]
    assert in_plane([], z).shape == (0,)


def test_same_face_within_the_angle_and_offset():
    p = np.array([0, 0, 1.0, -0.02])
    assert same_face(p, -p)  # the same plane with its normal flipped
    assert same_face(p, p + [0, 0, 0, 0.5 * tol.SAME_FACE_OFFSET])
    assert not same_face(p, p + [0, 0, 0, 2 * tol.SAME_FACE_OFFSET])
    tilted = np.r_[np.sin(np.radians(2 * tol.SAME_FACE_DEG)), 0,
                   np.cos(np.radians(2 * tol.SAME_FACE_DEG)), -0.02]
    assert not same_face(p, tilted)
