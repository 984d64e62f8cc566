"""modeling.fixtures: ground-truth objects, vision-like models, synthetic touches."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import point_triangle_distance, triangle_areas
from graspsense.modeling.fixtures import (
    OBJECTS,
    in_notch,
    object_mesh,
    synthetic_touches,
    vision_like_model,
)


@pytest.mark.parametrize("name", OBJECTS)
def test_objects_are_closed_outward_meshes(name):
    t = object_mesh(name)
    vol = np.sum(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2]))) / 6
    assert vol > 0 and t.reshape(-1, 3)[:, 2].min() == pytest.approx(0.0, abs=1e-9)


def test_vision_like_model_misses_the_inner_corner():
    truth = object_mesh("lshape")
    m = vision_like_model(truth, perturb=3e-3, seed=0)
    # convex hull: the notch's triangle (area 0.5 unit^2 = 0.5 * 0.05^2) is filled in
    cap_area = sum(triangle_areas(m.triangles[m.normals[:, 2] > 0.99]))
    assert cap_area == pytest.approx(3.5 * 0.05**2, rel=0.1)
    assert np.all(m.uncertainty == pytest.approx(4.5e-3))


def test_synthetic_touches_lie_on_the_surface_with_true_normals():
    truth = object_mesh("cube")
    p, n = synthetic_touches(truth, 30, seed=1, noise=0.0)
    for pi in p:
        assert np.min(point_triangle_distance(pi, truth)) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1)
    a, _ = synthetic_touches(truth, 5, seed=4)
    b, _ = synthetic_touches(truth, 5, seed=4)
    np.testing.assert_array_equal(a, b)


def test_directed_touches_land_in_the_notch():
    truth = object_mesh("lshape")
    p, _ = synthetic_touches(truth, 20, seed=2, noise=0.0, region=in_notch)
    assert np.all(in_notch(p + 1e-6 * np.sign(p)) | in_notch(p))
    with pytest.raises(ValueError, match="no surface"):
        synthetic_touches(truth, 3, region=lambda q: np.zeros(len(q), bool))
    with pytest.raises(ValueError, match="unknown fixture object"):
        object_mesh("teapot")
