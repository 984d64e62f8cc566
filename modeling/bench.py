"""``graspsense bench model``: incremental force-model updates against batch recomputes,
WLS against the zero-filled DFT on partial coverage, and touch refinement.

Measured in one process on the same inputs; figures are medians; nothing here asserts a
timing.

- *Update cost*: a sphere cut into exactly ``n`` patches (``n`` = 100, 1,000, 10,000,
  100,000). Two changes: (a) a touch-born triangle of fixed size (4 mm) is added: the same
  change at every size, so its time shows whether the update depends on the model's size
  (the flatness ratio is taken on it); (b) one existing patch is repositioned by 1 mm, as a
  touch does: its cost follows the patch's size (a coarse model's patches span more cells);
  (c) a touch 1 mm inside the surface through the local surface estimate and the force
  model's update together (the window's patches subdivided and moved): its pieces are
  bounded by the window, not by the model.
  The batch recompute resamples every patch, rebuilds the grid and transforms it. All on a
  64 x 32 grid with 8 x 8 harmonics, six channels.
- *Estimators*: the sphere with only its upper half observed (and a sparse band below):
  the coefficients of the zero-filled DFT and of WLS, compared with the true diagram at
  the observed samples and with the complete model's series.
- *Refinement*: the vision-like L-shape prism, Chamfer distance to the truth after 0, 5,
  10, 20 touches drawn uniformly from the true surface, and the distance from the true
  inner-corner faces to the model after touches directed at the inner corner; with the
  local surface estimate, and under ``literal`` with the seed's rules beside it. (The
  fixture offsets each hull face as a whole, which is what a whole-patch reposition
  undoes: it favours the literal rules.)
"""

from __future__ import annotations

import time

import numpy as np

from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.force_model import ForceModel3D, sample_patches, wls_fit
from graspsense.modeling.spatial.surface_coords import SphericalParam
from graspsense.modeling.spatial.touch import touch_triangle

__all__ = ["sphere_patches", "bench_model", "refinement_experiment"]


def sphere_patches(n: int, radius: float = 0.05) -> np.ndarray:
    """Exactly ``n`` triangles (``n`` even) tiling a sphere: a latitude-longitude grid of
    ``n / 2`` quads, two triangles each, fan-free poles (triangles there are thin)."""
    if n < 8 or n % 2:
        raise ValueError(f"need an even number of patches >= 8, got {n}")
    q = n // 2
    rows = max(2, int(round(np.sqrt(q / 2))))
    while q % rows:
        rows -= 1
    cols = q // rows
    th = np.linspace(1e-3, np.pi - 1e-3, rows + 1)
    ph = np.linspace(0, 2 * np.pi, cols + 1)
    T, P = np.meshgrid(th, ph, indexing="ij")
    xyz = radius * np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    a, b = xyz[:-1, :-1], xyz[1:, :-1]
    c, d = xyz[1:, 1:], xyz[:-1, 1:]
    t1 = np.stack([a, b, c], -2).reshape(-1, 3, 3)
    t2 = np.stack([a, c, d], -2).reshape(-1, 3, 3)
    return np.concatenate([t1, t2])


