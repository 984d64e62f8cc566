"""sim.fingertips: one contact per fingertip, on the object's own surface.

Reference values by hand: contact points on faces at right angles, manifold points of one
face weighted by force, and a point off a cube's face taken onto it.
"""

import numpy as np
import pytest

from graspsense.sim.fingertips import onto_surface, strongest_region
from graspsense.sim.objects import make_object


def test_a_fingertip_over_an_edge_reports_the_face_it_presses_hardest():
    # Two contact points 1 cm apart on faces at 90 degrees (an edge the fingertip wraps):
    # their mean, (0.005, 0, 0.005), lies 5 mm inside the object, on neither face. The
    # stronger (3 N, on the +x face) is reported alone.
    p = np.array([[0.01, 0.0, 0.0], [0.0, 0.0, 0.01]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    point, normal, force = strongest_region(p, n, np.array([3.0, 1.0]))
    np.testing.assert_allclose(point, [0.01, 0.0, 0.0])
    np.testing.assert_allclose(normal, [1.0, 0.0, 0.0])
    assert force == 3.0


def test_the_manifold_points_of_one_face_are_averaged_by_force():
    # Three points on the face z = 0.02 with forces 1, 2, 3 N: the mean weighted by
    # force is (1*0 + 2*0.003 + 3*0.006) / 6 = 0.004 in x, 0.02 in z; a fourth point on a
    # face 60 degrees away (past the 20 degree crease) is left out.
    p = np.array([[0.0, 0.0, 0.02], [0.003, 0.0, 0.02], [0.006, 0.0, 0.02],
                  [0.02, 0.0, 0.01]])
    tilt = np.radians(60)
    n = np.array([[0, 0, 1.0]] * 3 + [[np.sin(tilt), 0.0, np.cos(tilt)]])
    point, normal, force = strongest_region(p, n, np.array([1.0, 2.0, 3.0, 2.5]))
    np.testing.assert_allclose(point, [0.004, 0.0, 0.02])
    np.testing.assert_allclose(normal, [0.0, 0.0, 1.0])
    assert force == pytest.approx(6.0)


def test_strongest_region_validation():
    n = np.array([[0, 0, 1.0]])
    with pytest.raises(ValueError, match="at least one contact point"):
        strongest_region(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    with pytest.raises(ValueError, match="non-negative"):
        strongest_region(np.zeros((1, 3)), n, np.array([-1.0]))
    with pytest.raises(ValueError, match=r"normals: expected an array of shape \(1, 3\)"):
        strongest_region(np.zeros((1, 3)), np.zeros((2, 3)), np.array([1.0]))
    with pytest.raises(ValueError, match=r"points: expected an array of shape \(n, 3\)"):
        strongest_region(np.zeros((1, 2)), n, np.array([1.0]))


def test_a_contact_on_hulls_is_taken_onto_the_objects_own_surface():
    # An object that collides as V-HACD's hulls reports fingertip contacts up to
    # millimetres off its surface; the trial takes each to the nearest point of the
    # object's own triangles. A 4 cm cube turned 90 degrees about z and moved to
    # (0.1, 0, 0): a point 3 mm out of its +x face (object frame (0.023, 0.005, 0.001))
    # goes to (0.02, 0.005, 0.001) on the face, whose normal +x is +y in the world.
    cube = make_object("cube:0.04").triangles - [0, 0, 0.02]  # centred on the origin
    X = np.eye(4)
    X[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    X[:3, 3] = [0.1, 0, 0]
    p_W = X[:3, :3] @ [0.023, 0.005, 0.001] + X[:3, 3]
    q_W, n_W = onto_surface(cube, p_W, X)
    np.testing.assert_allclose(q_W, X[:3, :3] @ [0.02, 0.005, 0.001] + X[:3, 3], atol=1e-12)
    np.testing.assert_allclose(n_W, [0, 1, 0], atol=1e-12)
