"""Figures of the 3-D models, each saved as a PNG (matplotlib, Agg backend).

- :func:`diagram_figure`: each channel's grid diagram over ``(u, v)`` beside its
  truncated series;
- :func:`spectrum_figure`: coefficient magnitudes ``|F[m, n]|`` per channel;
(the patch model coloured by uncertainty, with the touches, is the floor's
:func:`graspsense.modeling.base.plots.patches_figure`).

Written to a temporary name and renamed, so an interrupted run never leaves a
half-written PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.plots import pyplot, save_png

__all__ = ["diagram_figure", "spectrum_figure", ]

CHANNELS = ("fx", "fy", "fz", "tx", "ty", "tz")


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