def cen_unit(rng) -> np.ndarray:
    """A uniformly random unit vector (3,)."""
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _normals(t):
    c = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def _local_touches(tris, nrm, fm, rng, updates: int) -> tuple:
    """(c) touches through the local surface estimate, each 1 mm inside a patch of a model
    whose prisms are 2 mm: the estimate's fusion and the force model's update, timed
    together; the model and the force model put back after each. Returns the times (s),
    the pieces each touch left in the window and the cells it changed."""
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.refine import force_change
    from graspsense.modeling.spatial.touch import integrate_touch

    base = PatchModel(tris, 2e-3, nrm, provenance="hull")
    times, pieces, cells = [], [], []
    for _ in range(max(1, updates // 3)):
        j = int(rng.integers(len(tris)))
        pm = base.copy()
        p = tris[j].mean(axis=0) - 1e-3 * nrm[j]
        t0 = time.perf_counter()
        upd = integrate_touch(pm, p, nrm[j], noise=5e-4)
        out = fm.update(**force_change(pm, upd))
        times.append(time.perf_counter() - t0)
        pieces.append(len(upd.added))
        cells.append(len(out["cells"]))
        rows = [base.index_of(i) for i in upd.removed]
        fm.update(removed=upd.added, added_ids=upd.removed, added_tris=base.triangles[rows],
                  added_normals=base.normals[rows])
    return times, pieces, cells


def bench_update(sizes=(100, 1000, 10_000, 100_000), grid=(64, 32), harmonics=(8, 8),
                 updates: int = 30, progress=None) -> list:
    rows = []
    prm = SphericalParam(np.zeros(3))
    rng = np.random.default_rng(0)
    for n in sizes:
        tris = sphere_patches(n)
        nrm = _normals(tris)
        fm = ForceModel3D(prm, grid, harmonics)
        t0 = time.perf_counter()
        fm.build(np.arange(n), tris, nrm)
        build_s = time.perf_counter() - t0
        times, cells, add_t, add_cells = [], [], [], []
        nxt = n
        for _ in range(updates):
            j = int(rng.integers(n))
            new = tris[j] + 1e-3 * nrm[j]
            t0 = time.perf_counter()
            out = fm.update(removed=[j], added_ids=[nxt], added_tris=new[None],
                            added_normals=nrm[j][None])
            times.append(time.perf_counter() - t0)
            cells.append(len(out["cells"]))
            fm.update(removed=[nxt], added_ids=[j], added_tris=tris[j][None],
                      added_normals=nrm[j][None])
            nxt += 1
            # a fixed-size touch-born triangle just outside the surface, then taken away
            p = cen_unit(rng) * 0.0505
            tri = touch_triangle(p, p / np.linalg.norm(p), 4e-3)
            t0 = time.perf_counter()
            out = fm.update(added_ids=[nxt], added_tris=tri[None],
                            added_normals=(p / np.linalg.norm(p))[None])
            add_t.append(time.perf_counter() - t0)
            add_cells.append(len(out["cells"]))
            fm.update(removed=[nxt])
            nxt += 1
        local_t, local_pieces, local_cells = _local_touches(tris, nrm, fm, rng, updates)
        batch = []
        for _ in range(3):
            t0 = time.perf_counter()
            fresh = ForceModel3D(prm, grid, harmonics)
            s = sample_patches(tris, nrm, prm, grid, fresh.contact, fresh.origin)
            from graspsense.modeling.spatial.force_model import (
                _cell_values,
                _pair_table,
                series_from_grid,
            )

            cl, _, ar, rd, aw = _pair_table(s)
            vals, _, _ = _cell_values(cl, ar, rd, aw, grid[0] * grid[1], fresh.depth)
            series_from_grid(vals.reshape(grid[0], grid[1], -1), harmonics, prm.period_u,
                             prm.period_v)
            batch.append(time.perf_counter() - t0)
        row = {"patches": n,
               "add_touch_triangle_median_s": float(np.median(add_t)),
               "add_touch_triangle_cells_median": float(np.median(add_cells)),
               "reposition_patch_median_s": float(np.median(times)),
               "reposition_patch_cells_median": float(np.median(cells)),
               "local_touch_median_s": float(np.median(local_t)),
               "local_touch_pieces_median": float(np.median(local_pieces)),
               "local_touch_cells_median": float(np.median(local_cells)),
               "batch_recompute_median_s": float(np.median(batch)),
               "speedup_add": float(np.median(batch) / np.median(add_t)),
               "speedup_reposition": float(np.median(batch) / np.median(times)),
               "initial_build_s": build_s}
        rows.append(row)
        if progress:
            progress(f"bench model: {n} patches: add {row['add_touch_triangle_median_s'] * 1e3:.2f}"
                     f" ms, reposition {row['reposition_patch_median_s'] * 1e3:.2f} ms, local "
                     f"touch {row['local_touch_median_s'] * 1e3:.1f} ms, batch "
                     f"{row['batch_recompute_median_s'] * 1e3:.1f} ms")
    return rows


def bench_estimators(grid=(64, 32), harmonics=(6, 6)) -> dict:
    """Complete and partial coverage of a sphere: DFT (zero-filled grid) against WLS."""
    prm = SphericalParam(np.zeros(3))
    c = ContactModel3D()
    tris = sphere_patches(20_000)
    nrm = _normals(tris)
    full = ForceModel3D(prm, grid, harmonics)
    full.build(np.arange(len(tris)), tris, nrm)
    cen = tris.mean(axis=1)
    # partial, uneven coverage: the upper hemisphere, and 3% of the patches below it (so
    # most cells of the lower half are empty: the zero-filled grid's weakness)
    below = np.random.default_rng(0).random(len(tris)) < 0.03
    keep = (cen[:, 2] > 0) | below
    part = ForceModel3D(prm, grid, harmonics)
    part.build(np.arange(len(tris))[keep], tris[keep], nrm[keep])
    s_part = sample_patches(tris[keep], nrm[keep], prm, grid, c, np.zeros(3))
    s_full = sample_patches(tris, nrm, prm, grid, c, np.zeros(3))
    wls_part = wls_fit(s_part, harmonics, prm.period_u, prm.period_v)
    wls_full = wls_fit(s_full, harmonics, prm.period_u, prm.period_v)

    def rms(series, s):
        d = series.evaluate(s.u, s.v) - s.w
        return float(np.sqrt(np.sum(s.area[:, None] * d**2) / np.sum(s.area)))

    return {
        "grid": list(grid), "harmonics": list(harmonics),
        "observed_fraction_of_area": float(s_part.area.sum() / s_full.area.sum()),
        "empty_cells_partial": int(np.sum(part.weight == 0)),
        "complete": {"dft_rms_at_samples": rms(full.series, s_full),
                     "wls_rms_at_samples": rms(wls_full, s_full),
                     "dft_vs_wls_max_coefficient_gap": float(np.max(np.abs(full.F - wls_full.F)))},
        "partial": {"dft_rms_at_observed": rms(part.series, s_part),
                    "wls_rms_at_observed": rms(wls_part, s_part),
                    "dft_rms_everywhere": rms(part.series, s_full),
                    "wls_rms_everywhere": rms(wls_part, s_full)},
    }


def refinement_experiment(counts=(0, 5, 10, 20), seed: int = 0, samples: int = 20_000) -> dict:
    """Chamfer distance of the vision-like L prism after touches (see the module doc)."""
    from graspsense.modeling.base.geometry import sample_surface
    from graspsense.modeling.base.metrics import surface_metrics
    from graspsense.modeling.fixtures import (
        in_notch,
        object_mesh,
        synthetic_touches,
        vision_like_model,
    )
    from graspsense.modeling.spatial.refine import build_force_model3d, refine

    truth = object_mesh("lshape")
    notch_faces = truth[in_notch(truth.mean(axis=1))]
    notch_pts = sample_surface(notch_faces, samples // 4, np.random.default_rng(seed + 2))
    diag = float(np.linalg.norm(np.ptp(truth.reshape(-1, 3), axis=0)))

    def measure(m):
        from scipy.spatial import cKDTree

        pts = sample_surface(m.triangles, samples, np.random.default_rng(seed + 3))
        d_notch, _ = cKDTree(pts).query(notch_pts)
        chamfer = surface_metrics(m.triangles, truth, n=samples, seed=seed + 3)["chamfer_m"]
        return chamfer, float(d_notch.mean())

    out = {"object": "lshape", "diagonal_m": diag, "uniform": [], "inner_corner": [],
           "literal": {"uniform": [], "inner_corner": []}}
    for rules in ("local", "literal"):
        into = out if rules == "local" else out["literal"]
        for policy, region in (("uniform", None), ("inner_corner", in_notch)):
            base = vision_like_model(truth, seed=seed)
            pts, nrm = synthetic_touches(truth, max(counts), seed=seed + 7, region=region)
            for k in counts:
                m = base.copy()
                fm = build_force_model3d(m, "prism", (48, 24), (6, 6))
                refine(m, pts[:k], nrm[:k], fm, keep_history=False, rules=rules)
                ch, dn = measure(m)
                into[policy].append({"touches": k, "chamfer_m": ch,
                                     "chamfer_over_diagonal": ch / diag,
                                     "inner_corner_to_model_m": dn, "patches": len(m)})
    return out


def bench_model(sizes=(100, 1000, 10_000, 100_000), progress=None) -> dict:
    rows = bench_update(sizes, progress=progress)
    t = [r["add_touch_triangle_median_s"] for r in rows]
    return {
        "benchmark": "model",
        "update": rows,
        "update_flatness_ratio_largest_over_smallest": t[-1] / t[0],
        "estimators": bench_estimators(),
        "refinement": refinement_experiment(),
    }
