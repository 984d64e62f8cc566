"""The triangle-patch model with uncertainty (docs/design.md section 8).

Each patch is a triangle (m) with its outward unit normal, area, an uncertainty along its
normal (the height ``h`` of its uncertainty *prism*: the true surface lies within ``+-h``
of the patch plane over the triangle), an orientation uncertainty ``tilt`` (rad; zero for
vision patches, nonzero for touch-born ones, whose uncertainty is a truncated tetrahedron:
planes through the touched point within ``tilt`` of the measured normal, so the reach off
the plane grows to ``h + rho tan(tilt)`` at distance ``rho`` from it), a provenance
(``vision``, ``touch``, or ``hull``: a hole of the vision patches filled from the visual
hull) and a stable integer id that survives every edit.

On disk (``.npz``, the format perception writes as ``model/patches_vision.npz``):

==================  ==========================  ========================================
key                 shape, dtype                meaning
==================  ==========================  ========================================
``triangles``       (n, 3, 3) float64           corners, m, counterclockwise from outside
``normals``         (n, 3) float64, optional    outward unit normals (else from winding)
``uncertainty``     (n,) float64                prism height h, m
``tilt``            (n,) float64, optional      orientation uncertainty, rad (default 0)
``provenance``      (n,) int8, optional         0 vision, 1 touch, 2 hull (default 0)
``ids``             (n,) int64, optional        stable ids (default 0..n-1)
==================  ==========================  ========================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.geometry import point_triangle_distance
from graspsense.modeling.base.tolerances import MIN_TRIANGLE_AREA2

__all__ = ["PatchModel", "PROVENANCE", "point_triangle_distance"]

PROVENANCE = ("vision", "touch", "hull")


class PatchModel:
    """A set of uncertain triangle patches.

    Parameters
    ----------
    triangles : ndarray, shape (n, 3, 3)
    uncertainty : ndarray, shape (n,) or float
        Prism heights (m), >= 0.
    normals : ndarray, shape (n, 3), optional
        Outward unit normals; computed from the winding when omitted.
    tilt : ndarray, shape (n,) or float
    provenance : ndarray, shape (n,), int, or str
    ids : ndarray, shape (n,), optional

    Raises
    ------
    ValueError
        Wrong shapes, non-finite values, degenerate triangles, negative uncertainty,
        duplicate ids, or normals that disagree with the winding.
    """

    def __init__(self, triangles, uncertainty, normals=None, tilt=0.0, provenance=0,
                 ids=None):
        # the model owns its arrays: the touch rules edit them in place
        t = np.array(triangles, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (3, 3):
            raise ValueError(f"triangles must have shape (n, 3, 3), got {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ValueError("triangles must be finite")
        n = len(t)
        cross = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        twice = np.linalg.norm(cross, axis=1)
        if n and np.min(twice) <= MIN_TRIANGLE_AREA2:
            raise ValueError(f"triangle {int(np.argmin(twice))} is degenerate (zero area)")
        wn = cross / np.where(twice > 0, twice, 1.0)[:, None]
        if normals is None:
            nr = wn
        else:
            nr = np.array(normals, dtype=np.float64)
            if nr.shape != (n, 3) or not np.all(np.isfinite(nr)):
                raise ValueError(f"normals must be finite with shape ({n}, 3), got {nr.shape}")
            nr = nr / np.linalg.norm(nr, axis=1, keepdims=True)
            if n and np.min(np.einsum("ij,ij->i", nr, wn)) < 0.0:
                raise ValueError("normals disagree with the triangles' winding "
                                 "(counterclockwise seen from outside)")
        self.triangles = t
        self.normals = nr
        self.uncertainty = self._per_patch(uncertainty, n, "uncertainty")
        if np.any(self.uncertainty < 0):
            raise ValueError("uncertainty (prism height) must be >= 0")
        self.tilt = self._per_patch(tilt, n, "tilt")
        if isinstance(provenance, str):
            if provenance not in PROVENANCE:
                raise ValueError(f"provenance must be one of {', '.join(PROVENANCE)}, got "
                                 f"'{provenance[:40]}'")
            provenance = PROVENANCE.index(provenance)
        prov = np.asarray(provenance)
        if prov.dtype.kind not in "biu" or (prov.size and (prov.min() < 0 or
                                                           prov.max() >= len(PROVENANCE))):
            seen = np.unique(prov)[:5].tolist() if prov.dtype.kind in "biuf" else "?"
            raise ValueError(f"provenance must be whole numbers 0..{len(PROVENANCE) - 1} "
                             f"({', '.join(PROVENANCE)}), got dtype {prov.dtype} values {seen}")
        self.provenance = np.broadcast_to(prov.astype(np.int8), (n,)).copy()
        if ids is None:
            ids = np.arange(n)
        self.ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        if self.ids.shape != (n,):
            raise ValueError(f"ids must have shape ({n},), got {self.ids.shape}")
        if len(np.unique(self.ids)) != n:
            raise ValueError("patch ids must be unique")
        self.next_id = int(self.ids.max()) + 1 if n else 0

    @staticmethod
    def _per_patch(x, n, name):
        a = np.asarray(x, dtype=np.float64)
        a = np.broadcast_to(a, (n,)).copy() if a.ndim == 0 else a.reshape(-1).copy()
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite with shape ({n},), got {a.shape}")
        return a

    # -- basic properties -----------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.triangles)

    @property
    def areas(self) -> np.ndarray:
        t = self.triangles
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    @property
    def centroids(self) -> np.ndarray:
        return self.triangles.mean(axis=1)

    def index_of(self, pid: int) -> int:
        """Row of the patch with id ``pid``."""
        hit = np.flatnonzero(self.ids == pid)
        if len(hit) == 0:
            raise KeyError(f"no patch with id {pid}")
        return int(hit[0])

    def copy(self) -> PatchModel:
        m = PatchModel(self.triangles.copy(), self.uncertainty.copy(), self.normals.copy(),
                       self.tilt.copy(), self.provenance.copy(), self.ids.copy())
        m.next_id = self.next_id
        return m

    # -- queries --------------------------------------------------------------------------
    def reach(self) -> np.ndarray:
        """Largest distance off each patch plane its uncertainty allows (n,)."""
        rho = np.max(np.linalg.norm(self.triangles - self.centroids[:, None], axis=2), axis=1)
        return self.uncertainty + rho * np.tan(np.minimum(self.tilt, np.pi / 2 - 1e-6))

    def prisms_containing(self, point) -> np.ndarray:
        """Rows of the patches whose uncertainty volume contains ``point`` (3,).

        Inside means: the point's projection on the patch plane lies in the triangle and
        its distance from the plane is at most the patch's reach.
        """
        p = np.asarray(point, dtype=np.float64).reshape(3)
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        nrm = self.normals
        d = np.einsum("ij,ij->i", p - a, nrm)
        q = p - d[:, None] * nrm
        inside = np.abs(d) <= self.reach() + 1e-12
        for x, y in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("ij,ij->i", np.cross(y - x, q - x), nrm) >= -1e-12
        return np.flatnonzero(inside)

    def covers(self, points, chunk: int = 256) -> np.ndarray:
        """Whether each point (m, 3) lies inside some patch's uncertainty volume (the
        test of :meth:`prisms_containing`, for many points at once): (m,) bool."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(pts), dtype=bool)
        if not len(self):
            return out
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        nrm, reach = self.normals, self.reach() + 1e-12
        for k in range(0, len(pts), chunk):
            q = pts[k:k + chunk, None, :]
            d = np.einsum("pij,ij->pi", q - a, nrm)
            proj = q - d[..., None] * nrm
            inside = np.abs(d) <= reach
            for x, y in ((a, b), (b, c), (c, a)):
                inside &= np.einsum("pij,ij->pi", np.cross(y - x, proj - x), nrm) >= -1e-12
            out[k:k + chunk] = inside.any(axis=1)
        return out

    def nearest(self, point) -> tuple[int, float]:
        """Row of the nearest patch to ``point`` (3,) and its distance (m)."""
        d = point_triangle_distance(np.asarray(point, dtype=np.float64).reshape(3),
                                    self.triangles)
        i = int(np.argmin(d))
        return i, float(d[i])

    def neighbours(self, row: int, tol: float = 1e-9) -> np.ndarray:
        """Rows of the patches that share a corner with patch ``row`` (within ``tol`` m)."""
        corners = self.triangles[row]
        d = np.linalg.norm(self.triangles[:, :, None, :] - corners[None, None, :, :], axis=3)
        share = np.any(d <= tol, axis=(1, 2))
        share[row] = False
        return np.flatnonzero(share)

    # -- edits (used by touch integration) ------------------------------------------------
    def replace(self, row: int, triangle: np.ndarray, uncertainty: float,
                tilt: float | None = None):
        """Move patch ``row`` to a new triangle (3, 3), keeping its id."""
        t = np.asarray(triangle, dtype=np.float64)
        c = np.cross(t[1] - t[0], t[2] - t[0])
        self.triangles[row] = t
        self.normals[row] = c / np.linalg.norm(c)
        self.uncertainty[row] = uncertainty
        if tilt is not None:
            self.tilt[row] = tilt

    def remove(self, row: int) -> int:
        """Remove patch ``row``; returns its id."""
        pid = int(self.ids[row])
        keep = np.arange(len(self)) != row
        for name in ("triangles", "normals", "uncertainty", "tilt", "provenance", "ids"):
            setattr(self, name, getattr(self, name)[keep])
        return pid

    def remove_rows(self, rows) -> list:
        """Remove the patches at ``rows`` (k,) at once; returns their ids, sorted."""
        rows = np.asarray(rows, dtype=int).reshape(-1)
        pids = sorted(int(i) for i in self.ids[rows])
        keep = np.ones(len(self), dtype=bool)
        keep[rows] = False
        for name in ("triangles", "normals", "uncertainty", "tilt", "provenance", "ids"):
            setattr(self, name, getattr(self, name)[keep])
        return pids

    def add(self, triangles: np.ndarray, uncertainty, tilt=0.0, provenance=0) -> np.ndarray:
        """Append triangles (k, 3, 3); returns their new ids (k,)."""
        new = PatchModel(triangles, uncertainty, None, tilt, provenance,
                         np.arange(self.next_id, self.next_id + len(triangles)))
        for name in ("triangles", "normals", "uncertainty", "tilt", "provenance", "ids"):
            setattr(self, name, np.concatenate([getattr(self, name), getattr(new, name)]))
        self.next_id += len(triangles)
        return new.ids

    # -- files ----------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write the ``.npz`` format above, atomically."""
        from graspsense.modeling.base.files import save_npz

        return save_npz(path, triangles=self.triangles, normals=self.normals,
                        uncertainty=self.uncertainty, tilt=self.tilt,
                        provenance=self.provenance, ids=self.ids)

    @classmethod
    def load(cls, path) -> PatchModel:
        """Read the ``.npz`` format; errors name the file and the field.

        Each member's header is checked before it is decompressed
        (:func:`graspsense.modeling.base.checks.load_npz`); lengths and angles must be
        float32 or float64, provenance and ids integers.
        """
        from graspsense.modeling.base.checks import load_npz

        path = Path(path)
        data = load_npz(path, "patch file")
        if "triangles" not in data or "uncertainty" not in data:
            raise ValueError(f"patch file {path} needs 'triangles' and 'uncertainty'")
        for k, kinds in (("triangles", "f"), ("uncertainty", "f"), ("normals", "f"),
                         ("tilt", "f"), ("provenance", "iu"), ("ids", "iu")):
            if k in data and (data[k].dtype.kind not in kinds or data[k].dtype == np.float16):
                want = "float32 or float64" if kinds == "f" else "integers"
                raise ValueError(f"patch file {path}: field '{k}': expected {want}, got "
                                 f"dtype {data[k].dtype}")
        n = len(data["triangles"]) if data["triangles"].ndim else -1
        for k, shape in (("triangles", (n, 3, 3)), ("normals", (n, 3)), ("uncertainty", (n,)),
                         ("tilt", (n,)), ("provenance", (n,)), ("ids", (n,))):
            if k in data and data[k].shape != shape:
                raise ValueError(f"patch file {path}: field '{k}': expected shape "
                                 f"{shape}, got {data[k].shape}")
        kw = {k: data[k] for k in ("normals", "tilt", "provenance", "ids") if k in data}
        try:
            return cls(data["triangles"], data["uncertainty"], **kw)
        except ValueError as exc:
            raise ValueError(f"patch file {path}: {exc}") from exc

    def export_obj(self, path) -> Path:
        """Write the patches as a Wavefront OBJ mesh, atomically."""
        from graspsense.modeling.base.files import write_obj

        write_obj(path, self.triangles)
        return Path(path)
