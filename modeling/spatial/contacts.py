"""Spatial contact models and their generator wrenches (docs/design.md section 5).

A spatial wrench is ``(fx, fy, fz, tx, ty, tz)``, moments about a task-frame origin. At a
contact point ``r`` (relative to that origin) with inward unit normal ``n`` and tangent
frame ``t1, t2``:

``frictionless``
    one generator, ``(n, r x n)``;
``friction``
    ``k`` edges of the linearised cone (default 8, as GraspIt! and Dex-Net use),
    ``e_j = (n + mu (cos a_j t1 + sin a_j t2)) / sqrt(1 + mu^2)``, ``a_j = 2 pi j / k``,
    each with its moment ``r x e_j``;
``soft``
    the friction edges plus two generators that add the torsional moment ``+- gamma n``
    about the normal to the unit normal force: ``(n, r x n +- gamma n)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["ContactModel3D", "CONTACT_KINDS_3D", "cross_rows"]

CONTACT_KINDS_3D = ("frictionless", "friction", "soft")


@dataclass(frozen=True)
class ContactModel3D:
    """A spatial contact model.

    Attributes
    ----------
    kind : str
    mu : float
        Friction coefficient, >= 0.
    edges : int
        Cone edges k >= 3.
    gamma : float
        Torsional coefficient (m): moment per unit normal force about the normal.
    """

    kind: str = "frictionless"
    mu: float = 0.5
    edges: int = 8
    gamma: float = 0.005

    def __post_init__(self):
        if self.kind not in CONTACT_KINDS_3D:
            raise ValueError(f"unknown contact type '{self.kind}'; expected one of "
                             f"{', '.join(CONTACT_KINDS_3D)}")
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"friction coefficient mu must be finite and >= 0, got {self.mu}")
        if int(self.edges) != self.edges or self.edges < 3:
            raise ValueError(
                f"a friction cone needs a whole number of edges >= 3, got {self.edges}")
        if not (np.isfinite(self.gamma) and self.gamma >= 0):
            raise ValueError(f"torsional coefficient gamma must be >= 0, got {self.gamma}")

    @property
    def n_generators(self) -> int:
        return {"frictionless": 1, "friction": self.edges, "soft": self.edges + 2}[self.kind]

    @property
    def normal_weights(self) -> np.ndarray:
        """Normal-force component of each generator, (G,)."""
        s = 1 / np.sqrt(1 + self.mu**2)
        if self.kind == "frictionless":
            return np.ones(1)
        w = np.full(self.edges, s)
        return w if self.kind == "friction" else np.r_[w, 1.0, 1.0]

    def wrenches(self, r: np.ndarray, n: np.ndarray, t1: np.ndarray, t2: np.ndarray):
        """Generator wrenches.

        Parameters
        ----------
        r : ndarray, shape (m, 3)
            Contact points relative to the moment origin (m).
        n, t1, t2 : ndarray, shape (m, 3)
            Inward unit normal and tangent frame.

        Returns
        -------
        ndarray, shape (m, G, 6)
        """
        # every generator is a fixed combination of four wrenches per contact:
        # (n, r x n), (t1, r x t1), (t2, r x t2) and the pure torsion (0, n); the three
        # moments are one cross product of r with the stacked directions, and the
        # combination one matrix product broadcast over the contacts
        basis = np.empty((len(r), 4, 6))
        basis[:, 0, :3], basis[:, 1, :3], basis[:, 2, :3] = n, t1, t2
        cross_rows(r[:, None, :], basis[:, :3, :3], out=basis[:, :3, 3:])
        basis[:, 3, :3] = 0.0
        basis[:, 3, 3:] = n
        return self.combination @ basis

    @cached_property
    def combination(self) -> np.ndarray:
        """Coefficients (G, 4) of the generators on the basis ``(n, r x n)``,
        ``(t1, r x t1)``, ``(t2, r x t2)``, ``(0, n)`` (see the module doc)."""
        if self.kind == "frictionless":
            return np.array([[1.0, 0.0, 0.0, 0.0]])
        a = 2 * np.pi * np.arange(self.edges) / self.edges
        s = 1 / np.sqrt(1 + self.mu**2)
        c = np.c_[np.full(self.edges, s), s * self.mu * np.cos(a), s * self.mu * np.sin(a),
                  np.zeros(self.edges)]
        if self.kind == "soft":
            c = np.r_[c, [[1.0, 0.0, 0.0, self.gamma], [1.0, 0.0, 0.0, -self.gamma]]]
        return c


def cross_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Cross product over the last axis (length 3) of broadcastable arrays, by components
    (np.cross's axis handling costs more than the arithmetic on the planners' few rows);
    written into ``out`` when given (it may be a view)."""
    if out is None:
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out
