"""Figures of the planar core, each saved as a PNG (matplotlib, Agg backend).

- :func:`force_model_figure`: each channel's sampled diagram with the truncated series;
- :func:`policy_figure`: the migration rule ``du(u)`` with attractors and repellers;
- :func:`plan_figure`: the shape with contacts, normals and migration paths, and bars of
  task against contact wrench volume per axis;
- :func:`regrasp_figure`: one such pair of panels per task of a sequence;
- :func:`bench_figure`: per-run times of the behaviours against A*, per configuration.

Files are written to a temporary name and renamed, so an interrupted run never leaves a
half-written PNG where a good one stood.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.plots import pyplot as _plt
from graspsense.modeling.base.plots import save_png

__all__ = ["force_model_figure", "policy_figure", "plan_figure", "regrasp_figure",
           "bench_figure", "save"]


def save(fig, path) -> Path:
    """Save a figure as PNG atomically; returns the path."""
    return save_png(fig, path, dpi=110)


def force_model_figure(exact, series, samples: int, path, title: str = "") -> Path:
    """Sampled diagram (dots), exact diagram (thin line) and truncated series (thick line).

    Parameters
    ----------
    exact : ExactForceModel
    series : FourierForceModel
    samples : int
        N, the sample count the series came from.
    """
    from graspsense.modeling.planar.force_model import channel_names

    plt = _plt()
    names = channel_names(exact.n_generators)
    uk, wk = exact.samples(samples)
    u = np.linspace(0, exact.length, 1200, endpoint=False)
    we = exact.wrench(u).reshape(len(u), -1)
    ws = series.evaluate(u)
    nc = len(names)
    fig, axes = plt.subplots(nc, 1, figsize=(8, 1.9 * nc), sharex=True, squeeze=False)
    for c, ax in enumerate(axes[:, 0]):
        ax.plot(u, we[:, c], color="0.6", lw=1, label="exact")
        ax.plot(uk, wk[:, c], ".", color="k", ms=3, label=f"{samples} samples")
        ax.plot(u, ws[:, c], color="C3", lw=1.6, label=f"K = {series.harmonics}")
        ax.set_ylabel(names[c])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("surface coordinate u")
    fig.suptitle(title or "force diagram and truncated series")
    return save(fig, path)


def policy_figure(u, du, zeros, path, title: str = "", fixed: float | None = None) -> Path:
    """The migration rule ``du(u)``; attractors as filled, repellers as open circles."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.axhline(0, color="0.5", lw=0.8)
    ax.plot(u, du, color="C0", lw=1.4, label="du(u)")
    for z in zeros:
        stable = z["kind"] == "stable"
        ax.plot(z["u"], 0, "o", ms=8, mfc="C2" if stable else "white",
                mec="C2" if stable else "C3", mew=1.8)
    ax.plot([], [], "o", mfc="C2", mec="C2", label="attractor")
    ax.plot([], [], "o", mfc="white", mec="C3", label="repeller")
    if fixed is not None:
        ax.axvline(fixed, color="k", ls=":", lw=1, label="fixed contact")
    ax.set_xlabel("surface coordinate u of the moving contact")
    ax.set_ylabel("migration du")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title or "Contact Geometry migration rule")
    ax.grid(alpha=0.3)
    return save(fig, path)


def _path_along_contour(ax, problem, us, j: int) -> None:
    """Draw contact j's migration path: the positions it visited (dots), joined along the
    contour the shorter way round (a contact that moves stays on the surface, so a move
    round a corner is drawn round it, not as a chord), as a band over the outline (each
    contact's band narrower than the one before, so that shared stretches show both)."""
    length = problem.length
    u = np.asarray(us, dtype=np.float64)
    d = (np.diff(u) + 0.5 * length) % length - 0.5 * length  # signed, the shorter way
    n = 1 + (np.abs(d) / (length / 256)).astype(int)
    way = np.concatenate([u[:1]] + [u[k] + d[k] * np.arange(1, n[k] + 1) / n[k]
                                    for k in range(len(d))])
    line = problem.contour.evaluate(problem.contour.wrap(way)).points
    dots = problem.contour.evaluate(problem.contour.wrap(u)).points
    color = f"C{j % 10}"
    ax.plot(line[:, 0], line[:, 1], "-", color=color, lw=6.0 - 1.5 * (j % 4), alpha=0.45,
            solid_capstyle="round")
    ax.plot(dots[:, 0], dots[:, 1], ".", color=color, ms=3)


