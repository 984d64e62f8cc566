"""sim.objects: the catalogue, mass properties and collision of concave prisms."""

import numpy as np
import pytest

from graspsense.sim.engine import Session
from graspsense.sim.objects import COLLISION_MARGIN, catalogue, make_object, on_surface, spawn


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


def test_every_mesh_object_has_a_positive_mass_and_falls():
    """The duck's file winding once made its volume, and so its mass, negative: pybullet
    then took it for a static body that no grasp could drop. Every mesh object now winds
    outward (positive signed volume) and falls under gravity."""
    from graspsense.sim.objects import signed_volume

    for spec in ("duck", "bunny", "random:150"):
        o = make_object(spec)
        assert signed_volume(o.triangles) > 0 and o.mass > 0
    with Session() as s:
        b = spawn(s, make_object("duck"))
        s.call("resetBasePositionAndOrientation", b, [0, 0, 0.5], [0, 0, 0, 1])
        for _ in range(24):
            s.step()
        assert s.pose(b)[2, 3] < 0.5 - 1e-3


def test_signed_volume_of_a_unit_cube_by_hand():
    """A unit cube wound outward encloses 1 m^3; wound inward, -1."""
    from graspsense.modeling.meshes import box_mesh
    from graspsense.sim.objects import signed_volume

    t = box_mesh((1.0, 1.0, 1.0))
    assert signed_volume(t) == pytest.approx(1.0)
    assert signed_volume(t[:, ::-1]) == pytest.approx(-1.0)


@pytest.mark.parametrize("spec, size", [("random:150", 0.08), ("random:7@0.1", 0.1),
                                        ("random:999@0.05", 0.05), ("mug", 0.08),
                                        ("jenga@0.12", 0.12)])
def test_pybullet_data_objects_are_scaled_to_their_size(spec, size):
    o = make_object(spec)
    assert max(o.extent_m) == pytest.approx(size)
    assert o.triangles[..., 2].min() == pytest.approx(0, abs=1e-12)  # base at z = 0
    v = o.triangles.reshape(-1, 3)
    assert (v[:, :2].min(0) + v[:, :2].max(0)) == pytest.approx([0, 0], abs=1e-12)
    assert o.param == "spherical" and o.mass > 0


def test_a_urdf_places_its_mesh():
    """The jenga URDF scales a unit cube to 0.15 x 0.05 x 0.03: at a largest extent of
    8 cm the block is 8 x 2.67 x 1.6 cm (by hand: 0.08 / 0.15 times each); the lego
    brick is turned on its base by the URDF's rpy of 90 degrees about x."""
    jenga = make_object("jenga")
    assert jenga.extent_m == pytest.approx(np.array([0.15, 0.05, 0.03]) * 0.08 / 0.15)
    assert make_object("random:012").name == "random:012"


@pytest.mark.parametrize("spec, match", [
    ("random:1000", "000 to 999, not 1000"), ("random:x", "needs an index 0-999"),
    ("random:", "needs an index"), ("random:5@0.001", "outside 0.005-1 m"),
    ("random:5@a", "must be 1 number"), ("mug@0,1", "needs 1 positive"),
])
def test_bad_pybullet_data_specs(spec, match):
    with pytest.raises(ValueError, match=match):
        make_object(spec)


