"""sim.objects: the catalogue, mass properties and collision of concave prisms."""

import numpy as np
import pytest

from graspsense.sim.engine import Session
from graspsense.sim.objects import catalogue, make_object, spawn


@pytest.mark.parametrize("spec, volume", [
    ("square", 0.1 * 0.1 * 0.06), ("lshape", 0.0075 * 0.06), ("cube:0.05", 0.05**3),
    ("box:0.1,0.06,0.04", 0.1 * 0.06 * 0.04), ("square@0.04,0.05", 0.08 * 0.08 * 0.05),
    ("cylinder:0.04,0.08", 48 / 2 * 0.04**2 * np.sin(2 * np.pi / 48) * 0.08),
])
def test_volumes_and_mass(spec, volume):
    o = make_object(spec)
    assert o._trimesh().volume == pytest.approx(volume, rel=1e-9)
    assert o.mass == pytest.approx(600 * volume)


def test_pybullet_data_models_and_mesh_files(tmp_path):
    duck = make_object("duck")
    ext = np.ptp(duck.triangles.reshape(-1, 3), axis=0)
    assert max(ext) == pytest.approx(0.10) and duck.triangles[..., 2].min() == pytest.approx(0)
    from graspsense.modeling.base.files import write_obj
    from graspsense.modeling.meshes import box_mesh

    write_obj(tmp_path / "b.obj", box_mesh((0.02, 0.03, 0.04)))
    m = make_object(str(tmp_path / "b.obj"))
    assert np.ptp(m.triangles.reshape(-1, 3), axis=0) == pytest.approx([0.02, 0.03, 0.04])


@pytest.mark.parametrize("spec, match", [
    ("teapot", "unknown object"), ("box:1,2", "needs 3 positive"), ("cube:-1", "positive"),
    ("lshape@0.05", "needs 2 positive"), ("/no/such.obj", "does not exist"),
])
def test_bad_specs(spec, match):
    with pytest.raises(ValueError, match=match):
        make_object(spec)


def test_broken_mesh_file(tmp_path):
    p = tmp_path / "broken.obj"
    p.write_text("v 0 0 0\nthis is not a mesh\n")
    with pytest.raises(ValueError, match="no usable triangles|cannot read mesh"):
        make_object(str(p))


def test_the_l_notch_is_empty_in_physics():
    # exact convex pieces: a ray through the notch passes, one through an arm hits
    o = make_object("lshape")
    with Session() as s:
        b = spawn(s, o, fixed=True)
        # the notch is x, y in [1/6, 7/6] * 5 cm about the centroid (see modeling.fixtures)
        mid = (0.25 + 7 / 6) / 2 * 0.05  # well inside the notch
        hit = s.call("rayTest", [mid, mid, 0.2], [mid, mid, -0.1])[0]
        assert hit[0] == -1
        hit = s.call("rayTest", [0.0, 0.0, 0.2], [0.0, 0.0, -0.1])[0]
        assert hit[0] == b and abs(hit[3][2] - 0.06) < 2e-4
        info = s.call("getDynamicsInfo", b, -1)
        assert info[0] == 0.0  # fixed: mass zero
        b2 = spawn(s, o, np.eye(4) + np.r_[np.zeros((3, 4)), [[0, 0, 0, 0]]] * 0)
        assert s.call("getDynamicsInfo", b2, -1)[0] == pytest.approx(o.mass)


def test_catalogue_lists_every_kind():
    cat = catalogue()
    for k in ("square", "lshape", "cylinder[:R,H]", "box:DX,DY,DZ", "duck", "PATH.obj|PATH.stl"):
        assert k in cat


def test_each_object_says_which_surface_coordinates_fit_it():
    """The catalogue's extrusions along z take prism coordinates; other meshes spherical."""
    from graspsense.sim.objects import make_object

    prisms = ("box:0.1,0.06,0.04", "cylinder", "ngon:6", "lshape", "cube", "square@0.04,0.05")
    assert {make_object(o).param for o in prisms} == {"prism"}
    assert make_object("duck").param == "spherical"
