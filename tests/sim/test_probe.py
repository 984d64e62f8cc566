"""sim.probe: contact and ray probes on analytic shapes, misses, noise."""

import numpy as np
import pytest

from graspsense.sim.engine import Session
from graspsense.sim.objects import make_object, spawn
from graspsense.sim.probe import ProbeNoise, probe


@pytest.fixture(scope="module")
def box_session():
    with Session() as s:
        b = spawn(s, make_object("box:0.1,0.06,0.04"), fixed=True)
        yield s, b


@pytest.mark.parametrize("mode", ["ray", "contact"])
@pytest.mark.parametrize("origin, toward, point, normal", [
    ([0.2, 0.01, 0.02], [0, 0.01, 0.02], [0.05, 0.01, 0.02], [1, 0, 0]),
    ([0.01, -0.2, 0.015], [0.01, 0, 0.015], [0.01, -0.03, 0.015], [0, -1, 0]),
    ([0.02, 0.01, 0.3], [0.02, 0.01, 0], [0.02, 0.01, 0.04], [0, 0, 1]),
])
def test_box_faces(box_session, mode, origin, toward, point, normal):
    s, b = box_session
    t = probe(s, b, origin, toward, mode=mode)
    assert t.hit
    # on the face itself: pybullet reports it on the margin, 0.1 mm out, and the probe
    # takes the margin off (sim.objects.on_surface)
    np.testing.assert_allclose(t.point, point, atol=2e-5)
    np.testing.assert_allclose(t.normal, normal, atol=1e-6)
    if mode == "contact":  # the push, whichever way it goes (the arm carries the weight)
        assert t.force == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("yaw_deg", [10.0, 30.0, 49.0])
def test_a_probe_on_a_turned_object_touches_where_it_was_aimed(yaw_deg):
    """A box turned about z, probed square to its +x face at the face's centre line: the
    touch is the aimed point (the sphere meets a face square to its approach on the
    approach line), its normal the face's. The sphere had slid along the face, by 0.44,
    1.44 and 2.16 mm at these turns (none unturned): the constraint that drives it, its
    force capped at the push, held nothing across the approach once the push took it all."""
    a = np.radians(yaw_deg)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    X_WO = np.eye(4)
    X_WO[:3, :3] = R
    aimed, n = R @ [0.05, 0.01, 0.02], R @ [1.0, 0.0, 0.0]
    with Session() as s:
        b = spawn(s, make_object("box:0.1,0.06,0.04"), X_WO, fixed=True)
        t = probe(s, b, aimed + 0.1 * n, aimed)
    assert t.hit
    np.testing.assert_allclose(t.point, aimed, atol=2e-5)
    np.testing.assert_allclose(t.normal, n, atol=1e-4)
    assert t.force == pytest.approx(2.0, rel=0.05)


