"""Planar force-domain object models: force diagrams and their Fourier series.

A force diagram (docs/design.md section 6) is the wrench ``w(u)`` that each generator of a
contact model transmits at surface coordinate ``u``, per unit normal force: ``G``
generators x 3 channels ``(fx, fy, mz)``. Two models implement the same interface
(``length``, ``n_generators``, ``wrench(u)``, ``dwrench(u)``):

:class:`ExactForceModel`
    the untruncated piecewise diagram straight from the contour, with its derivative
    (on a polygon the force part is constant along an edge and the moment linear).
:class:`FourierForceModel`
    the truncated series ``g(u) = A_0/2 + sum_{m=1..K} A_m cos(m theta) + B_m sin(m theta)``,
    ``theta = 2 pi u / L``, with coefficients from ``N`` uniform samples
    ``u_k = k L / N`` (a sample on a corner belongs to the edge that begins there), and its
    analytic derivative ``dg/du``.

Channels are flattened generator-major for tables: ``g0.fx, g0.fy, g0.mz, g1.fx, ...``
(for a frictionless contact simply ``fx, fy, mz``).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.tolerances import CORNER_SNAP
from graspsense.modeling.planar.contacts import ContactModel
from graspsense.modeling.planar.contours import Contour, PolygonContour

__all__ = [
    "ExactForceModel",
    "FourierForceModel",
    "channel_names",
    "fourier_coefficients",
    "build_force_model",
    "max_harmonics",
]

_AXES = ("fx", "fy", "mz")


def channel_names(n_generators: int) -> list[str]:
    """Names of the flattened channels for ``n_generators`` generators."""
    if n_generators == 1:
        return list(_AXES)
    return [f"g{g}.{a}" for g in range(n_generators) for a in _AXES]


def max_harmonics(samples: int) -> int:
    """Largest resolution ``K`` that ``samples`` points resolve without aliasing: (N-1)//2."""
    return (samples - 1) // 2


