"""Figures' common ground: matplotlib on the Agg backend, the atomic PNG save every
figure goes through, equal 3-D axes, and the one drawing of a triangle-patch model.

A patch model is drawn as its triangles coloured by prism height in millimetres (one
colour bar; patches not seen by any camera grey), optionally with points on top (touches,
contacts) and the true mesh beside it or as a faint wireframe in the same axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import atomic_path

__all__ = ["pyplot", "save_png", "equal_axes_3d", "patches_figure"]


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path, dpi: int = 100) -> Path:
    """Save a matplotlib figure as PNG atomically and close it. Every figure of the
    project goes through here."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    finally:
        pyplot().close(fig)
    return Path(path)


def equal_axes_3d(ax, points: np.ndarray, min_half: float = 1e-6) -> None:
    """Limits of a 3-D axes: a cube around points (n, 3), so that lengths read alike;
    its half side at least ``min_half`` (m)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        return
    lo, hi = pts.min(0), pts.max(0)
    mid, span = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, min_half)
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=True):
        setter(m - span, m + span)


def patches_figure(triangles, uncertainty, path, seen=None, truth=None, points=None,
                   title: str = "", truth_beside: bool = False) -> Path:
    """A patch model coloured by prism height, saved as a PNG.

    Parameters
    ----------
    triangles : ndarray, shape (n, 3, 3)
        The patches, m.
    uncertainty : ndarray, shape (n,)
        Prism heights, m (drawn in mm).
    path : str or Path
        The PNG.
    seen : ndarray, shape (n,), bool, optional
        Patches some camera saw; the others are grey.
    truth : ndarray, shape (m, 3, 3), optional
        The true mesh: a faint wireframe in the same axes, or its own panel with
        ``truth_beside``.
    points : ndarray, shape (k, 3), optional
        Drawn on top as black dots (touches).
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    T = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    h = np.asarray(uncertainty, dtype=np.float64).reshape(-1) * 1e3
    seen = np.ones(len(T), bool) if seen is None else np.asarray(seen, bool)
    beside = truth is not None and truth_beside
    fig = plt.figure(figsize=(6.5 * (2 if beside else 1), 6))
    ax = fig.add_subplot(1, 2 if beside else 1, 1, projection="3d")
    extent = [T.reshape(-1, 3)]
    if len(T):
        cmap = plt.get_cmap("viridis")
        norm = plt.Normalize(0, max(float(h[seen].max()) if seen.any() else 1.0, 1e-3))
        colors = [cmap(norm(v)) if s else (0.6, 0.6, 0.6, 0.5)
                  for v, s in zip(h, seen, strict=True)]
        ax.add_collection3d(Poly3DCollection(T, facecolors=colors, edgecolors="k",
                                             linewidths=0.2, alpha=0.8))
        label = "prism height (mm)" + ("; grey: not seen" if not seen.all() else "")
        fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6,
                     label=label)
    if truth is not None and not beside:
        t = truth[:: max(1, len(truth) // 400)]
        ax.add_collection3d(Poly3DCollection(t, facecolors=(0, 0, 0, 0), edgecolors="0.6",
                                             linewidths=0.3))
    if points is not None and len(points):
        tp = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        ax.scatter(tp[:, 0], tp[:, 1], tp[:, 2], color="k", s=12, depthshade=False)
    if beside:
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        ax2.add_collection3d(Poly3DCollection(truth, facecolors=(0.85, 0.5, 0.3, 0.6),
                                              edgecolors="k", linewidths=0.2))
        extent.append(np.asarray(truth).reshape(-1, 3))
        equal_axes_3d(ax2, np.concatenate(extent))
        ax2.set_title("true mesh", fontsize=10)
    equal_axes_3d(ax, np.concatenate(extent))
    ax.set_title(title or f"patch model: {len(T)} patches", fontsize=10)
    return save_png(fig, path)