def test_a_probe_meets_a_tilted_face_where_its_sphere_is_tangent():
    """The sphere's centre stays on the approach line, so on a face tilted by theta from
    square it touches R sin(theta) beside the line (R the tip's radius, 3 mm): with the
    box turned 10 degrees and the probe along x toward (0, 0, 0.02), the touch is on the
    turned face, 3 mm x sin(10 deg) = 0.52 mm from the line (by the sphere's geometry)."""
    from graspsense.sim.probe import PROBE_RADIUS

    a = np.radians(10.0)
    X_WO = np.eye(4)
    X_WO[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    with Session() as s:
        b = spawn(s, make_object("box:0.1,0.06,0.04"), X_WO, fixed=True)
        t = probe(s, b, [0.2, 0.0, 0.02], [0.0, 0.0, 0.02])
    assert t.hit
    off = np.hypot(t.point[1], t.point[2] - 0.02)
    assert off == pytest.approx(PROBE_RADIUS * np.sin(a), abs=2e-5)
    assert (X_WO[:3, :3].T @ t.point)[0] == pytest.approx(0.05, abs=2e-5)  # on the face


def test_an_oblique_push_is_taken_by_the_arm_across_it(box_session):
    """Probing the top face (normal +z) along (-1, 0, -1) / sqrt 2: the arm pushes 2 N along
    the approach and holds the sphere across it, so the face presses back with
    2 / cos 45 deg = 2 sqrt 2 N along its normal (the balance along the approach)."""
    s, b = box_session
    t = probe(s, b, [0.1, 0.0, 0.1], [0.03, 0.0, 0.03])
    assert t.hit
    np.testing.assert_allclose(t.normal, [0, 0, 1], atol=1e-4)
    assert t.point[2] == pytest.approx(0.04, abs=2e-5)
    assert t.force == pytest.approx(2.0 * np.sqrt(2.0), rel=0.01)


def test_miss_is_reported(box_session):
    s, b = box_session
    for mode in ("contact", "ray"):
        t = probe(s, b, [0.2, 0.3, 0.02], [0, 0.3, 0.02], mode=mode)
        assert not t.hit and t.travel == 0.5  # nothing in the way: its whole reach


@pytest.mark.parametrize("mode", ["ray", "contact"])
def test_the_upper_half_is_hit_before_any_step(mode):
    # The box stands on z = 0 with its centre of mass 2 cm up. Before spawn refreshed
    # the broadphase, Bullet's box for the new body lay 2 cm low (the shape before the
    # inertial offset), so a ray above z = 0.02 missed the box entirely, in a session
    # that had not stepped yet (every probe of the loop's first touches).
    with Session() as s:
        b = spawn(s, make_object("box:0.1,0.06,0.04"), fixed=True)
        t = probe(s, b, [0.2, 0.0, 0.035], [0.0, 0.0, 0.035], mode=mode)
        assert t.hit
        np.testing.assert_allclose(t.point, [0.05, 0.0, 0.035], atol=2e-5)


@pytest.mark.parametrize("mode", ["ray", "contact"])
def test_a_curved_mesh_is_probed_on_its_own_surface(mode):
    # The duck has no exact convex pieces. Held in place it collides as its own
    # triangles (padded by the margin), not V-HACD's hulls, whose probes lay a median
    # 2.7 mm off its surface: a probe along a face's normal toward its centroid lands on
    # the true surface, where the face is the first thing the ray meets.
    from graspsense.perception.evaluation import mesh_distance

    spec = make_object("duck")
    tris = spec.triangles
    nrm = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    idx = np.random.default_rng(0).integers(0, len(tris), 12)
    with Session() as s:
        b = spawn(s, spec, fixed=True)
        hits = [probe(s, b, tris[k].mean(0) + 0.1 * nrm[k], tris[k].mean(0), mode=mode)
                for k in idx]
    pts = np.array([t.point for t in hits if t.hit])
    assert len(pts) >= 9  # a few faces lie in folds other faces cover
    assert mesh_distance(pts, tris).max() < 1e-4


def test_a_miss_stopped_by_something_else_reports_how_far_it_went():
    # a wall 10 cm along the ray (not the probed body): free space only up to it
    with Session() as s:
        b = spawn(s, make_object("box:0.1,0.06,0.04"), fixed=True)
        wall = s.call("createMultiBody", baseMass=0, basePosition=[0.1, 0.3, 0.02],
                      baseCollisionShapeIndex=s.call("createCollisionShape",
                                                     s.p.GEOM_BOX,
                                                     halfExtents=[0.01, 0.05, 0.05]))
        assert wall >= 0
        for mode in ("contact", "ray"):
            t = probe(s, b, [0.2, 0.3, 0.02], [0, 0.3, 0.02], mode=mode)
            # the wall's face is at x = 0.11: 0.09 m from the origin
            assert not t.hit and t.travel == pytest.approx(0.09, abs=1e-3)


def test_cylinder_side():
    with Session() as s:
        b = spawn(s, make_object("cylinder:0.04,0.08"), fixed=True)
        a = np.radians(30)
        o = [0.2 * np.cos(a), 0.2 * np.sin(a), 0.04]
        for mode in ("ray", "contact"):
            t = probe(s, b, o, [0, 0, 0.04], mode=mode)
            r = np.linalg.norm(t.point[:2])
            # the 48-gon lies between its inradius and circumradius
            assert 0.04 * np.cos(np.pi / 48) - 1e-4 < r < 0.04 + 2e-4
            assert np.degrees(np.arccos(t.normal[:2] @ [np.cos(a), np.sin(a)])) < 4.0


def test_noise_is_seeded_and_has_the_set_size(box_session):
    s, b = box_session
    noise = ProbeNoise(sigma_p=1e-3, sigma_n=np.radians(2))
    pts = [probe(s, b, [0.2, 0, 0.02], [0, 0, 0.02], mode="ray", noise=noise,
                 rng=np.random.default_rng(k)).point for k in range(60)]
    spread = np.std(np.array(pts), axis=0)
    assert np.all((spread > 5e-4) & (spread < 2e-3))
    a = probe(s, b, [0.2, 0, 0.02], [0, 0, 0.02], noise=noise, rng=np.random.default_rng(3))
    c = probe(s, b, [0.2, 0, 0.02], [0, 0, 0.02], noise=noise, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(a.point, c.point)


def test_validation(box_session):
    s, b = box_session
    with pytest.raises(ValueError, match="unknown probe mode"):
        probe(s, b, [0, 0, 1], [0, 0, 0], mode="laser")
    with pytest.raises(ValueError, match="non-zero"):
        probe(s, b, [0, 0, 1], [0, 0, 1])
    with pytest.raises(ValueError, match=">= 0"):
        ProbeNoise(sigma_p=-1)



@pytest.mark.parametrize(("slope_deg", "force"), [
    (2.0, 2.0 / np.sin(np.radians(2.0))),  # the wedge's balance, as the engine has it
    (0.5, 2.0 / np.sin(np.radians(1.0))),  # flatter than a degree: the floor
])
def test_a_probe_wedged_on_a_ledge_reports_the_force_that_balances_its_push(slope_deg, force):
    """The L-prism's notch: its floor y = 1/120 m (normal +y) and its riser x = 1/120 m.
    The probe runs along the floor, sloping into it by slope_deg, aimed at the riser 0.2 mm
    less than the tip's radius above the floor, so the sphere meets the floor first. The
    arm holds the sphere on its line, so the floor wedges it: along the approach the
    floor's normal force N balances the 2 N push as N sin(slope) = 2 (by hand). The
    touch is on the floor, its normal +y. At 0.5 degrees the engine's 229 N is still
    the balance, but the probe floors the angle at 1 degree (sim.probe.WEDGE_DEG): near
    parallel the engine's figure is its solver's (5e9 N on one development object)."""
    from graspsense.sim.probe import PROBE_RADIUS

    floor = riser = 0.05 / 6
    a = np.radians(slope_deg)
    d = np.array([-np.cos(a), -np.sin(a), 0.0])
    aimed = np.array([riser, floor + PROBE_RADIUS - 0.2e-3, 0.03])
    with Session() as s:
        b = spawn(s, make_object("lshape"), fixed=True)
        t = probe(s, b, aimed - 0.09 * d, aimed)
    assert t.hit
    np.testing.assert_allclose(t.normal, [0, 1, 0], atol=1e-3)
    assert t.point[1] == pytest.approx(floor, abs=2e-5)
    assert riser < t.point[0] < aimed[0] - 0.09 * d[0]  # on the floor, short of the riser
    assert t.force == pytest.approx(force, rel=0.02)


def test_the_normal_force_is_the_push_over_the_contacts_cosine():
    # by hand: head-on the push itself; at 45 degrees 2 / cos 45; along the approach the
    # cosine is floored at sin(1 deg), so the figure stays 2 / sin(1 deg)
    from graspsense.sim.probe import _normal_force

    d = np.array([-1.0, 0.0, 0.0])
    assert _normal_force(2.0, [1.0, 0.0, 0.0], d) == pytest.approx(2.0)
    assert _normal_force(2.0, [np.sqrt(0.5), 0.0, np.sqrt(0.5)], d) == pytest.approx(
        2.0 * np.sqrt(2.0))
    assert _normal_force(2.0, [0.0, 0.0, 1.0], d) == pytest.approx(2.0 / np.sin(np.radians(1)))