@dataclass
class ExactForceModel:
    """The untruncated force diagram of a contour under a contact model.

    Parameters
    ----------
    contour : Contour
    contact : ContactModel
    origin : ndarray, shape (2,), optional
        Task-frame origin for moments; the contour's centroid by default.
    """

    contour: Contour
    contact: ContactModel
    origin: np.ndarray | None = None

    def __post_init__(self):
        o = self.contour.centroid if self.origin is None else self.origin
        o = np.asarray(o, dtype=np.float64).reshape(-1)
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise ValueError(f"task-frame origin must be a finite (2,) point, got {o.shape}")
        self.origin = o
        self._affine = None
        if isinstance(self.contour, PolygonContour):
            # on a polygon every generator wrench is affine in u along an edge (constant
            # force, moment linear in the position): tabulate its value at each edge's
            # start and its constant slope, so that the planners' single-contact updates
            # cost one table lookup instead of the general contour evaluation
            c = self.contour
            starts = np.mod(c.cum[:-1] - c.start_offset, c.length)
            g = c.evaluate(starts)
            w0 = self.contact.wrenches(g.points - o, g.normals, g.tangents)
            w1 = self.contact.wrench_derivatives(g.points - o, g.normals, g.tangents,
                                                 g.curvature)
            self._affine = (w0, w1, c.cum.tolist(), c.start_offset, c.length,
                            CORNER_SNAP * c.length, len(c.vertices))

    def _edge_affine(self, u):
        """Edge index (m,) and arc length along it (m,) for any ``u`` (polygons only); the
        same rule as the contour's (a corner belongs to the edge that begins there)."""
        w0, w1, cum, off, length, snap, nv = self._affine
        one = isinstance(u, float | int) or (isinstance(u, list | tuple | np.ndarray)
                                             and len(u) == 1 and np.ndim(u) == 1)
        if one:
            k, along = self._edge_at(float(u if isinstance(u, float | int) else u[0]))
            return np.array([k]), np.array([along])
        c = self.contour
        idx, s = c._edge_index(c.wrap(u))
        return idx, np.maximum(s - c.cum[idx], 0.0)

    def _edge_at(self, x: float) -> tuple[int, float]:
        """:meth:`_edge_affine` for one coordinate, in plain floats."""
        _, _, cum, off, length, snap, nv = self._affine
        if not np.isfinite(x):
            raise ValueError("surface coordinates must be finite")
        x = x % length
        if x >= length:
            x = 0.0
        s = (x + off) % length
        k = (bisect_right(cum, s + snap) - 1) % nv
        if s > length - snap:
            s = 0.0
        return k, max(s - cum[k], 0.0)

    @property
    def length(self) -> float:
        return self.contour.length

    @property
    def n_generators(self) -> int:
        return self.contact.n_generators

    @property
    def harmonics(self) -> str:
        return "exact"

    def wrench_and_derivative(self, u: float) -> tuple[np.ndarray, np.ndarray]:
        """Generator wrenches and their derivative at one coordinate ``u``.

        What a planner moving one contact asks after every step, in one call.

        Returns
        -------
        w, dw : ndarray, shape (G, 3)
        """
        if self._affine is not None:
            k, along = self._edge_at(float(u))
            w0, w1 = self._affine[:2]
            return w0[k] + along * w1[k], w1[k].copy()
        return self.wrench([u])[0], self.dwrench([u])[0]

    def summed(self, proj: np.ndarray):
        """What a planner moving one contact needs at one coordinate, in plain floats.

        Parameters
        ----------
        proj : ndarray, shape (3, 3)
            A projector ``P`` (the task's, symmetric) applied to the derivative.

        Returns
        -------
        callable(float) -> (list of 3 float, list of 3 float)
            ``u`` to the generators' summed wrench ``sum_g w_g(u)`` and the projected
            summed derivative ``P sum_g dw_g/du`` (a row times ``P``), the same as
            :meth:`wrench_and_derivative` summed and projected. On a polygon both come from
            per-edge tables (no array is made per call); cached per projector.
        """
        return _summed_cache(self, proj, self._make_summed)

    def _make_summed(self, proj):
        if self._affine is None:
            def at(u):
                w, dw = self.wrench_and_derivative(u)
                return w.sum(axis=0).tolist(), (dw.sum(axis=0) @ proj).tolist()
            return at
        w0, w1 = self._affine[:2]
        start, slope = w0.sum(axis=1).tolist(), w1.sum(axis=1).tolist()  # (E, 3) each
        drive = (w1.sum(axis=1) @ proj).tolist()  # (E, 3): constant along an edge
        edge_at = self._edge_at

        def at(u):
            k, along = edge_at(float(u))
            (a0, a1, a2), (b0, b1, b2) = start[k], slope[k]
            return [a0 + along * b0, a1 + along * b1, a2 + along * b2], list(drive[k])
        return at

    def wrench(self, u) -> np.ndarray:
        """Generator wrenches at ``u``; returns (m, G, 3)."""
        if self._affine is not None:
            idx, along = self._edge_affine(u)
            w0, w1 = self._affine[:2]
            return w0[idx] + along[:, None, None] * w1[idx]
        g = self.contour.evaluate(u)
        return self.contact.wrenches(g.points - self.origin, g.normals, g.tangents)

    def dwrench(self, u) -> np.ndarray:
        """Derivative ``dw/du`` of every generator at ``u``; returns (m, G, 3)."""
        if self._affine is not None:
            idx, _ = self._edge_affine(u)
            return self._affine[1][idx].copy()
        g = self.contour.evaluate(u)
        return self.contact.wrench_derivatives(
            g.points - self.origin, g.normals, g.tangents, g.curvature
        )

    def samples(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The sampled diagram: ``u_k = k L / N`` (N,) and flattened channels (N, 3G)."""
        if int(n) != n or n < 3:
            raise ValueError(f"number of samples must be a whole number >= 3, got {n}")
        u = np.arange(int(n)) * (self.length / int(n))
        return u, self.wrench(u).reshape(int(n), -1)


def fourier_coefficients(values: np.ndarray, harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """Real Fourier coefficients of uniformly sampled channels.

    ``A_m = (2/N) sum_k w_k cos(m theta_k)``, ``B_m = (2/N) sum_k w_k sin(m theta_k)``,
    ``theta_k = 2 pi k / N``, for ``m = 0..K`` (``B_0 = 0``).

    Parameters
    ----------
    values : ndarray, shape (N, C)
        Samples of C channels at ``theta_k``.
    harmonics : int
        ``K``, at most ``(N - 1) // 2``.

    Returns
    -------
    A, B : ndarray, shape (K + 1, C), float64
    """
    w = np.asarray(values, dtype=np.float64)
    if w.ndim != 2:
        raise ValueError(f"samples must have shape (N, C), got {w.shape}")
    n = w.shape[0]
    k = int(harmonics)
    if k != harmonics or k < 0:
        raise ValueError(f"harmonics must be a whole number >= 0, got {harmonics}")
    if k > max_harmonics(n):
        raise ValueError(
            f"{k} harmonics need at least {2 * k + 1} samples (got {n}); "
            f"with {n} samples K is at most {max_harmonics(n)}"
        )
    # The FFT computes exactly the sums above: sum_k w_k exp(-i m theta_k).
    spec = np.fft.rfft(w, axis=0)[: k + 1]
    a = (2.0 / n) * spec.real
    b = -(2.0 / n) * spec.imag
    b[0] = 0.0
    return a, b


@dataclass
class FourierForceModel:
    """A truncated Fourier series of a force diagram.

    Attributes
    ----------
    length : float
        Contour length ``L``.
    n_generators : int
        Generators per contact ``G``.
    A, B : ndarray, shape (K + 1, 3G), float64
        Coefficients, rows ``m = 0..K``.
    samples : int
        Number of samples the coefficients came from.
    """

    length: float
    n_generators: int
    A: np.ndarray
    B: np.ndarray
    samples: int
    _m: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.A = np.asarray(self.A, dtype=np.float64)
        self.B = np.asarray(self.B, dtype=np.float64)
        if self.A.shape != self.B.shape or self.A.ndim != 2:
            raise ValueError(
                f"A and B must share shape (K+1, C), got {self.A.shape}, {self.B.shape}"
            )
        if self.A.shape[1] != 3 * self.n_generators:
            raise ValueError(
                f"expected {3 * self.n_generators} channels for {self.n_generators} generators, "
                f"got {self.A.shape[1]}"
            )
        self._m = np.arange(self.A.shape[0], dtype=np.float64)
        # coefficients of the derivative series, and both series side by side for the
        # one-point evaluation (value and derivative from one basis)
        scale = (2.0 * np.pi / self.length) * self._m
        self._dA = scale[:, None] * self.B  # dg/du = sum dA_m cos + dB_m sin
        self._dB = -scale[:, None] * self.A
        self._cos_rows = np.concatenate([self.A, self._dA], axis=1)  # (K+1, 2C)
        self._sin_rows = np.concatenate([self.B, self._dB], axis=1)
        self._offset = np.concatenate([0.5 * self.A[0], np.zeros(self.A.shape[1])])

    @property
    def harmonics(self) -> int:
        """Resolution ``K``."""
        return self.A.shape[0] - 1

    def truncated(self, harmonics: int) -> FourierForceModel:
        """The same series cut to ``harmonics`` (<= K) harmonics."""
        if harmonics > self.harmonics or harmonics < 0:
            raise ValueError(f"cannot truncate a {self.harmonics}-harmonic model to {harmonics}")
        return FourierForceModel(self.length, self.n_generators, self.A[: harmonics + 1],
                                 self.B[: harmonics + 1], self.samples)

    def _basis(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=np.float64))
        theta = (2.0 * np.pi / self.length) * u
        mt = np.outer(theta, self._m)  # (n, K+1)
        return u.shape[0], np.cos(mt), np.sin(mt)

    def evaluate(self, u) -> np.ndarray:
        """Series value of every flattened channel at ``u``: (m, 3G)."""
        _, c, s = self._basis(u)
        return c @ self.A + s @ self.B - 0.5 * self.A[0]

    def derivative(self, u) -> np.ndarray:
        """Analytic ``dg/du`` of every flattened channel at ``u``: (m, 3G)."""
        _, c, s = self._basis(u)
        return c @ self._dA + s @ self._dB

    def wrench_and_derivative(self, u: float) -> tuple[np.ndarray, np.ndarray]:
        """Generator wrenches and their derivative at one coordinate ``u`` from one basis.

        Returns
        -------
        w, dw : ndarray, shape (G, 3)
        """
        mt = (2.0 * np.pi / self.length * float(u)) * self._m
        v = np.cos(mt) @ self._cos_rows + np.sin(mt) @ self._sin_rows - self._offset
        c = self.A.shape[1]
        return v[:c].reshape(self.n_generators, 3), v[c:].reshape(self.n_generators, 3)

    def summed(self, proj: np.ndarray):
        """:meth:`ExactForceModel.summed` for the series: one basis ``cos(m theta)``,
        ``sin(m theta)`` against the summed and projected coefficients (K+1, 6)."""
        return _summed_cache(self, proj, self._make_summed)

    def _make_summed(self, proj):
        g, c = self.n_generators, self.A.shape[1]

        def rows(value, slope):  # (K+1, 3G) value and derivative coefficients -> (K+1, 6)
            k = value.shape[0]
            return np.concatenate([value.reshape(k, g, 3).sum(axis=1),
                                   slope.reshape(k, g, 3).sum(axis=1) @ proj], axis=1)

        cos_rows, sin_rows = rows(self.A, self._dA), rows(self.B, self._dB)
        offset = np.concatenate([self._offset[:c].reshape(g, 3).sum(axis=0), np.zeros(3)])
        m, omega = self._m, 2.0 * np.pi / self.length
        if self.harmonics <= _FLOAT_HARMONICS:
            return _float_series(omega, (cos_rows[0] - offset).tolist(), cos_rows[1:].tolist(),
                                 sin_rows[1:].tolist())

        def at(u):
            mt = (omega * float(u)) * m
            v = (np.cos(mt) @ cos_rows + np.sin(mt) @ sin_rows - offset).tolist()
            return v[:3], v[3:]
        return at

    def wrench(self, u) -> np.ndarray:
        """Generator wrenches at ``u``: (m, G, 3)."""
        v = self.evaluate(u)
        return v.reshape(v.shape[0], self.n_generators, 3)

    def dwrench(self, u) -> np.ndarray:
        """Derivative of the generator wrenches at ``u``: (m, G, 3)."""
        v = self.derivative(u)
        return v.reshape(v.shape[0], self.n_generators, 3)


#: Up to this many harmonics a one-point series is summed in plain floats (numpy's
#: per-call cost exceeds the arithmetic of a few harmonics).
_FLOAT_HARMONICS = 4


def _float_series(omega: float, row0: list, cos_rows: list, sin_rows: list):
    """``u`` to ``row0 + sum_m cos(m theta) c_m + sin(m theta) s_m`` split 3 + 3, in plain
    floats; ``cos(m theta)``, ``sin(m theta)`` by the recurrence
    ``x_{m+1} = 2 cos(theta) x_m - x_{m-1}`` from one ``cos`` and one ``sin``."""
    def at(u):
        th = omega * float(u)
        c1, s1 = math.cos(th), math.sin(th)
        two_c = 2.0 * c1
        cm, sm, cp, sp = c1, s1, 1.0, 0.0
        v = row0
        for cr, sr in zip(cos_rows, sin_rows, strict=True):
            v = [a + cm * b + sm * d for a, b, d in zip(v, cr, sr, strict=True)]
            cm, cp = two_c * cm - cp, cm
            sm, sp = two_c * sm - sp, sm
        return v[:3], v[3:]
    return at


def _summed_cache(model, proj, make):
    """``make(proj)`` for a model, kept per projector (the planners ask at every stage)."""
    proj = np.asarray(proj, dtype=np.float64)
    if proj.shape != (3, 3):
        raise ValueError(f"projector must have shape (3, 3), got {proj.shape}")
    cache = model.__dict__.setdefault("_summed_by_proj", {})
    key = proj.tobytes()
    at = cache.get(key)
    if at is None:
        at = cache[key] = make(proj)
    return at


def build_force_model(exact: ExactForceModel, samples: int = 64,
                      harmonics: int | None = None) -> FourierForceModel:
    """Sample an exact diagram at ``N`` points and encode it with ``K`` harmonics.

    Parameters
    ----------
    exact : ExactForceModel
    samples : int
        ``N`` >= 3.
    harmonics : int, optional
        ``K``; the largest unaliased resolution ``(N - 1) // 2`` by default.
    """
    u, w = exact.samples(samples)
    k = max_harmonics(samples) if harmonics is None else harmonics
    a, b = fourier_coefficients(w, k)
    return FourierForceModel(exact.length, exact.n_generators, a, b, int(samples))
