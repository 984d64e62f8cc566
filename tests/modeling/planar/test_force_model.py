"""modeling.planar.force_model: sampled diagrams, Fourier coefficients, series and derivative."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import make_contour
from graspsense.modeling.planar.force_model import (
    ExactForceModel,
    FourierForceModel,
    build_force_model,
    channel_names,
    fourier_coefficients,
    max_harmonics,
)


def _square_model(samples, harmonics, kind="frictionless"):
    exact = ExactForceModel(make_contour("square"), ContactModel(kind))
    return exact, build_force_model(exact, samples, harmonics)


def test_square_coefficients_approach_their_continuous_fourier_limits():
    # Continuous limits, theta = 2 pi u / 8 (derived in the square's comments below):
    # fx = -1 on theta in [-pi/4, pi/4), +1 on [3pi/4, 5pi/4), else 0
    #   => A1 = (1/pi) (-2 sin(pi/4) - 2 sin(pi/4)) = -2 sqrt(2) / pi, B1 = 0;
    # fy is fx turned by a quarter turn => B1 = -2 sqrt(2) / pi, A1 = 0;
    # mz = u on every edge, a sawtooth of period 2 (4 cycles per turn), range [-1, 1):
    #   sum_k 2 (-1)^(k+1) / (k pi) sin(k pi u) => B4 = 2 / pi, B8 = -1 / pi, A = 0.
    _, s = _square_model(4096, 12)
    fx, fy, mz = 0, 1, 2
    tol = 10.0 / 4096  # the corner rule biases coefficients by O(1/N) (8/N seen at m = 4k)
    assert s.A[1, fx] == pytest.approx(-2 * np.sqrt(2) / np.pi, abs=tol)
    assert s.B[1, fy] == pytest.approx(-2 * np.sqrt(2) / np.pi, abs=tol)
    assert s.B[1, fx] == pytest.approx(0, abs=tol)
    assert s.B[4, mz] == pytest.approx(2 / np.pi, abs=tol)
    assert s.B[8, mz] == pytest.approx(-1 / np.pi, abs=tol)
    np.testing.assert_allclose(s.A[1:, mz], 0, atol=tol)
    # no moment energy below 4 cycles (other than the corner-rule constant)
    np.testing.assert_allclose(s.B[1:4, mz], 0, atol=1e-12)


def test_one_harmonic_square_moment_is_a_spurious_constant():
    # With N = 64 each edge has 16 samples of the ramp mz = -1 + 2k/16 (k = 0..15): the
    # sample at the corner belongs to the edge that begins there and takes mz = -1, the
    # far end (+1) belongs to the next edge. Their mean is -1/16, so A0/2 = -1/16, and
    # with one harmonic the moment channel is that constant alone.
    exact, s = _square_model(64, 1)
    assert s.A[0, 2] / 2 == pytest.approx(-1 / 16, abs=1e-14)
    assert s.A[1, 2] == pytest.approx(0, abs=1e-14)
    assert s.B[1, 2] == pytest.approx(0, abs=1e-14)
    u = np.linspace(0, 8, 50)
    np.testing.assert_allclose(s.evaluate(u)[:, 2], -1 / 16, atol=1e-14)
    np.testing.assert_allclose(s.derivative(u)[:, 2], 0, atol=1e-14)


@pytest.mark.parametrize("n", [5, 6, 7])
def test_regular_ngon_spectrum(n):
    # A regular n-gon about its centroid: rotating by 2 pi / n maps the shape onto itself,
    # so the moment channel (a scalar) is n-periodic: only harmonics m = 0 mod n; the force
    # channels turn with the shape: only m = +-1 mod n, fundamental at 1 cycle.
    samples = 32 * n  # sample points also map onto each other under the rotation
    exact = ExactForceModel(make_contour(f"ngon:{n}"), ContactModel())
    s = build_force_model(exact, samples)
    m = np.arange(s.harmonics + 1)
    energy = s.A**2 + s.B**2
    moment_ok = m % n == 0
    force_ok = (m % n == 1) | (m % n == n - 1)
    assert np.all(energy[~moment_ok, 2] < 1e-24)
    assert energy[n, 2] > 1e-3
    assert np.all(energy[~force_ok, :2] < 1e-24)
    assert np.argmax(energy[:, 0]) == 1 and np.argmax(energy[:, 1]) == 1


def test_coefficients_of_a_known_trigonometric_polynomial():
    n = 32
    th = 2 * np.pi * np.arange(n) / n
    w = np.c_[3 + 2 * np.cos(2 * th) - 5 * np.sin(3 * th), np.sin(th)]
    a, b = fourier_coefficients(w, 4)
    # g = A0/2 + ... so the constant 3 appears as A0 = 6
    np.testing.assert_allclose(a[:, 0], [6, 0, 2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(b[:, 0], [0, 0, 0, -5, 0], atol=1e-12)
    np.testing.assert_allclose(b[:, 1], [0, 1, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("shape", ["square", "lshape", "ellipse:2,1"])
def test_full_resolution_series_interpolates_odd_sample_counts(shape):
    exact = ExactForceModel(make_contour(shape), ContactModel("friction"))
    u, w = exact.samples(63)
    s = build_force_model(exact, 63, max_harmonics(63))
    np.testing.assert_allclose(s.evaluate(u), w, atol=1e-11)


@given(st.sampled_from(["square", "lshape", "triangle", "ngon:5"]), st.integers(1, 30))
def test_series_error_at_samples_never_grows_with_harmonics(shape, k):
    # Parseval: adding a harmonic removes its energy from the residual at the samples.
    exact = ExactForceModel(make_contour(shape), ContactModel())
    u, w = exact.samples(64)
    full = build_force_model(exact, 64, 31)
    e1 = np.sum((full.truncated(k).evaluate(u) - w) ** 2)
    e2 = np.sum((full.truncated(k + 1).evaluate(u) - w) ** 2)
    assert e2 <= e1 + 1e-9


@given(st.floats(0, 8, allow_nan=False), st.integers(1, 31))
def test_analytic_derivative_matches_finite_differences(u, k):
    _, s = _square_model(64, k, "friction")
    h = 1e-6
    fd = (s.evaluate([u + h]) - s.evaluate([u - h])) / (2 * h)
    np.testing.assert_allclose(s.derivative([u]), fd, atol=1e-5 * (1 + k))


def test_exact_polygon_derivative_is_constant_force_and_unit_moment_slope():
    # on a polygon edge dr/du = t, dn/du = 0, so d(r x n)/du = t x n = 1 for a CCW contour
    exact = ExactForceModel(make_contour("lshape"), ContactModel())
    d = exact.dwrench(np.linspace(0.05, 7.95, 40))[:, 0, :]
    np.testing.assert_allclose(d[:, :2], 0, atol=1e-15)
    np.testing.assert_allclose(d[:, 2], 1.0)


def test_truncation_equals_building_with_fewer_harmonics():
    _, full = _square_model(64, 31)
    _, k5 = _square_model(64, 5)
    np.testing.assert_allclose(full.truncated(5).A, k5.A)
    np.testing.assert_allclose(full.truncated(5).B, k5.B)
    with pytest.raises(ValueError, match="cannot truncate"):
        k5.truncated(6)


def test_channel_names():
    assert channel_names(1) == ["fx", "fy", "mz"]
    assert channel_names(2)[:4] == ["g0.fx", "g0.fy", "g0.mz", "g1.fx"]


def test_validation():
    exact = ExactForceModel(make_contour("square"), ContactModel())
    with pytest.raises(ValueError, match="need at least 21 samples"):
        build_force_model(exact, 20, 10)
    with pytest.raises(ValueError, match="whole number >= 0"):
        fourier_coefficients(np.zeros((8, 1)), -1)
    with pytest.raises(ValueError, match=r"shape \(N, C\)"):
        fourier_coefficients(np.zeros(8), 1)
    with pytest.raises(ValueError, match="samples must be a whole number >= 3"):
        exact.samples(2)
    with pytest.raises(ValueError, match="share shape"):
        FourierForceModel(8.0, 1, np.zeros((2, 3)), np.zeros((3, 3)), 8)
    with pytest.raises(ValueError, match="expected 3 channels"):
        FourierForceModel(8.0, 1, np.zeros((2, 6)), np.zeros((2, 6)), 8)
    with pytest.raises(ValueError, match="origin must be a finite"):
        ExactForceModel(make_contour("square"), ContactModel(), origin=np.array([np.nan, 0]))


@given(st.sampled_from(["square", "lshape", "triangle", "ngon:5", "ngon:6"]),
       st.sampled_from(["frictionless", "friction", "soft"]),
       st.lists(st.floats(-20, 20, allow_nan=False), min_size=1, max_size=8))
def test_exact_polygon_tables_equal_the_contour_evaluation(shape, kind, us):
    # a polygon's generator wrenches are affine along each edge; the tables built from
    # each edge's start must reproduce the general evaluation, corners included, for a
    # single coordinate (the scalar path) and for several (the vectorised path)
    c = make_contour(shape)
    m = ExactForceModel(c, ContactModel(kind))
    u = np.r_[us, c.corners_u, c.corners_u - 1e-12, c.length]
    g = c.evaluate(u)
    ref = m.contact.wrenches(g.points - m.origin, g.normals, g.tangents)
    dref = m.contact.wrench_derivatives(g.points - m.origin, g.normals, g.tangents,
                                        g.curvature)
    np.testing.assert_allclose(m.wrench(u), ref, atol=1e-12)
    np.testing.assert_allclose(m.dwrench(u), dref, atol=1e-12)
    for i in (0, len(us)):
        np.testing.assert_allclose(m.wrench([u[i]]), ref[i:i + 1], atol=1e-12)
        np.testing.assert_allclose(m.wrench(float(u[i])), ref[i:i + 1], atol=1e-12)
        np.testing.assert_allclose(m.dwrench(np.array([u[i]])), dref[i:i + 1], atol=1e-12)
    with pytest.raises(ValueError, match="finite"):
        m.wrench([np.nan])


@given(st.sampled_from(["square", "lshape", "ellipse:2,1"]),
       st.sampled_from(["frictionless", "friction"]),
       st.floats(-20, 20, allow_nan=False), st.sampled_from([1, 4, 31, "exact"]))
def test_one_point_value_and_derivative_equal_the_vectorised_ones(shape, kind, u, k):
    # what a planner asks after each step (one coordinate, value and slope from one
    # basis, or one table row on a polygon) must be the vectorised evaluation's row
    exact = ExactForceModel(make_contour(shape), ContactModel(kind))
    model = exact if k == "exact" else build_force_model(exact, 64, k)
    w, dw = model.wrench_and_derivative(u)
    np.testing.assert_allclose(w, model.wrench([u])[0], atol=1e-12)
    np.testing.assert_allclose(dw, model.dwrench([u])[0], atol=1e-12)
    assert w.shape == dw.shape == (exact.n_generators, 3)


@given(st.sampled_from(["square", "lshape", "ngon:5", "ellipse:2,1"]),
       st.sampled_from(["frictionless", "friction"]),
       st.floats(-20, 20, allow_nan=False), st.sampled_from([1, 2, 4, 5, 31, "exact"]))
def test_summed_float_evaluation_equals_the_arrays(shape, kind, u, k):
    # the planners' one-point evaluation in plain floats (per-edge tables on a polygon,
    # the cos/sin recurrence up to 4 harmonics, numpy above) must equal the generators'
    # wrenches summed and the derivative summed and projected
    exact = ExactForceModel(make_contour(shape), ContactModel(kind))
    model = exact if k == "exact" else build_force_model(exact, 64, k)
    proj = np.diag([1.0, 1.0, 0.0])  # a projector that drops the moment
    ws, pdw = model.summed(proj)(u)
    w, dw = model.wrench_and_derivative(u)
    np.testing.assert_allclose(ws, w.sum(axis=0), atol=1e-12)
    np.testing.assert_allclose(pdw, dw.sum(axis=0) @ proj, atol=1e-12)
    assert pdw[2] == 0.0 and len(ws) == len(pdw) == 3
    assert model.summed(proj) is model.summed(proj.copy())  # built once per projector


def test_summed_of_the_square_by_hand():
    # frictionless square of side 2 (u = 0 at the +x edge's midpoint, inward normals): at
    # u = 0.5 the contact is at (1, 0.5) pushing (-1, 0), moment x fy - y fx = 0.5, and
    # moving along the edge (+y) raises the moment by 1 per unit of u
    exact = ExactForceModel(make_contour("square"), ContactModel("frictionless"))
    ws, pdw = exact.summed(np.eye(3))(0.5)
    np.testing.assert_allclose(ws, [-1.0, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(pdw, [0.0, 0.0, 1.0], atol=1e-12)


def test_summed_rejects_a_projector_of_the_wrong_shape():
    exact = ExactForceModel(make_contour("square"), ContactModel())
    with pytest.raises(ValueError, match=r"projector must have shape \(3, 3\), got \(2, 2\)"):
        exact.summed(np.eye(2))
    with pytest.raises(ValueError, match=r"projector must have shape \(3, 3\)"):
        build_force_model(exact, 16, 2).summed(np.eye(4))
