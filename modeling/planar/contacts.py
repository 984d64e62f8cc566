"""Planar contact models and the wrenches their generators transmit (docs/design.md section 5).

A planar wrench is ``(fx, fy, mz)``, force first, the moment about a task-frame origin.
Each contact model turns the local surface frame (inward normal ``n``, tangent ``t``)
at a contact point ``r`` into ``G`` generator wrenches:

``frictionless``
    one generator, the unit inward normal ``n``.
``friction``
    the two edges of the friction cone, ``(n +- mu t) / sqrt(1 + mu^2)`` (unit forces,
    as docs/design.md writes them; each carries a normal force of ``1 / sqrt(1 + mu^2)``).
``soft``
    in the plane a normal's torsion axis lies in the plane, out of reach of ``mz``; what
    a soft finger adds in 2-D is a contact *patch*: the fingertip flattens over a width
    ``2 gamma`` of the surface and the force may act anywhere on it. Shifting the point of
    action by ``s`` along ``t`` adds ``s (t x f) = s f_n`` to the moment, so each cone
    edge gives two generators with moments ``r x e +- gamma e_n``: four generators, the
    planar analogue of the torsional moment ``+- gamma n``.

The derivative of every generator along the surface follows from ``dr/du = t``,
``dt/du = kappa n`` and ``dn/du = -kappa t`` (``kappa`` the curvature).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ContactModel", "CONTACT_KINDS", "cross2"]

CONTACT_KINDS = ("frictionless", "friction", "soft")


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of the cross product of rows of (..., 2) arrays, shape (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class ContactModel:
    """A planar contact model.

    Attributes
    ----------
    kind : str
        ``frictionless``, ``friction`` or ``soft``.
    mu : float
        Coulomb friction coefficient (``friction`` and ``soft``), >= 0.
    gamma : float
        Half-width of the soft contact patch in length units (``soft`` only), >= 0.
    """

    kind: str = "frictionless"
    mu: float = 0.5
    gamma: float = 0.1

    def __post_init__(self):
        if self.kind not in CONTACT_KINDS:
            raise ValueError(
                f"unknown contact type '{self.kind}'; expected one of {', '.join(CONTACT_KINDS)}"
            )
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"friction coefficient mu must be finite and >= 0, got {self.mu}")
        if not (np.isfinite(self.gamma) and self.gamma >= 0):
            raise ValueError(f"soft-contact half-width gamma must be >= 0, got {self.gamma}")

    @property
    def n_generators(self) -> int:
        """Generators per contact: 1, 2 or 4."""
        return {"frictionless": 1, "friction": 2, "soft": 4}[self.kind]

    def _edges(self):
        """Cone-edge coefficients: (c_n, c_t, c_shift) per generator, each (G,)."""
        if self.kind == "frictionless":
            return np.array([1.0]), np.array([0.0]), np.array([0.0])
        s = 1.0 / np.sqrt(1.0 + self.mu**2)
        if self.kind == "friction":
            return np.array([s, s]), np.array([self.mu * s, -self.mu * s]), np.zeros(2)
        cn = np.full(4, s)
        ct = np.array([self.mu, -self.mu, self.mu, -self.mu]) * s
        shift = np.array([self.gamma, self.gamma, -self.gamma, -self.gamma])
        return cn, ct, shift

    @property
    def normal_weights(self) -> np.ndarray:
        """Normal-force component of each generator, shape (G,)."""
        return self._edges()[0].copy()

    def wrenches(self, r: np.ndarray, n: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Generator wrenches at contacts.

        Parameters
        ----------
        r : ndarray, shape (m, 2)
            Contact points relative to the task-frame origin.
        n, t : ndarray, shape (m, 2)
            Inward unit normals and unit tangents.

        Returns
        -------
        ndarray, shape (m, G, 3), float64
            ``(fx, fy, mz)`` of each generator.
        """
        cn, ct, shift = self._edges()
        f = cn[None, :, None] * n[:, None, :] + ct[None, :, None] * t[:, None, :]
        mz = cross2(r[:, None, :], f) + shift[None, :] * cn[None, :]
        return np.concatenate([f, mz[..., None]], axis=2)

    def wrench_derivatives(self, r, n, t, curvature) -> np.ndarray:
        """Derivative of every generator wrench with respect to arc length ``u``.

        Parameters
        ----------
        r, n, t : ndarray, shape (m, 2)
            As in :meth:`wrenches`.
        curvature : ndarray, shape (m,)
            Signed curvature at the contacts.

        Returns
        -------
        ndarray, shape (m, G, 3), float64
        """
        cn, ct, _ = self._edges()
        k = curvature[:, None, None]
        f = cn[None, :, None] * n[:, None, :] + ct[None, :, None] * t[:, None, :]
        df = k * (-cn[None, :, None] * t[:, None, :] + ct[None, :, None] * n[:, None, :])
        dmz = cross2(t[:, None, :], f) + cross2(r[:, None, :], df)
        return np.concatenate([df, dmz[..., None]], axis=2)
