"""modeling.spatial.force_model: grid diagrams, 2-D series, incremental updates, WLS."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.modeling.base.geometry import triangle_normals
from graspsense.modeling.fixtures import object_mesh
from graspsense.modeling.meshes import sphere_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.force_model import (
    ForceModel3D,
    Series2D,
    sample_patches,
    series_from_grid,
    wls_fit,
)
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.modeling.spatial.surface_coords import SphericalParam
from graspsense.modeling.spatial.touch import integrate_touch


@pytest.fixture(scope="module")
def sphere_model():
    t = sphere_mesh(0.05, 4)
    fm = ForceModel3D(SphericalParam(np.zeros(3)), (64, 32), (4, 4))
    fm.build(np.arange(len(t)), t, triangle_normals(t))
    return t, fm


def test_sphere_force_channels_match_their_fourier_limits(sphere_model):
    # On a sphere about its centre the inward normal is -(sin v cos u, sin v sin u, cos v)
    # and r x n = 0. With v' = 2v the polar factor sin v (v in [0, pi]) has mean 2/pi, so
    # fx = -sin v cos u has F[+-1, 0] = -(1/2)(2/pi) = -1/pi, fy = -sin v sin u has
    # F[1, 0] = -(2/pi) / (2i) = i/pi. Cell averaging and the polyhedral sphere perturb this
    # by O(1/U^2) and O(mesh): tolerance 3e-3.
    _, fm = sphere_model
    mm, nn = fm.harmonics
    F = fm.F
    assert F[mm + 1, nn, 0] == pytest.approx(-1 / np.pi, abs=3e-3)
    assert F[mm - 1, nn, 0] == pytest.approx(-1 / np.pi, abs=3e-3)
    assert F[mm + 1, nn, 1] == pytest.approx(1j / np.pi, abs=3e-3)
    assert np.max(np.abs(F[..., 3:])) < 1e-4  # no moments about the centre
    assert np.all(fm.weight > 0) and not np.any(fm.flagged)


def test_cube_moment_channels_on_a_face():
    # cube of side 6 cm centred at (0, 0, 3 cm): on the +x face n = (-1, 0, 0) and
    # r = (0.03, y, z - 0.03), so r x n = (0, -(z - 0.03), y).
    t = object_mesh("cube")
    c = np.array([0, 0, 0.03])
    prm = SphericalParam(c)
    fm = ForceModel3D(prm, (64, 32), (4, 4))
    fm.build(np.arange(len(t)), t, triangle_normals(t))
    u, v = fm.cell_uv()
    d = np.c_[np.sin(v) * np.cos(u), np.sin(v) * np.sin(u), np.cos(v)]
    s = 0.03 / np.maximum(d[:, 0], 1e-9)  # where the centre ray meets the plane x = 0.03
    hit = s[:, None] * d
    face = (d[:, 0] > 0) & (np.abs(hit[:, 1]) < 0.025) & (np.abs(hit[:, 2]) < 0.025)
    assert face.sum() > 20
    np.testing.assert_allclose(fm.values[face, :3], [[-1, 0, 0]] * int(face.sum()), atol=1e-12)
    np.testing.assert_allclose(fm.values[face, 3], 0, atol=1e-12)
    np.testing.assert_allclose(fm.values[face, 4], -hit[face, 2], atol=1e-3)
    np.testing.assert_allclose(fm.values[face, 5], hit[face, 1], atol=1e-3)


def test_series_reproduces_a_known_trigonometric_grid():
    nu, nv = 16, 12
    u = 2 * np.pi * (np.arange(nu) + 0.5) / nu
    v = np.pi * (np.arange(nv) + 0.5) / nv
    U, V = np.meshgrid(u, v, indexing="ij")
    g = 2 + np.cos(U) - 3 * np.sin(2 * U + 2 * V)  # v' = 2v: harmonic (2, 1)
    s = series_from_grid(g[..., None], (3, 3), 2 * np.pi, np.pi)
    np.testing.assert_allclose(s.evaluate(U.ravel(), V.ravel())[:, 0], g.ravel(), atol=1e-12)
    # off the grid too: the series is exact for a trigonometric polynomial it contains
    x, y = np.array([0.1, 4.0]), np.array([0.3, 2.9])
    np.testing.assert_allclose(s.evaluate(x, y)[:, 0],
                               2 + np.cos(x) - 3 * np.sin(2 * x + 2 * y), atol=1e-12)


@given(st.floats(0, 2 * np.pi), st.floats(0, np.pi))
def test_gradient_matches_finite_differences(u, v):
    rng = np.random.default_rng(3)
    F = rng.normal(size=(5, 5, 2)) + 1j * rng.normal(size=(5, 5, 2))
    F = F + np.conj(F[::-1, ::-1])  # a real series
    s = Series2D(F, 2 * np.pi, np.pi)
    du, dv = s.gradient([u], [v])
    h = 1e-6
    np.testing.assert_allclose(du, (s.evaluate([u + h], [v]) - s.evaluate([u - h], [v])) / (2 * h),
                               atol=1e-5)
    np.testing.assert_allclose(dv, (s.evaluate([u], [v + h]) - s.evaluate([u], [v - h])) / (2 * h),
                               atol=1e-5)


@given(st.floats(0, 2 * np.pi), st.floats(0, np.pi), st.integers(0, 3), st.integers(0, 3))
def test_one_point_value_and_slopes_equal_the_vectorised_ones(u, v, mm, nn):
    rng = np.random.default_rng(mm * 4 + nn)
    F = rng.normal(size=(2 * mm + 1, 2 * nn + 1, 6)) + 1j * rng.normal(
        size=(2 * mm + 1, 2 * nn + 1, 6))
    F = F + np.conj(F[::-1, ::-1])  # a real series
    s = Series2D(F, 2 * np.pi, np.pi)
    val, du, dv = s.at(u, v)
    gu, gv = s.gradient([u], [v])
    np.testing.assert_allclose(val, s.evaluate([u], [v])[0], atol=1e-12)
    np.testing.assert_allclose(du, gu[0], atol=1e-12)
    np.testing.assert_allclose(dv, gv[0], atol=1e-12)


def test_a_reader_reads_the_series_as_it_was_made():
    rng = np.random.default_rng(1)
    F = rng.normal(size=(5, 3, 6)) + 1j * rng.normal(size=(5, 3, 6))
    s = Series2D(F + np.conj(F[::-1, ::-1]), 2 * np.pi, np.pi)
    read = s.reader()
    before = [x.copy() for x in s.at(0.7, 1.1)]
    for x, y in zip(read(0.7, 1.1), before, strict=True):
        np.testing.assert_array_equal(x, y)
    s.F *= 2.0  # an in-place update (as ForceModel3D.update makes): a copy is not told
    for x, y in zip(read(0.7, 1.1), before, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_allclose(s.at(0.7, 1.1)[0], 2 * before[0], rtol=1e-12)


def test_summed_channel_blocks_are_the_series_of_the_summed_diagram():
    # the transform is linear: the series of block sums evaluates to the sum of the
    # blocks' values, here 3 blocks of 2 channels
    rng = np.random.default_rng(0)
    F = rng.normal(size=(5, 3, 6)) + 1j * rng.normal(size=(5, 3, 6))
    s = Series2D(F + np.conj(F[::-1, ::-1]), 2 * np.pi, 1.0)
    u, v = rng.uniform(0, 2 * np.pi, 7), rng.uniform(0, 1, 7)
    np.testing.assert_allclose(s.summed(3).evaluate(u, v),
                               s.evaluate(u, v).reshape(7, 3, 2).sum(axis=1), atol=1e-12)
    assert s.summed(1).F.shape == (5, 3, 6)
    with pytest.raises(ValueError, match="6 channels do not split into 4 blocks"):
        s.summed(4)
    with pytest.raises(ValueError, match="do not split into 0 blocks"):
        s.summed(0)


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 10_000))
def test_incremental_updates_equal_a_batch_recompute(seed):
    # hundreds of random touches (reposition, subdivide, new) and removals on a model,
    # each applied incrementally; then the coefficients must equal both the transform of
    # the current grid and a fresh build from the final patch set, to rounding error.
    rng = np.random.default_rng(seed)
    t = sphere_mesh(0.05, 2)
    model = PatchModel(t, 2e-3)
    prm = SphericalParam(np.zeros(3))
    fm = ForceModel3D(prm, (32, 16), (5, 5), ContactModel3D("friction", edges=4))
    fm.build(model.ids, model.triangles, model.normals)
    for _ in range(200):
        if rng.random() < 0.1 and len(model) > 50:
            row = int(rng.integers(len(model)))
            fm.update(removed=[model.remove(row)])
            continue
        row = int(rng.integers(len(model)))
        p = model.centroids[row] + rng.normal(0, 1e-3, 3)
        n = model.normals[row] + rng.normal(0, 0.5, 3)
        up = integrate_touch(model, p, n / np.linalg.norm(n))
        ch = up.added + up.modified
        rows = [model.index_of(i) for i in ch]
        fm.update(removed=up.removed + up.modified, added_ids=ch,
                  added_tris=model.triangles[rows], added_normals=model.normals[rows])
    np.testing.assert_allclose(fm.F, fm.batch_series().F, atol=1e-13)
    fresh = ForceModel3D(prm, (32, 16), (5, 5), ContactModel3D("friction", edges=4))
    fresh.build(model.ids, model.triangles, model.normals)
    np.testing.assert_allclose(fm.F, fresh.F, atol=1e-13)
    np.testing.assert_allclose(fm.values, fresh.values, atol=1e-13)


def test_update_cost_follows_the_change_not_the_model():
    # a small added triangle touches the same few cells however large the model is
    prm = SphericalParam(np.zeros(3))
    cells = []
    for sub in (2, 4):
        t = sphere_mesh(0.05, sub)
        fm = ForceModel3D(prm, (64, 32), (4, 4))
        fm.build(np.arange(len(t)), t, triangle_normals(t))
        tri = np.array([[0.0505, 0, 0], [0.0505, 0.003, 0], [0.0505, 0, 0.003]])
        out = fm.update(added_ids=[10**6], added_tris=tri[None],
                        added_normals=np.array([[1.0, 0, 0]]))
        cells.append(len(out["cells"]))
    assert cells[0] == cells[1] and cells[0] <= 4


def test_wls_and_dft_agree_on_complete_data(sphere_model):
    t, fm = sphere_model
    s = sample_patches(t, triangle_normals(t), fm.param, fm.grid, fm.contact, fm.origin)
    w = wls_fit(s, fm.harmonics, fm.param.period_u, fm.param.period_v)
    mm, nn = fm.harmonics
    assert w.F[mm + 1, nn, 0] == pytest.approx(-1 / np.pi, abs=5e-3)
    assert np.max(np.abs(w.F - fm.F)) < 0.05
    np.testing.assert_allclose(w.F, np.conj(w.F[::-1, ::-1]), atol=1e-12)  # a real series


def test_wls_beats_the_zero_filled_grid_on_partial_coverage(sphere_model):
    t, fm = sphere_model
    keep = t.mean(axis=1)[:, 2] > 0.01
    part = ForceModel3D(fm.param, fm.grid, fm.harmonics)
    part.build(np.arange(len(t))[keep], t[keep], triangle_normals(t[keep]))
    s = sample_patches(t[keep], triangle_normals(t[keep]), fm.param, fm.grid, fm.contact,
                       fm.origin)
    w = wls_fit(s, fm.harmonics, fm.param.period_u, fm.param.period_v)

    def rms(series):
        d = series.evaluate(s.u, s.v) - s.w
        return np.sqrt(np.sum(s.area[:, None] * d**2) / s.area.sum())

    assert np.sum(part.weight == 0) > 0
    assert rms(w) < 0.6 * rms(part.series)


def test_validation():
    prm = SphericalParam(np.zeros(3))
    with pytest.raises(ValueError, match="need a grid of at least 17x9"):
        ForceModel3D(prm, (16, 16), (8, 4))
    with pytest.raises(ValueError, match="positive"):
        ForceModel3D(prm, (0, 16), (1, 1))
    with pytest.raises(ValueError, match="need a grid of at least"):
        series_from_grid(np.zeros((4, 4, 1)), (2, 2), 1.0, 1.0)


def test_outermost_hit_wins_and_the_cell_is_flagged():
    # a small sphere inside a big one: every ray from the centre meets both; the diagram
    # must be the outer sphere's (inward normals point at the centre: fx = -sin v cos u)
    # and every cell covered by both is flagged
    outer = sphere_mesh(0.05, 3)
    inner = sphere_mesh(0.02, 3)
    t = np.r_[outer, inner]
    prm = SphericalParam(np.zeros(3))
    both = ForceModel3D(prm, (32, 16), (4, 4))
    both.build(np.arange(len(t)), t, triangle_normals(t))
    alone = ForceModel3D(prm, (32, 16), (4, 4))
    alone.build(np.arange(len(outer)), outer, triangle_normals(outer))
    np.testing.assert_allclose(both.values, alone.values, atol=1e-12)
    assert both.flagged.mean() > 0.95 and not alone.flagged.any()