def test_a_random_object_is_its_convex_shells_in_physics_and_their_union_in_sight():
    """random:150 is stored as closed convex shells that touch: it collides as those
    shells, exactly (no V-HACD), and its surface is their union's (the walls between
    shells, inside the object, are gone: less area, the same volume). From points around
    it, pybullet's distance to its collision shape is the distance to its triangles less
    the 0.1 mm collision margin (COLLISION_MARGIN), to 0.02 mm."""
    from scipy.spatial import ConvexHull

    from graspsense.modeling.base.geometry import point_triangle_distance, triangle_areas
    from graspsense.modeling.union import convex_parts
    from graspsense.sim.object_sets import random_path, urdf_triangles
    from graspsense.sim.objects import COLLISION_MARGIN, _normalise, signed_volume

    o = make_object("random:150")
    raw = _normalise(urdf_triangles(random_path(150)), 0.08)
    parts, convex = convex_parts(raw)
    assert convex and len(o.pieces) == len(parts) > 1
    assert triangle_areas(o.triangles).sum() < 0.95 * triangle_areas(raw).sum()
    assert signed_volume(o.triangles) == pytest.approx(
        sum(ConvexHull(p).volume for p in o.pieces), rel=0.01)
    c = o.triangles.reshape(-1, 3).mean(axis=0)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(30, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    gaps = []
    with Session() as s:
        b = spawn(s, o, fixed=True)
        dot = s.call("createCollisionShape", s.p.GEOM_SPHERE, radius=1e-3)
        for q in c + 0.2 * d:
            probe = s.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=dot,
                           basePosition=q.tolist())
            near = min(cp[8] for cp in s.call("getClosestPoints", b, probe, 0.5)) + 1e-3
            gaps.append(near - point_triangle_distance(q, o.triangles).min())
            s.call("removeBody", probe)
    np.testing.assert_allclose(gaps, -COLLISION_MARGIN, atol=2e-5)


def test_resting_margin_of_boxes_by_hand():
    """A 4 x 2 x 1 cm box standing on its 4 x 2 face: its centre of mass is 1 cm from the
    nearest footprint edge (half the 2 cm side). Sheared so that its top sits 5 cm to +x
    (a parallelepiped of the same footprint), the centre of mass moves 2.5 cm to +x: 0.5 cm
    outside the footprint's +x edge at 2 cm. Stood on an edge (turned 45 degrees about y),
    it has no footprint: -inf."""
    from scipy.spatial.transform import Rotation

    from graspsense.modeling.meshes import box_mesh
    from graspsense.sim.objects import resting_margin

    t = box_mesh((0.04, 0.02, 0.01))
    t = t - [0, 0, t[..., 2].min()]
    assert resting_margin(t) == pytest.approx(0.01, abs=1e-9)
    sheared = t.copy()
    sheared[..., 0] += 5.0 * sheared[..., 2]  # x += 5 z: the top (z = 1 cm) 5 cm over
    assert resting_margin(sheared) == pytest.approx(-0.005, abs=1e-9)
    edge = t @ Rotation.from_euler("y", 45, degrees=True).as_matrix().T
    assert resting_margin(edge - [0, 0, edge[..., 2].min()]) == -np.inf


def test_a_solid_that_does_not_stand_is_turned_onto_a_face_it_rests_on():
    """The sheared box above tips over; its rest rotations put it on a face where its
    centre of mass is inside the footprint, and a development object that stood on an
    edge as its file places it (random:129, whose centre of mass was 3 cm outside what
    it stood on) now stands still on the table: under 0.5 mm and 0.5 degrees in 1 s."""
    from graspsense.modeling.meshes import box_mesh
    from graspsense.sim.objects import rest_rotations, resting_margin, spawn_table

    t = box_mesh((0.04, 0.02, 0.01))
    t = t - [0, 0, t[..., 2].min()]
    t[..., 0] += 5.0 * t[..., 2]
    assert resting_margin(t) < 0
    R = rest_rotations(t)[0]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    turned = t @ R.T
    assert resting_margin(turned - [0, 0, turned[..., 2].min()]) > 0.001
    spec = make_object("random:129")
    assert resting_margin(spec.triangles) > 0.001
    with Session() as s:
        spawn_table(s, 0.3)
        body = spawn(s, spec, np.eye(4))
        X0 = s.pose(body)
        s.step(480)
        X1 = s.pose(body)
    assert np.linalg.norm(X1[:3, 3] - X0[:3, 3]) < 5e-4
    cos = (np.trace(X0[:3, :3].T @ X1[:3, :3]) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))) < 0.5


def test_on_surface_takes_the_margin_off_along_the_normal():
    # a point reported 0.1 mm above a face whose outward normal is +z lies on the face
    np.testing.assert_allclose(on_surface([0.01, 0.02, 0.04 + COLLISION_MARGIN], [0, 0, 1]),
                               [0.01, 0.02, 0.04], atol=1e-15)
    np.testing.assert_allclose(on_surface([0, 0, 0], [0.6, 0.8, 0]),
                               [-0.6e-4, -0.8e-4, 0], atol=1e-15)
