"""The 3-D force-domain model: a (u, v) grid diagram, its 2-D Fourier series, incremental
updates, and the weighted least-squares alternative (docs/design.md section 6).

**Diagram.** The surface coordinate grid has ``U x V`` cells (cell ``(i, k)`` centred at
``u_i = (i + 1/2) P_u / U``, ``v_k = (k + 1/2) P_v / V``). Every patch is sampled at the
centroids of a barycentric subdivision fine enough for the grid; each sample carries its
share of the patch area, its surface coordinate and the contact model's generator
wrenches there (``C = 6 G`` channels). A cell's value is the area-weighted mean over the
(cell, patch) contributions of its *outermost* layer: contributions whose mean distance
from the centre falls more than ``depth`` (a fraction of the cell's largest) below the
largest are left out and the cell is flagged (a ray that meets the surface twice).
Cells that nothing covers hold zero and are reported as empty.

**Series.** ``F[m, n] = (1 / UV) sum_{i,k} f_ik exp(-i (m u'_i + n v'_k))`` for
``|m| <= M``, ``|n| <= N`` (``u' = 2 pi u / P_u``, ``v' = 2 pi v / P_v``), evaluated as
``g(u, v) = Re sum F[m, n] exp(i (m u' + n v'))`` with analytic gradient in ``u`` and ``v``.

**Incremental update.** When patches change, only their cells are recomputed, and each
retained coefficient changes by ``(1 / UV) sum_{changed cells} (f_new - f_old)
exp(-i (m u' + n v'))``: cost ``cells x (2M+1)(2N+1) x C``, independent of the model's
size. It equals a batch recompute to rounding error (tested).

**Weighted least squares.** :func:`wls_fit` fits the same truncated (real) series
directly to the patch samples, weights = sample areas, minimum-norm where the data leave
harmonics undetermined: it copes with partial, uneven coverage where the zero-filled grid
does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.surface_coords import tangent_frame

__all__ = ["PatchSamples", "sample_patches", "ForceModel3D", "Series2D", "wls_fit",
           "series_from_grid"]


@dataclass
class PatchSamples:
    """Surface samples of a set of patches.

    Attributes
    ----------
    patch : ndarray, shape (s,), int
        Index of the patch (row in the input) each sample came from.
    points : ndarray, shape (s, 3)
    area : ndarray, shape (s,)
        Area each sample stands for (m^2).
    u, v : ndarray, shape (s,)
    cell : ndarray, shape (s,), int
        Flat grid cell ``i * V + k``.
    radius : ndarray, shape (s,)
        Distance from the parameterisation's centre (outermost-hit rule).
    w : ndarray, shape (s, C)
        Generator wrenches, flattened generator-major.
    """

    patch: np.ndarray
    points: np.ndarray
    area: np.ndarray
    u: np.ndarray
    v: np.ndarray
    cell: np.ndarray
    radius: np.ndarray
    w: np.ndarray


def _bary_points(level: int) -> np.ndarray:
    """Centroids (s, 2) of the level^2 sub-triangles, as (s, t) of a + s(b-a) + t(c-a)."""
    pts = []
    for i in range(level):
        for j in range(level - i):
            pts.append(((i + 1 / 3) / level, (j + 1 / 3) / level))
            if i + j <= level - 2:
                pts.append(((i + 2 / 3) / level, (j + 2 / 3) / level))
    return np.array(pts)


def sample_patches(tris, normals, param, grid, contact: ContactModel3D, origin,
                   max_level: int = 64) -> PatchSamples:
    """Sample patches for the grid.

    Parameters
    ----------
    tris : ndarray, shape (n, 3, 3)
    normals : ndarray, shape (n, 3)
        Outward unit normals (the contact pushes along ``-normal``).
    param : SphericalParam or PrismParam
    grid : (int, int)
        ``U, V``.
    contact : ContactModel3D
    origin : ndarray, shape (3,)
        Moment origin (m).
    """
    tris = np.asarray(tris, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    nu, nv = grid
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    edge = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                            np.linalg.norm(a - c, axis=1)]), axis=0)
    cen = tris.mean(axis=1)
    r = np.maximum(param.radius(cen), 1e-9)
    if param.name == "spherical":
        # azimuthal cells narrow toward the poles: r sin(v) 2 pi / U
        _, vc = param.uv(cen)
        sin_v = np.maximum(np.sin(vc), np.sin(np.pi / (2 * nv)))
        cell_len = r * np.minimum(sin_v * 2 * np.pi / nu, np.pi / nv)
    else:
        cell_len = np.minimum(r * 2 * np.pi / nu,
                              (param.z1 - param.z0) / max(nv * (1 - 2 * param.cap), 1))
    level = np.clip(np.ceil(2.0 * edge / np.maximum(cell_len, 1e-12)), 1, max_level).astype(int)
    parts = []
    for lv in np.unique(level):
        idx = np.flatnonzero(level == lv)
        st = _bary_points(int(lv))  # (q, 2)
        p = (a[idx, None, :] + st[None, :, 0:1] * (b - a)[idx, None, :]
             + st[None, :, 1:2] * (c - a)[idx, None, :])  # (k, q, 3)
        q = len(st)
        parts.append((np.repeat(idx, q), p.reshape(-1, 3), np.repeat(area[idx] / q, q)))
    patch = np.concatenate([x[0] for x in parts]) if parts else np.zeros(0, int)
    pts = np.concatenate([x[1] for x in parts]) if parts else np.zeros((0, 3))
    sa = np.concatenate([x[2] for x in parts]) if parts else np.zeros(0)
    order = np.argsort(patch, kind="stable")
    patch, pts, sa = patch[order], pts[order], sa[order]
    u, v = param.uv(pts)
    i = np.minimum((u / param.period_u * nu).astype(int), nu - 1)
    k = np.clip((v / param.period_v * nv).astype(int), 0, nv - 1)
    n_in = -normals[patch]
    t1, t2 = tangent_frame(pts, n_in, param.center)
    w = contact.wrenches(pts - origin, n_in, t1, t2).reshape(len(pts), -1)
    return PatchSamples(patch, pts, sa, u, v, i * nv + k, param.radius(pts), w)


def _pair_table(s: PatchSamples):
    """Aggregate samples per (cell, patch): cell, patch, area, mean radius, area-weighted w."""
    if len(s.cell) == 0:
        return (np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0),
                np.zeros((0, s.w.shape[1])))
    key = s.cell.astype(np.int64) * (int(s.patch.max()) + 1) + s.patch
    uk, inv = np.unique(key, return_inverse=True)
    area = np.bincount(inv, weights=s.area)
    rad = np.bincount(inv, weights=s.area * s.radius) / area
    aw = np.zeros((len(uk), s.w.shape[1]))
    np.add.at(aw, inv, s.area[:, None] * s.w)
    npatch = int(s.patch.max()) + 1
    return uk // npatch, uk % npatch, area, rad, aw


def _cell_values(cells, area, rad, aw, n_cells, depth):
    """Outermost-layer area-weighted means per cell: values (n_cells, C), weight, flag."""
    rmax = np.zeros(n_cells)
    np.maximum.at(rmax, cells, rad)
    keep = rad >= rmax[cells] * (1.0 - depth)
    wsum = np.bincount(cells[keep], weights=area[keep], minlength=n_cells)
    vals = np.zeros((n_cells, aw.shape[1]))
    np.add.at(vals, cells[keep], aw[keep])
    covered = wsum > 0
    vals[covered] /= wsum[covered, None]
    flagged = np.bincount(cells[~keep], minlength=n_cells) > 0
    return vals, wsum, flagged


@dataclass
class Series2D:
    """A truncated 2-D Fourier series of C channels over (u, v).

    Attributes
    ----------
    F : ndarray, shape (2M+1, 2N+1, C), complex
        ``F[m + M, n + N]``.
    period_u, period_v : float
    """

    F: np.ndarray
    period_u: float
    period_v: float

    @property
    def harmonics(self) -> tuple[int, int]:
        return (self.F.shape[0] - 1) // 2, (self.F.shape[1] - 1) // 2

    def _phases(self, u, v):
        mm, nn = self.harmonics
        u = np.atleast_1d(np.asarray(u, dtype=np.float64))
        v = np.atleast_1d(np.asarray(v, dtype=np.float64))
        m = np.arange(-mm, mm + 1)
        n = np.arange(-nn, nn + 1)
        eu = np.exp(1j * np.outer(2 * np.pi * u / self.period_u, m))  # (p, 2M+1)
        ev = np.exp(1j * np.outer(2 * np.pi * v / self.period_v, n))  # (p, 2N+1)
        return eu, ev, m, n

    def evaluate(self, u, v) -> np.ndarray:
        """Series values (p, C) at points ``u, v`` (p,)."""
        eu, ev, _, _ = self._phases(u, v)
        return np.einsum("pm,pn,mnc->pc", eu, ev, self.F).real

    def gradient(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """``dg/du`` and ``dg/dv``, each (p, C)."""
        eu, ev, m, n = self._phases(u, v)
        du = np.einsum("pm,pn,mnc->pc", eu * (1j * m * 2 * np.pi / self.period_u), ev, self.F)
        dv = np.einsum("pm,pn,mnc->pc", eu, ev * (1j * n * 2 * np.pi / self.period_v), self.F)
        return du.real, dv.real

    def at(self, u: float, v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, ``d/du`` and ``d/dv`` (C,) each at one point, from one set of phases:
        the planners' one-contact step (the series is contracted over ``v`` first). For
        many single points of one series, :meth:`reader` sets the tables up once."""
        return self.reader()(u, v)

    def reader(self):
        """A function ``(u, v) -> (value, d/du, d/dv)`` (C,) each, as :meth:`at`, with the
        harmonic tables and the coefficients laid out for it once. It reads the series
        as it is now (a copy): a later change of ``F`` is not seen."""
        mm, nn = self.harmonics
        m, n = np.arange(-mm, mm + 1), np.arange(-nn, nn + 1)
        ku, kv = 2j * np.pi / self.period_u, 2j * np.pi / self.period_v
        dm, dn = ku * m, kv * n
        Ft = np.ascontiguousarray(self.F.transpose(0, 2, 1))  # (2M+1, C, 2N+1)

        def read(u: float, v: float):
            eu = np.exp((ku * u) * m)  # (2M+1,)
            ev = np.exp((kv * v) * n)  # (2N+1,)
            T = Ft @ ev  # (2M+1, C)
            return (eu @ T).real, ((eu * dm) @ T).real, (eu @ (Ft @ (ev * dn))).real

        return read

    def summed(self, blocks: int) -> Series2D:
        """The series of the sum of ``blocks`` consecutive channel blocks: channel ``c``
        of the result is the sum of channels ``b C / blocks + c`` (the generators of a
        contact summed, when the channels are its ``G x 6`` wrenches; the transform is
        linear, so this is the series of the summed diagram)."""
        c = self.F.shape[2]
        if blocks < 1 or c % blocks:
            raise ValueError(f"{c} channels do not split into {blocks} blocks")
        F = self.F.reshape(self.F.shape[0], self.F.shape[1], blocks, c // blocks).sum(axis=2)
        return Series2D(F, self.period_u, self.period_v)


def series_from_grid(values: np.ndarray, harmonics, period_u, period_v) -> Series2D:
    """Batch transform of a grid diagram (U, V, C) into a truncated series."""
    nu, nv, _ = values.shape
    mm, nn = harmonics
    if 2 * mm + 1 > nu or 2 * nn + 1 > nv:
        raise ValueError(f"{mm}x{nn} harmonics need a grid of at least {2 * mm + 1}x"
                         f"{2 * nn + 1} cells, got {nu}x{nv}")
    spec = np.fft.fft2(values, axes=(0, 1)) / (nu * nv)
    m = np.arange(-mm, mm + 1)
    n = np.arange(-nn, nn + 1)
    sub = spec[np.ix_(m % nu, n % nv)]
    # cell centres sit half a cell in: fold that phase into the coefficients
    shift = np.exp(-1j * (np.pi * m[:, None] / nu + np.pi * n[None, :] / nv))
    return Series2D(sub * shift[..., None], period_u, period_v)


class ForceModel3D:
    """The grid diagram of a patch set under a contact model, kept current incrementally.

    Parameters
    ----------
    param : SphericalParam or PrismParam
    grid : (int, int)
        ``U x V`` cells.
    harmonics : (int, int)
        ``M x N`` retained harmonics.
    contact : ContactModel3D, optional
    origin : array_like, shape (3,), optional
        Moment origin (default: the parameterisation's centre).
    depth : float
        Outermost-layer tolerance as a fraction of a cell's largest radius.
    """

    def __init__(self, param, grid=(64, 32), harmonics=(8, 8), contact=None, origin=None,
                 depth: float = 0.1):
        self.param = param
        self.grid = (int(grid[0]), int(grid[1]))
        self.harmonics = (int(harmonics[0]), int(harmonics[1]))
        if min(self.grid) < 1 or min(self.harmonics) < 0:
            raise ValueError(f"grid and harmonics must be positive, got {grid}, {harmonics}")
        mm, nn = self.harmonics
        if 2 * mm + 1 > self.grid[0] or 2 * nn + 1 > self.grid[1]:
            raise ValueError(f"{mm}x{nn} harmonics need a grid of at least {2 * mm + 1}x"
                             f"{2 * nn + 1} cells, got {self.grid[0]}x{self.grid[1]}")
        self.contact = contact or ContactModel3D()
        self.origin = np.asarray(param.center if origin is None else origin, dtype=np.float64)
        self.depth = float(depth)
        self.n_channels = 6 * self.contact.n_generators
        nu, nv = self.grid
        iu, kv = np.divmod(np.arange(nu * nv), nv)
        self._uc = 2 * np.pi * (iu + 0.5) / nu  # phase u' of every cell
        self._vc = 2 * np.pi * (kv + 0.5) / nv
        self._m = np.arange(-mm, mm + 1)
        self._n = np.arange(-nn, nn + 1)
        self.values = np.zeros((nu * nv, self.n_channels))
        self.weight = np.zeros(nu * nv)
        self.flagged = np.zeros(nu * nv, dtype=bool)
        self.F = np.zeros((2 * mm + 1, 2 * nn + 1, self.n_channels), dtype=complex)
        self._cells: dict[int, dict] = {}  # cell -> {patch id: (area, radius, aw)}
        self._patch_cells: dict[int, np.ndarray] = {}  # patch id -> its cells

    # -- building -------------------------------------------------------------------------
    def _samples(self, tris, normals):
        return sample_patches(tris, normals, self.param, self.grid, self.contact, self.origin)

    def build(self, ids, tris, normals) -> None:
        """Batch build from patches (ids (n,), tris (n, 3, 3), outward normals (n, 3))."""
        ids = np.asarray(ids, dtype=np.int64)
        s = self._samples(tris, normals)
        cells, rows, area, rad, aw = _pair_table(s)
        n_cells = self.grid[0] * self.grid[1]
        self.values, self.weight, self.flagged = _cell_values(cells, area, rad, aw, n_cells,
                                                              self.depth)
        self._cells = {}
        self._patch_cells = {}
        pid = ids[rows]
        order = np.argsort(pid, kind="stable")
        for c, p, a_, r_, w_ in zip(cells.tolist(), pid.tolist(), area.tolist(), rad.tolist(),
                                    aw, strict=True):
            self._cells.setdefault(c, {})[p] = (a_, r_, w_)
        bounds = np.flatnonzero(np.diff(pid[order])) + 1
        for grp in np.split(order, bounds):
            if len(grp):
                self._patch_cells[int(pid[grp[0]])] = np.unique(cells[grp])
        self.F = self.batch_series().F

    def batch_series(self) -> Series2D:
        """The series recomputed from the current grid values (the batch transform)."""
        nu, nv = self.grid
        return series_from_grid(self.values.reshape(nu, nv, -1), self.harmonics,
                                self.param.period_u, self.param.period_v)

    @property
    def series(self) -> Series2D:
        return Series2D(self.F, self.param.period_u, self.param.period_v)

    # -- incremental ----------------------------------------------------------------------
    def _recompute_cell(self, c: int):
        members = self._cells.get(c)
        if not members:
            return np.zeros(self.n_channels), 0.0, False
        vals = list(members.values())
        rad = np.array([x[1] for x in vals])
        keep = rad >= rad.max() * (1.0 - self.depth)
        area = np.array([x[0] for x in vals])
        aw = np.array([x[2] for x in vals])
        wsum = float(area[keep].sum())
        return aw[keep].sum(0) / wsum, wsum, bool(np.any(~keep))

    def update(self, removed=(), added_ids=(), added_tris=None, added_normals=None) -> dict:
        """Apply a patch change and update the coefficients from the changed cells only.

        Parameters
        ----------
        removed : iterable of int
            Ids of patches that left (a repositioned patch is removed and added again).
        added_ids : iterable of int
        added_tris : ndarray, shape (k, 3, 3)
        added_normals : ndarray, shape (k, 3)

        Returns
        -------
        dict
            ``cells``: the changed cells, ``delta``: their value changes (c, C).
        """
        touched: set[int] = set()
        for pid in removed:
            for c in self._patch_cells.pop(int(pid), np.zeros(0, int)).tolist():
                self._cells[c].pop(int(pid), None)
                touched.add(c)
        added_ids = np.asarray(list(added_ids), dtype=np.int64)
        if len(added_ids):
            s = self._samples(added_tris, added_normals)
            cells, rows, area, rad, aw = _pair_table(s)
            pid = added_ids[rows]
            for c, p, a_, r_, w_ in zip(cells.tolist(), pid.tolist(), area.tolist(),
                                        rad.tolist(), aw, strict=True):
                self._cells.setdefault(c, {})[p] = (a_, r_, w_)
                touched.add(c)
            for p in np.unique(pid).tolist():
                self._patch_cells[p] = np.unique(cells[pid == p])
        cells = np.array(sorted(touched), dtype=np.int64)
        if len(cells) == 0:
            return {"cells": cells, "delta": np.zeros((0, self.n_channels))}
        new = [self._recompute_cell(int(c)) for c in cells]
        newv = np.array([x[0] for x in new])
        delta = newv - self.values[cells]
        self.values[cells] = newv
        self.weight[cells] = [x[1] for x in new]
        self.flagged[cells] = [x[2] for x in new]
        nu, nv = self.grid
        eu = np.exp(-1j * np.outer(self._uc[cells], self._m))  # (c, 2M+1)
        ev = np.exp(-1j * np.outer(self._vc[cells], self._n))  # (c, 2N+1)
        self.F += np.einsum("cm,cn,cC->mnC", eu, ev, delta) / (nu * nv)
        return {"cells": cells, "delta": delta}

    def cell_uv(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface coordinates of every cell centre, each (U V,)."""
        return (self._uc * self.param.period_u / (2 * np.pi),
                self._vc * self.param.period_v / (2 * np.pi))


def wls_fit(samples: PatchSamples, harmonics, period_u, period_v,
            rcond: float = 1e-10) -> Series2D:
    """Weighted least-squares fit of a truncated real series to patch samples.

    Minimises ``sum_j a_j |w_j - g(u_j, v_j)|^2`` (``a_j`` the sample areas) over the
    series with ``|m| <= M``, ``|n| <= N``; where the data leave a harmonic undetermined
    the minimum-norm solution sets it to zero.
    """
    mm, nn = harmonics
    # real basis over a half plane of (m, n): cos and sin of m u' + n v'
    half = [(m, n) for m in range(0, mm + 1) for n in range(-nn, nn + 1)
            if m > 0 or n >= 0]
    up = 2 * np.pi * samples.u / period_u
    vp = 2 * np.pi * samples.v / period_v
    cols, labels = [], []
    for m, n in half:
        ph = m * up + n * vp
        cols.append(np.cos(ph))
        labels.append((m, n, "c"))
        if (m, n) != (0, 0):
            cols.append(np.sin(ph))
            labels.append((m, n, "s"))
    phi = np.stack(cols, 1)
    sw = np.sqrt(samples.area)[:, None]
    coef, *_ = np.linalg.lstsq(sw * phi, sw * samples.w, rcond=rcond)
    f = np.zeros((2 * mm + 1, 2 * nn + 1, samples.w.shape[1]), dtype=complex)
    for (m, n, kind), row in zip(labels, coef, strict=True):
        if (m, n) == (0, 0):
            f[mm, nn] += row
        elif kind == "c":
            f[mm + m, nn + n] += row / 2
            f[mm - m, nn - n] += row / 2
        else:  # sin(x) = (e^{ix} - e^{-ix}) / 2i
            f[mm + m, nn + n] += row / (2j)
            f[mm - m, nn - n] -= row / (2j)
    return Series2D(f, period_u, period_v)

