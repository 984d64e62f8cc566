"""Surface coordinates ``(u, v)`` of a closed 3-D surface (docs/design.md section 6).

Two parameterisations map surface points to a periodic grid:

:class:`SphericalParam` (default, for star-shaped surfaces)
    ``u`` = azimuth ``atan2(y, x)`` in ``[0, 2 pi)`` and ``v`` = polar angle from +z in
    ``[0, pi]``, both seen from the centre. Periods ``2 pi`` and ``pi``.
:class:`PrismParam` (for prisms along z)
    ``u`` = azimuth around the axis through the centre; ``v`` in ``[0, 1]`` runs over the
    bottom cap (``v = cap * rho / R`` from the axis to the rim, ``R`` the largest radius),
    up the sides (``v = cap + (1 - 2 cap) (z - z0) / (z1 - z0)``) and over the top cap
    back to the axis (``v = 1 - cap * rho / R``). Periods ``2 pi`` and 1.

Both give the phases ``u' = 2 pi u / P_u``, ``v' = 2 pi v / P_v`` that the 2-D Fourier
series uses, and a tangent frame per point: ``t1`` the azimuthal direction projected on
the tangent plane (x where that degenerates), ``t2 = n x t1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.spatial.contacts import cross_rows

__all__ = ["SphericalParam", "PrismParam", "make_param", "tangent_frame"]


def _check_points(p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {p.shape}")
    return p


@dataclass(frozen=True)
class SphericalParam:
    """Azimuth and polar angle about ``center`` (3,), metres."""

    center: np.ndarray
    name: str = "spherical"
    period_u: float = 2 * np.pi
    period_v: float = np.pi

    def uv(self, points) -> tuple[np.ndarray, np.ndarray]:
        """``(u, v)`` of points (n, 3); each (n,)."""
        d = _check_points(points) - self.center
        u = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
        r = np.linalg.norm(d, axis=1)
        v = np.arccos(np.clip(d[:, 2] / np.where(r > 0, r, 1.0), -1.0, 1.0))
        return u, v

    def radius(self, points) -> np.ndarray:
        """Distance of each point from the centre (n,): which hit is outermost."""
        return np.linalg.norm(_check_points(points) - self.center, axis=1)


@dataclass(frozen=True)
class PrismParam:
    """Azimuth and a height-like coordinate over caps and sides of a z-prism.

    Attributes
    ----------
    center : ndarray, shape (3,)
        A point on the prism axis (its z is ignored).
    z0, z1 : float
        Bottom and top heights (m).
    rim : float
        Largest distance of the outline from the axis (m), ``R`` above.
    cap : float
        Share of ``v`` given to each cap (0 < cap < 0.5).
    """

    center: np.ndarray
    z0: float
    z1: float
    rim: float
    cap: float = 0.2
    name: str = "prism"
    period_u: float = 2 * np.pi
    period_v: float = 1.0

    def __post_init__(self):
        if not (self.z1 > self.z0 and self.rim > 0 and 0 < self.cap < 0.5):
            raise ValueError("prism parameterisation needs z1 > z0, rim > 0, 0 < cap < 0.5")

    def uv(self, points) -> tuple[np.ndarray, np.ndarray]:
        p = _check_points(points)
        d = p[:, :2] - self.center[:2]
        u = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
        rho = np.minimum(np.linalg.norm(d, axis=1) / self.rim, 1.0)
        h = self.z1 - self.z0
        tol = 1e-6 * h
        side = self.cap + (1 - 2 * self.cap) * np.clip((p[:, 2] - self.z0) / h, 0, 1)
        v = np.where(p[:, 2] <= self.z0 + tol, self.cap * rho,
                     np.where(p[:, 2] >= self.z1 - tol, 1 - self.cap * rho, side))
        return u, v

    def radius(self, points) -> np.ndarray:
        d = _check_points(points)[:, :2] - self.center[:2]
        return np.linalg.norm(d, axis=1)


def make_param(kind: str, tris: np.ndarray, center=None):
    """Build a parameterisation for a triangle mesh (n, 3, 3).

    Parameters
    ----------
    kind : {"spherical", "prism"}
    center : array_like, shape (3,), optional
        Default: the area-weighted centroid of the surface.
    """
    from graspsense.modeling.base.geometry import triangle_areas

    t = np.asarray(tris, dtype=np.float64)
    a = triangle_areas(t)
    c = (t.mean(axis=1) * a[:, None]).sum(0) / a.sum() if center is None else np.asarray(
        center, dtype=np.float64)
    if kind == "spherical":
        return SphericalParam(c)
    if kind == "prism":
        v = t.reshape(-1, 3)
        rim = float(np.max(np.linalg.norm(v[:, :2] - c[:2], axis=1)))
        return PrismParam(c, float(v[:, 2].min()), float(v[:, 2].max()), rim)
    raise ValueError(f"unknown parameterisation '{kind}'; expected spherical or prism")


def tangent_frame(points: np.ndarray, normals: np.ndarray, center: np.ndarray):
    """Tangent directions ``t1, t2`` (n, 3) at points with unit normals (n, 3).

    ``t1`` is the azimuthal direction about the z-axis through ``center``, projected on
    the tangent plane (the x axis where that vanishes, as at the poles); ``t2 = n x t1``.
    """
    d = points - center
    az = np.zeros_like(d)
    az[:, 0], az[:, 1] = -d[:, 1], d[:, 0]
    t1 = az - (az * normals).sum(axis=1)[:, None] * normals
    norm = np.sqrt((t1 * t1).sum(axis=1))
    bad = norm < 1e-9 * max(1.0, float(np.max(np.abs(d)))) if len(d) else norm < 0
    if np.any(bad):
        ex = np.array([1.0, 0.0, 0.0])
        alt = ex - np.outer(normals[bad] @ ex, np.ones(3)) * normals[bad]
        small = np.linalg.norm(alt, axis=1) < 1e-6
        alt[small] = np.array([0.0, 1.0, 0.0]) - np.outer(
            normals[bad][small] @ np.array([0.0, 1.0, 0.0]), np.ones(3)) * normals[bad][small]
        t1[bad] = alt
        norm = np.linalg.norm(t1, axis=1)
    t1 = t1 / norm[:, None]
    return t1, cross_rows(normals, t1)
