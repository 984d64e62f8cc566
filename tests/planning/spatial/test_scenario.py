"""planning.spatial.scenario: one typed way to a complete spatial problem."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh, sphere_mesh
from graspsense.planning.spatial.scenario import SpatialScenario

BOX = box_mesh((0.06, 0.06, 0.06))


def test_the_problem_is_complete_when_returned():
    P = SpatialScenario(mu=0.7, edge_margin=0.008).problem(BOX)
    # the sides of a prism: between its caps (the band side_band() reports)
    assert P.v_range == (P.param.cap, 1.0 - P.param.cap)
    assert P.contact.mu == 0.7 and P.edge_margin == 0.008 and P.task.dim == 6
    assert P.harmonics == (8, 8) and P.force_model.grid == (64, 32)


def test_spherical_band_and_every_surface_option():
    P = SpatialScenario(param="spherical").problem(sphere_mesh(0.04))
    assert P.v_range == pytest.approx((np.pi / 2 - np.radians(50), np.pi / 2 + np.radians(50)))
    free = SpatialScenario(sides_only=False, harmonics=(2, 2), grid=(16, 8),
                           task="+fz").problem(BOX, ids=np.arange(100, 100 + len(BOX)))
    assert free.v_range is None and free.harmonics == (2, 2)
    assert free.ids[0] == 100 and free.task.name == "+fz"


def test_bad_settings_are_refused_by_the_problem():
    with pytest.raises(ValueError, match="unknown parameterisation"):
        SpatialScenario(param="conic").problem(BOX)
    with pytest.raises(ValueError, match="triangles must have shape"):
        SpatialScenario().problem(np.zeros((0, 3, 3)))
