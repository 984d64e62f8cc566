"""Figures of the 3-D models, each saved as a PNG (matplotlib, Agg backend).

- :func:`diagram_figure`: each channel's grid diagram over ``(u, v)`` beside its
  truncated series;
- :func:`spectrum_figure`: coefficient magnitudes ``|F[m, n]|`` per channel;
- :func:`patches_figure`: the patch model coloured by uncertainty, with the touches.

Written to a temporary name and renamed, so an interrupted run never leaves a
half-written PNG.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["diagram_figure", "spectrum_figure", "patches_figure", "pyplot", "save_png"]

CHANNELS = ("fx", "fy", "fz", "tx", "ty", "tz")


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path, dpi: int = 100) -> Path:
    """Save a figure as PNG atomically (temporary name, then rename) and close it.

    Every figure of the project goes through here.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
        pyplot().close(fig)
    return path



def diagram_figure(model, path, title: str = "") -> Path:
    """Grid diagram (left) and truncated series on the cell centres (right), 6 channels
    of the first generator."""
    plt = pyplot()
    nu, nv = model.grid
    u, v = model.cell_uv()
    series = model.series.evaluate(u, v).reshape(nu, nv, -1)
    vals = model.values.reshape(nu, nv, -1)
    fig, axes = plt.subplots(6, 2, figsize=(8, 13), squeeze=False)
    ext = [0, model.param.period_u, model.param.period_v, 0]
    for c in range(6):
        lim = max(float(np.max(np.abs(vals[..., c]))), 1e-12)
        for k, (data, lab) in enumerate(((vals, "grid"), (series, "series"))):
            ax = axes[c, k]
            im = ax.imshow(data[..., c].T, extent=ext, aspect="auto", cmap="coolwarm",
                           vmin=-lim, vmax=lim)
            ax.set_title(f"{CHANNELS[c]}: {lab}", fontsize=8)
            ax.tick_params(labelsize=6)
        fig.colorbar(im, ax=axes[c, :].tolist(), shrink=0.8)
    axes[-1, 0].set_xlabel("u")
    axes[-1, 0].set_ylabel("v")
    mm, nn = model.harmonics
    fig.suptitle(title or f"force diagram, {nu}x{nv} grid, {mm}x{nn} harmonics")
    return save_png(fig, path)


def spectrum_figure(model, path, title: str = "") -> Path:
    """``log10 |F[m, n]|`` for each of the six channels of the first generator."""
    plt = pyplot()
    mm, nn = model.harmonics
    fig, axes = plt.subplots(2, 3, figsize=(10, 6), squeeze=False)
    for c in range(6):
        ax = axes[c // 3, c % 3]
        mag = np.log10(np.abs(model.F[..., c]) + 1e-12)
        im = ax.imshow(mag.T, origin="lower", extent=[-mm - 0.5, mm + 0.5, -nn - 0.5, nn + 0.5],
                       cmap="viridis", vmin=-8)
        ax.set_title(f"{CHANNELS[c]}", fontsize=9)
        ax.set_xlabel("m", fontsize=8)
        ax.set_ylabel("n", fontsize=8)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle(title or "spectrum log10 |F[m, n]|")
    return save_png(fig, path)


def patches_figure(model, path, touches=None, truth=None, title: str = "") -> Path:
    """Patches coloured by prism height (mm), touches as black dots, truth as a wireframe."""
    plt = pyplot()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    h = model.uncertainty * 1e3
    norm = plt.Normalize(0, max(float(h.max()) if len(h) else 1.0, 1e-6))
    cmap = plt.get_cmap("viridis")
    coll = Poly3DCollection(model.triangles, facecolors=cmap(norm(h)), edgecolors="k",
                            linewidths=0.2, alpha=0.8)
    ax.add_collection3d(coll)
    if truth is not None:
        t = truth[:: max(1, len(truth) // 400)]
        ax.add_collection3d(Poly3DCollection(t, facecolors=(0, 0, 0, 0), edgecolors="0.6",
                                             linewidths=0.3))
    if touches is not None and len(touches):
        tp = np.asarray(touches)
        ax.scatter(tp[:, 0], tp[:, 1], tp[:, 2], color="k", s=12, depthshade=False)
    pts = model.triangles.reshape(-1, 3)
    lo, hi = pts.min(0), pts.max(0)
    mid, span = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=True):
        setter(m - span, m + span)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, shrink=0.6, label="prism height (mm)")
    ax.set_title(title or f"patch model: {len(model)} patches", fontsize=10)
    return save_png(fig, path)