def _shape_panel(ax, problem, us, paths=None, title=""):
    poly = problem.contour.polyline(720)
    closed = np.vstack([poly, poly[:1]])
    ax.fill(closed[:, 0], closed[:, 1], color="0.92", ec="0.3", lw=1.2)
    c = problem.exact.origin
    ax.plot(*c, "+", color="0.4")
    arcs = problem.constraints.inaccessible
    for a, b in arcs:
        span = np.mod(b - a, problem.length)
        uu = a + np.linspace(0, span, 60)
        pts = problem.contour.evaluate(uu).points
        ax.plot(pts[:, 0], pts[:, 1], color="C7", lw=5, alpha=0.6)
    scale = 0.25 * problem.moment_scale
    if paths:
        for j, path in enumerate(paths):
            seg = []
            for u in list(path) + [np.nan]:
                if np.isnan(u):  # a lifted contact: its path breaks
                    if len(seg) > 1:
                        _path_along_contour(ax, problem, seg, j)
                    seg = []
                else:
                    seg.append(u)
    pts, nrm = problem.points(us)
    for j, (p, n) in enumerate(zip(pts, nrm, strict=True)):
        ax.annotate("", xy=p, xytext=p - scale * n,
                    arrowprops={"arrowstyle": "->", "color": f"C{j % 10}", "lw": 1.8})
        ax.plot(*p, "o", color=f"C{j % 10}", ms=6)
        ax.text(*(p - 1.35 * scale * n), str(j), fontsize=8, ha="center", va="center")
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def _bars_panel(ax, task, quality, title=""):
    from graspsense.planning.tasks import AXES_2D

    names = []
    for t in task.directions:
        k = int(np.argmax(np.abs(t)))
        names.append(AXES_2D[k] if np.isclose(abs(t[k]), 1.0) else "dir")
    x = np.arange(task.n)
    w = 0.38
    ax.bar(x - w / 2, task.alpha_plus, w, color="0.75", label="task alpha")
    ax.bar(x - w / 2, task.alpha_minus, w, color="0.75")
    ax.bar(x + w / 2, quality.beta_plus, w, color="C0", label="contacts beta")
    ax.bar(x + w / 2, quality.beta_minus, w, color="C0")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, names)
    ax.legend(fontsize=7, loc="upper right")
    ok = ("covered" if quality.covered else "not covered") + ", " + (
        "sufficient" if quality.sufficient else "not sufficient")
    ax.set_title(title or f"wrench volume per axis ({ok})", fontsize=9)
    ax.grid(alpha=0.3, axis="y")


def plan_figure(problem, us, quality, path, paths=None, title: str = "") -> Path:
    """Shape with contacts, inward normals and migration paths; task vs contact volume."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.4),
                                 gridspec_kw={"width_ratios": [1.2, 1]})
    _shape_panel(a1, problem, us, paths, title or f"{problem.contour.name}: contacts")
    _bars_panel(a2, problem.task, quality)
    return save(fig, path)


def regrasp_figure(problem_for, stages, path) -> Path:
    """One row per task: the grasp after migration (moves drawn) and its wrench volumes."""
    plt = _plt()
    n = len(stages)
    fig, axes = plt.subplots(n, 2, figsize=(10, 4.6 * n), squeeze=False,
                             gridspec_kw={"width_ratios": [1.2, 1], "hspace": 0.35})
    for k, st in enumerate(stages):
        prob = problem_for(st.task)
        paths = [[float(u)] for u in st.start]
        for mv in st.moves:
            paths[mv.contact] += [np.nan, mv.placed_at]
        blocked = f", blocked: {st.blocked}" if st.blocked else ""
        _shape_panel(axes[k, 0], prob, st.final, None,
                     f"task {k + 1}: {st.task.name} ({len(st.moves)} moves{blocked})")
        # moves as dashed chords from where a contact lifted to where it landed
        for mv in st.moves:
            p = prob.contour.evaluate([mv.lifted_from, mv.placed_at]).points
            axes[k, 0].plot(p[:, 0], p[:, 1], "--", color=f"C{mv.contact % 10}", lw=1)
        _bars_panel(axes[k, 1], st.task, st.quality)
    return save(fig, path)


def bench_figure(result: dict, path) -> Path:
    """Times to the goal, behaviours against A*, one column of dots per configuration."""
    plt = _plt()
    cfgs = result["per_config"]
    fig, ax = plt.subplots(figsize=(9, 4))
    for k, c in enumerate(cfgs):
        rows = [r for r in result["runs"]
                if (r["shape"], r["contact"], r["contacts"]) == (c["shape"], c["contact"],
                                                                 c["contacts"])]
        tb = [r["behaviours"]["time_s"] for r in rows]
        ta = [r["astar"]["time_s"] for r in rows]
        ax.plot(np.full(len(tb), k - 0.12), tb, "o", color="C0", ms=4, alpha=0.7)
        ax.plot(np.full(len(ta), k + 0.12), ta, "s", color="C3", ms=4, alpha=0.7)
        ax.plot([k - 0.25, k + 0.01], [c["behaviours_median_time_s"]] * 2, color="C0", lw=2)
        ax.plot([k - 0.01, k + 0.25], [c["astar_median_time_s"]] * 2, color="C3", lw=2)
    ax.plot([], [], "o", color="C0", label="behaviours")
    ax.plot([], [], "s", color="C3", label=f"A* ({result['bins']} bins)")
    ax.set_yscale("log")
    ax.set_xticks(range(len(cfgs)),
                  [f"{c['shape']}\n{c['contacts']} {c['contact']}" for c in cfgs], fontsize=8)
    ax.set_ylabel("time to a covered, sufficient grasp (s)")
    ax.set_title(f"bench planar: median ratio {result['overall']['median_ratio']:.1f}x, "
                 f"ratio of medians {result['overall']['ratio_of_medians']:.1f}x", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return save(fig, path)
