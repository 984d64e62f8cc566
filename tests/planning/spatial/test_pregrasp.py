"""planning.spatial.pregrasp: fingers closing in the hand frame, and Pregrasp over six DOFs."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh, prism_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.pregrasp import closing_contacts, pregrasp
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.tasks import hypercube
from graspsense.planning.wrench import error2, task_errors


def _cylinder():
    from graspsense.modeling.planar.contours import make_contour

    return prism_mesh(make_contour("ngon:48"), size=0.04, height=0.08)  # the catalogue's


@pytest.fixture(scope="module")
def cyl():
    return SpatialProblem(_cylinder(), ContactModel3D("friction", mu=0.8), hypercube(6))


def test_closing_contacts_of_a_centred_hand_on_a_box():
    P = SpatialProblem(box_mesh((0.1, 0.06, 0.04)), ContactModel3D(), hypercube(6))
    X = np.eye(4)
    X[:3, 3] = [0, 0, 0.02]
    p, n, ok = closing_contacts(P, X, 4)  # fingers along +x, +y, -x, -y
    assert ok.all()
    np.testing.assert_allclose(p, [[0.05, 0, 0.02], [0, 0.03, 0.02], [-0.05, 0, 0.02],
                                   [0, -0.03, 0.02]], atol=1e-12)
    np.testing.assert_allclose(n, [[-1, 0, 0], [0, -1, 0], [1, 0, 0], [0, 1, 0]], atol=1e-12)


def test_pregrasp_never_raises_the_error(cyl):
    X = np.eye(4)
    X[:3, 3] = cyl.origin + [0.02, -0.01, 0.02]
    p, n, _ = closing_contacts(cyl, X, 3)
    ep, em = task_errors(cyl.contact_wrenches(p, n).reshape(-1, 6), cyl.task)
    _, p2, n2, e, it = pregrasp(cyl, X, 3)
    assert e <= error2(ep, em) + 1e-12 and it >= 1
