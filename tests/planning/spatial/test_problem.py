"""planning.spatial.problem: surface coordinates onto the mesh, scaled 6-D generators, and the
sufficiency LP on textbook spatial grasps."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.modeling.meshes import box_mesh, prism_mesh, sphere_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.problem import NoAccessibleSurface, SpatialProblem
from graspsense.planning.tasks import hypercube

CUBE = box_mesh((0.06, 0.06, 0.06))  # base at z = 0, centre (0, 0, 0.03)


def _cube(kind="friction", **kw):
    return SpatialProblem(CUBE, ContactModel3D(kind, mu=0.8), hypercube(6), **kw)


def _uv_of(P, points):
    u, v = P.param.uv(np.asarray(points, float))
    return np.c_[u, v]


def test_prism_coordinates_cast_onto_the_sides_and_caps():
    P = _cube()
    # the prism parameterisation: v = cap + (1 - 2 cap) z / h on the sides
    h = P.surface([[0.0, 0.5], [np.pi / 2, 0.2 + 0.6 * (0.01 / 0.06)], [0.3, 0.95]])
    np.testing.assert_allclose(h.points[0], [0.03, 0.0, 0.03], atol=1e-12)
    np.testing.assert_allclose(h.normals[0], [-1.0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(h.points[1], [0.0, 0.03, 0.01], atol=1e-12)
    # the top cap: v = 1 - cap rho / R, a vertical ray from above
    assert h.points[2, 2] == pytest.approx(0.06) and h.normals[2] @ [0, 0, 1] == -1.0
    assert h.valid.all()


def test_spherical_coordinates_on_a_sphere_hit_its_radius():
    S = sphere_mesh(0.05, 3) + [0, 0, 0.05]
    P = SpatialProblem(S, ContactModel3D(), hypercube(6), param="spherical")
    rng = np.random.default_rng(0)
    uv = np.c_[rng.uniform(0, 2 * np.pi, 20), rng.uniform(0.3, np.pi - 0.3, 20)]
    h = P.surface(uv)
    r = np.linalg.norm(h.points - P.origin, axis=1)
    assert np.all((r > 0.049) & (r <= 0.0500001))  # the icosphere lies inside its radius
    # the inward normal points roughly to the centre
    assert np.all(np.einsum("ij,ij->i", h.normals, P.origin - h.points) / r > 0.98)


def test_accessibility_min_height_v_range_and_wrapping_ranges():
    P = _cube()
    low = [0.0, 0.2 + 0.6 * (0.005 / 0.06)]  # 5 mm above the base
    assert list(P.accessible([low, [0.0, 0.5]])) == [False, True]
    P.v_range = P.side_band()
    assert not P.accessible([[0.3, 0.95]])[0]  # the top cap is not a side
    P.ranges = [((6.0, 0.2), (0.2, 0.8))]  # across the seam at u = 0
    assert list(P.accessible([[0.1, 0.5], [3.0, 0.5], [6.1, 0.5]], [0, 0, 0])) == [
        True, False, True]
    uv = P.sample(np.random.default_rng(1), 0)
    assert P.accessible(uv[None], [0])[0]


def test_margins_keep_contacts_off_valleys_and_ridges():
    P = _cube(edge_margin=0.008, ridge_margin=0.008)
    assert len(P.creases) == 12  # the cube's edges, all ridges
    # on the +x face at height 3 cm: 3 cm from the vertical edges at y = +-0.03
    near = _uv_of(P, [[0.03, 0.025, 0.03]])  # 5 mm from the edge at y = 0.03
    closer = _uv_of(P, [[0.03, 0.029, 0.03]])  # 1 mm from it
    mid = _uv_of(P, [[0.03, 0.0, 0.03]])
    assert not P.accessible(near)[0] and P.accessible(mid)[0]
    assert _cube().accessible(near)[0]  # without a margin it is fine
    # by default a ridge keeps a quarter of the edge margin (2 mm): 5 mm is enough
    P = _cube(edge_margin=0.008)
    assert P.ridge_margin == pytest.approx(0.002)
    assert P.accessible(near)[0] and not P.accessible(closer)[0]


def test_a_valley_keeps_the_whole_edge_margin():
    """The L-prism's notch corner is its one valley: at 5 mm from it a fingertip of 8 mm
    radius would touch the other wall too; 5 mm from a ridge it touches one face."""
    from graspsense.modeling.planar.contours import make_contour

    t = prism_mesh(make_contour("lshape"), 0.05, 0.06)
    P = SpatialProblem(t, ContactModel3D("friction", mu=0.5), hypercube(6),
                       edge_margin=0.008)
    assert len(P._valleys) == 1
    corner = P._valleys[0][0, :2]  # the vertical valley's footprint
    # the notch's walls leave the corner along +x and +y (the notch is the upper right)
    hit = P.surface(_uv_of(P, [[corner[0] + 0.005, corner[1], 0.03]]))
    assert hit.valid[0] and np.linalg.norm(hit.points[0, :2] - corner) == pytest.approx(
        0.005, abs=1e-6)
    uv = _uv_of(P, hit.points)
    assert not P.accessible(uv)[0]
    assert SpatialProblem(t, ContactModel3D("friction", mu=0.5), hypercube(6)).accessible(uv)[0]


def test_v_bounds_by_hand_and_never_cut_off_an_accessible_contact():
    # the cube: side 6 cm, caps take v < 0.2 and v > 0.8, the sides 0.6 of v over 6 cm,
    # so 1 cm of height is 0.1 of v
    P = _cube(edge_margin=0.008, ridge_margin=0.008, min_height=0.012)
    assert P.v_bounds(0) == pytest.approx((0.2 + 0.12, 1.0))  # 12 mm up; the top cap open
    P.v_range = P.side_band()
    assert P.v_bounds(0) == pytest.approx((0.32, 0.8 - 0.08))  # and 8 mm below the rim
    # the rims are ridges: by default 2 mm below them is enough
    assert _cube(edge_margin=0.008, min_height=0.012, v_range=P.side_band()).v_bounds(0) \
        == pytest.approx((0.32, 0.8 - 0.02))
    P.ranges = [((0.0, 1.0), (0.5, 0.9)), ((0.0, 1.0), (0.0, 0.4))]
    assert P.v_bounds(0) == pytest.approx((0.5, 0.72))
    assert P.v_bounds(1) == pytest.approx((0.32, 0.4))
    # whatever is accessible lies within the bounds (a necessary condition)
    P.ranges = None
    for vr in (None, P.side_band()):
        P.v_range = vr
        uv = np.c_[np.linspace(0, 2 * np.pi, 4000, endpoint=False),
                   np.random.default_rng(0).uniform(0, 1, 4000)]
        ok = P.accessible(uv)
        lo, hi = P.v_bounds(0)
        assert ok.any() and (uv[ok, 1] >= lo - 1e-12).all() and (uv[ok, 1] <= hi + 1e-12).all()
        # and the bounds are tight where the sides meet them: just inside is accessible
        assert P.accessible([[0.0, lo + 1e-6]])[0]


def test_generators_are_the_contact_model_with_moments_over_rho():
    P = _cube("frictionless")
    g = P.generators([[0.0, 0.5]])  # at (0.03, 0, 0.03), pushing along -x
    # r = p - centre = (0.03, 0, 0): the force (-1, 0, 0) has no moment about the centre
    np.testing.assert_allclose(g, [[-1, 0, 0, 0, 0, 0]], atol=1e-12)
    g = P.generators([[np.pi / 2, 0.2 + 0.6 * (0.05 / 0.06)]])  # (0, 0.03, 0.05)
    # r = (0, 0.03, 0.02), f = (0, -1, 0): r x f = (0.02, 0, 0), over rho
    np.testing.assert_allclose(g[0], [0, -1, 0, 0.02 / P.rho, 0, 0], atol=1e-12)
    assert P.rho == pytest.approx(np.sqrt(3) * 0.03)


@pytest.mark.parametrize("kind", ["friction", "soft", "frictionless"])
@given(st.integers(0, 10_000))
@settings(max_examples=30, deadline=None)
def test_one_contacts_wrenches_in_floats_equal_the_vectorised_path(kind, seed):
    # one contact takes the plain-float path, two the vectorised one: the same numbers,
    # also where the azimuthal direction degenerates (on the axis, a normal along z)
    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D(kind, mu=0.6),
                       hypercube(6))
    rng = np.random.default_rng(seed)
    p = P.origin + rng.normal(size=(4, 3)) * 0.03
    n = rng.normal(size=(4, 3))
    p[2, :2] = P.origin[:2]  # on the axis
    n[3] = (0.0, 0.0, -1.0)  # along z
    n /= np.linalg.norm(n, axis=1)[:, None]
    many = P.contact_wrenches(p, n)
    for i in range(4):
        np.testing.assert_allclose(P.contact_wrenches(p[i:i + 1], n[i:i + 1])[0], many[i],
                                   rtol=0, atol=1e-15)


@pytest.mark.parametrize("param", ["prism", "spherical"])
@given(st.integers(0, 10_000))
@settings(max_examples=20, deadline=None)
def test_one_ray_in_floats_equals_the_vectorised_rays(param, seed):
    mesh = box_mesh((0.06, 0.06, 0.06)) if param == "prism" else sphere_mesh(0.05)
    P = SpatialProblem(mesh, ContactModel3D("friction", mu=0.5), hypercube(6), param=param)
    pu, pv = P.periods
    rng = np.random.default_rng(seed)
    uv = np.c_[rng.uniform(0, pu, 50), rng.uniform(0, pv, 50)]
    uv[:5, 1] = [0.0, pv, 0.2 * pv, 0.8 * pv, 0.5 * pv]  # poles, the caps' edges, equator
    np.testing.assert_array_equal(np.array([P._one_ray(u, v) for u, v in uv.tolist()]),
                                  P._rays(uv))


def test_cached_generators_and_hits_equal_fresh_ones():
    # the caches must be invisible: a second call, a call after clear_caches and a call
    # mixing cached and new coordinates all equal
    # the contact wrenches of fresh ray casts
    P = _cube()
    rng = np.random.default_rng(3)
    uv = np.c_[rng.uniform(0, 2 * np.pi, 5), rng.uniform(0.25, 0.75, 5)]
    first = P.generators(uv)
    h = P.surface(uv)
    np.testing.assert_array_equal(first, P.contact_wrenches(h.points, h.normals)
                                  .reshape(-1, 6))
    np.testing.assert_array_equal(P.generators(uv), first)
    P.clear_caches()
    assert not P._hit_cache and not P._gen_cache
    np.testing.assert_array_equal(P.generators(uv), first)
    more = np.r_[uv[:2], [[0.3, 0.5]], uv[3:]]
    h = P.surface(more)
    np.testing.assert_array_equal(P.generators(more), P.contact_wrenches(
        h.points, h.normals).reshape(-1, 6))


def test_the_goal_from_cached_extents_is_the_goal_of_the_stacked_generators():
    # goal() adds up each contact's cached extents; goal_of() projects the stacked
    # generators at once: the same verdict over random three-contact grasps, before and
    # after the task changes (the extents of the old task must not be reused)
    from graspsense.planning.tasks import parse_task

    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.5),
                       hypercube(6), edge_margin=0.005)
    P.v_range = P.side_band()
    rng = np.random.default_rng(4)
    grasps = [np.array([P.sample(rng, j) for j in range(3)]) for _ in range(60)]
    verdicts = []
    for task in (hypercube(6), parse_task("+fz", dim=6), hypercube(6)):
        P.task = task
        for uv in grasps:
            assert P.goal(uv) == P.goal_of(P.generators(uv))
        verdicts.append([P.goal(uv) for uv in grasps])
    assert any(verdicts[0]) and not all(verdicts[0])  # both verdicts occur
    assert verdicts[0] == verdicts[2] and verdicts[0] != verdicts[1]
    P.clear_caches()
    assert not P._ext_cache


def test_summed_model_is_the_sum_of_the_model_generators():
    P = _cube()
    uv = np.c_[np.linspace(0, 6, 9), np.linspace(0.1, 0.9, 9)]
    for k in ((1, 1), (4, 4), None):
        series = P.model(k)
        np.testing.assert_allclose(P.summed_model(series).evaluate(uv[:, 0], uv[:, 1]),
                                   P.model_wrench(series, uv).sum(axis=1), atol=1e-12)


def _moller_trumbore(tris, o, d):
    """Reference first hit (t, triangle) of one ray, triangle by triangle."""
    best = (np.inf, -1)
    for k, (a, b, c) in enumerate(tris):
        e1, e2 = b - a, c - a
        p = np.cross(d, e2)
        det = e1 @ p
        if abs(det) < 1e-14:
            continue
        tv = o - a
        u = tv @ p / det
        q = np.cross(tv, e1)
        v = d @ q / det
        t = e2 @ q / det
        if u >= -1e-12 and v >= -1e-12 and u + v <= 1 + 1e-12 and 0 < t < best[0]:
            best = (t, k)
    return best


@pytest.mark.parametrize("mesh", ["sphere", "lshape"])
def test_ray_casts_equal_moller_trumbore_one_ray_and_many(mesh):
    from graspsense.modeling.fixtures import object_mesh

    tris = sphere_mesh(0.05, 2) if mesh == "sphere" else object_mesh("lshape")
    P = SpatialProblem(tris, ContactModel3D(), hypercube(6))
    rng = np.random.default_rng(4)
    # rays from outside toward random points near the middle, some missing entirely
    o = rng.normal(size=(60, 3))
    o = 0.3 * o / np.linalg.norm(o, axis=1, keepdims=True) + P.origin
    d = P.origin + rng.normal(0, 0.04, (60, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:5] *= -1  # and a few pointing away: certain misses
    rays = np.c_[o, d]
    ref = [_moller_trumbore(P.triangles, r[:3], r[3:]) for r in rays]
    th, tri = P.cast_rays(rays)
    one = [P.cast_rays(r[None]) for r in rays]
    assert sum(k >= 0 for _, k in ref) > 25 and all(k == -1 for _, k in ref[:5])
    np.testing.assert_array_equal(tri, [k for _, k in ref])
    np.testing.assert_allclose(th, [t for t, _ in ref], rtol=1e-12)
    np.testing.assert_array_equal([k[0] for _, k in one], tri)
    np.testing.assert_allclose([t[0] for t, _ in one], th, rtol=1e-12)


def test_textbook_spatial_grasps():
    def q(P, pts):
        return P.evaluate(_uv_of(P, pts))

    mid = [[0.03, 0, 0.03], [-0.03, 0, 0.03]]
    # two antipodal point contacts with friction cannot resist a twist about their axis
    f2 = q(_cube("friction"), mid)
    assert not f2.sufficient and f2.rank == 5 and f2.epsilon == 0.0
    # soft fingers add the torsion: force closure
    s2 = q(_cube("soft"), mid)
    assert s2.sufficient and s2.rank == 6 and s2.epsilon > 0
    # three contacts with friction at 120 degrees around a cylinder-like box section
    a = np.radians([0, 120, 240])
    three = q(_cube("friction"), np.c_[0.03 * np.cos(a) / np.maximum(
        np.abs(np.cos(a)), np.abs(np.sin(a))), 0.03 * np.sin(a) / np.maximum(
        np.abs(np.cos(a)), np.abs(np.sin(a))), np.full(3, 0.03)])
    assert three.sufficient and three.epsilon > 0
    # every contact on one face: nothing pulls back
    one = q(_cube("friction"), [[0.03, -0.01, 0.02], [0.03, 0.01, 0.02], [0.03, 0, 0.04]])
    assert not one.sufficient and not one.covered


def test_the_final_model_follows_the_true_generators_on_a_face():
    P = _cube(harmonics=(8, 8))
    uv = [[0.0, 0.5], [np.pi, 0.5]]
    err = np.abs(P.model_wrench(P.model(), uv).reshape(-1, 6) - P.generators(uv))
    assert err.max() < 0.15  # the 8 x 8 series of a face's constant force, mid-face
    assert P.schedule() == [(1, 1), (2, 2), (4, 4), (8, 8)]
    assert P.model((2, 2)).harmonics == (2, 2)


def test_validation():
    with pytest.raises(ValueError, match=r"shape \(n, 3, 3\)"):
        SpatialProblem(np.zeros((3, 3)), ContactModel3D(), hypercube(6))
    with pytest.raises(ValueError, match="6-D task"):
        SpatialProblem(CUBE, ContactModel3D(), hypercube(3))
    P = _cube()
    P.min_height = 1.0
    with pytest.raises(NoAccessibleSurface, match="contact 0 has no accessible surface"):
        P.sample(np.random.default_rng(0), 0, tries=20)


def test_an_object_too_low_for_a_fingertip_says_so():
    # a slab 6 mm tall: every side point lies below the 10 mm a fingertip's centre needs
    # above the table, so no contact can be placed, and the error says why in numbers
    slab = box_mesh((0.06, 0.04, 0.006))
    P = SpatialProblem(slab, ContactModel3D(), hypercube(6), edge_margin=0.008)
    P.v_range = P.side_band()
    msg = (r"contact 0 has no accessible surface: the object stands 6\.0 mm tall, and a "
           r"contact must be 10 mm above the table .* and 2 mm below the top rim")
    with pytest.raises(NoAccessibleSurface, match=msg):
        P.sample(np.random.default_rng(0), 0, tries=50)
    # the 6 cm cube with the height asked raised to 1 m: the same reason, its own numbers
    P = _cube()
    P.min_height = 1.0
    with pytest.raises(NoAccessibleSurface, match=r"stands 60\.0 mm tall"):
        P.sample(np.random.default_rng(0), 0, tries=20)


def test_a_surface_judge_keeps_contacts_off_the_triangles_it_refuses():
    # the judge sees each hit's point and triangle row: refusing the +x face's two
    # triangles makes a contact there inaccessible and leaves the -x face as it was;
    # refusing every triangle leaves no start
    P = _cube()
    uv = np.array([[0.0, 0.5], [np.pi, 0.5]])  # mid +x face, mid -x face
    assert P.accessible(uv).all()
    h = P.surface(uv)
    plus_x = set(np.flatnonzero(P.outward[:, 0] > 0.9).tolist())
    assert h.triangle[0] in plus_x and h.triangle[1] not in plus_x
    seen = []

    def judge(p, tri):
        seen.append((np.array(p), int(tri)))
        return tri not in plus_x

    P.surface_ok = judge
    assert P.accessible(uv).tolist() == [False, True]
    np.testing.assert_allclose([p for p, _ in seen], h.points)  # mid-face: (+-0.03, 0, 0.03)
    assert [t for _, t in seen] == h.triangle.tolist()
    P.surface_ok = lambda p, tri: False
    with pytest.raises(NoAccessibleSurface, match="contact 1 has no accessible surface"):
        P.sample(np.random.default_rng(0), 1, tries=20)
    P.surface_ok = None
    assert P.accessible(uv).all()


def test_update_surface_is_the_batch_model_of_the_new_surface():
    # move the +x face of the cube 5 mm out (a touch repositioning its two triangles):
    # the incrementally updated problem must equal one built from scratch on the new
    # surface (same coordinates: the parameterisation of the first surface is kept)
    P = _cube(ids=np.arange(100, 112))
    n = np.cross(CUBE[:, 1] - CUBE[:, 0], CUBE[:, 2] - CUBE[:, 0])
    px = np.flatnonzero(n[:, 0] > 0)
    moved = CUBE.copy()
    moved[px] += [0.005, 0.0, 0.0]
    out = P.update_surface(removed=100 + px, added_ids=[200, 201], added_triangles=moved[px])
    assert len(out["cells"]) > 0
    ref = _cube()
    ref.force_model.build(np.r_[np.delete(np.arange(100, 112), px), 200, 201],
                          np.concatenate([np.delete(CUBE, px, 0), moved[px]]),
                          np.concatenate([np.delete(ref.outward, px, 0), ref.outward[px]]))
    np.testing.assert_allclose(P.force_model.F, ref.force_model.F, atol=1e-12)
    # and the surface casts onto the moved face
    h = P.surface([[0.0, 0.5]])
    np.testing.assert_allclose(h.points[0], [0.035, 0.0, 0.03], atol=1e-12)
    assert sorted(P.ids.tolist())[-2:] == [200, 201]


def test_update_surface_validation():
    P = _cube()
    with pytest.raises(ValueError, match="no triangles with ids"):
        P.update_surface(removed=[99])
    with pytest.raises(ValueError, match="1 added ids for 2 added triangles"):
        P.update_surface(added_ids=[50], added_triangles=CUBE[:2])
    with pytest.raises(ValueError, match="already in the surface"):
        P.update_surface(added_ids=[3], added_triangles=CUBE[:1])
    with pytest.raises(ValueError, match="leave no surface"):
        P.update_surface(removed=range(12))
    with pytest.raises(ValueError, match="distinct integers"):
        _cube(ids=np.zeros(12, int))
