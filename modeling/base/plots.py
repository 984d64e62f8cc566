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

__all__ = ["pyplot", "save_png", "equal_axes_3d", "patches_figure", "mm_axes_3d", "mark_points",
           "finger_colour", "draw_patches", "PROBE_COLOUR", "CONTACT_COLOUR", "STYLE"]


#: colours every figure gives the same things
PROBE_COLOUR = "#d62728"
CONTACT_COLOUR = "#1f3fbf"

#: the project's one figure style (``pyplot`` applies it)
STYLE = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
         "xtick.labelsize": 8, "ytick.labelsize": 8, "figure.facecolor": "white",
         "savefig.facecolor": "white", "axes.grid": False}


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed), in :data:`STYLE`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(STYLE)
    return plt


#: fingers' colours: none of them the probe's red or the contacts' blue
_FINGERS = ("C2", "C4", "C1", "C6", "C8", "C9", "C5", "C7")


def finger_colour(j: int) -> str:
    """The colour of finger (or contact) ``j`` in every figure."""
    return _FINGERS[j % len(_FINGERS)]


def mm_axes_3d(ax, points_m, min_half: float = 1e-3) -> None:
    """A 3-D axes drawn in metres but read in millimetres: equal aspect around
    ``points_m`` (n, 3) (half side at least ``min_half`` m), axis labels in mm and tick
    labels scaled to mm, and markers drawn in call order (so that points added last stay
    on top, see :func:`mark_points`)."""
    from matplotlib.ticker import FuncFormatter

    equal_axes_3d(ax, points_m, min_half=min_half)
    ax.set_box_aspect((1, 1, 1))
    fmt = FuncFormatter(lambda v, _pos: f"{v * 1e3:.0f}")
    for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y"), (ax.zaxis, "z")):
        axis.set_major_formatter(fmt)
        axis.set_label_text(f"{name} (mm)")
    ax.computed_zorder = False


def mark_points(ax, points_m, colour, label=None, size: float = 70.0):
    """Points (k, 3), m, as large markers with a white rim, drawn on top of the surfaces
    of a :func:`mm_axes_3d` axes; ``label`` goes to the legend."""
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if len(p) == 0:
        return None
    return ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=size, color=colour, edgecolors="white",
                      linewidths=1.2, depthshade=False, zorder=10, label=label)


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
        Touches, m: drawn on top in the probe colour.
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
        norm = plt.Normalize(0, max(float(h[seen].max()) if seen.any() else 1.0, 1e-3))
        draw_patches(ax, T, h * 1e-3, norm, seen)
        label = "prism height (mm)" + ("; grey: not seen" if not seen.all() else "")
        fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, shrink=0.6,
                     pad=0.12, label=label)
    if truth is not None and not beside:
        t = truth[:: max(1, len(truth) // 400)]
        ax.add_collection3d(Poly3DCollection(t, facecolors=(0, 0, 0, 0), edgecolors="0.6",
                                             linewidths=0.3))
    if beside:
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        ax2.add_collection3d(Poly3DCollection(truth, facecolors=(0.85, 0.5, 0.3, 0.6),
                                              edgecolors="k", linewidths=0.2))
        extent.append(np.asarray(truth).reshape(-1, 3))
        mm_axes_3d(ax2, np.concatenate(extent), min_half=1e-6)
        ax2.set_title("true mesh")
    mm_axes_3d(ax, np.concatenate(extent), min_half=1e-6)
    if points is not None and len(points):
        mark_points(ax, points, PROBE_COLOUR, "touches", size=50)
        ax.legend(loc="upper left")
    ax.set_title(title or f"patch model: {len(T)} patches")
    return save_png(fig, path)


def draw_patches(ax, triangles_m, uncertainty_m, norm, seen=None) -> None:
    """Patches (n, 3, 3), m, on a 3-D axes, coloured by prism height (n,), m, through
    ``norm`` (in mm) on viridis; patches not ``seen`` (n,) are grey."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    T = np.asarray(triangles_m, dtype=np.float64).reshape(-1, 3, 3)
    if len(T) == 0:
        return
    h = np.asarray(uncertainty_m, dtype=np.float64).reshape(-1) * 1e3
    seen = np.ones(len(T), bool) if seen is None else np.asarray(seen, bool)
    colours = plt.get_cmap("viridis")(norm(np.maximum(h, getattr(norm, "vmin", 0.0) or 0.0)))
    colours[~seen] = (0.6, 0.6, 0.6, 0.5)
    colours[:, 3] = np.where(seen, 0.85, 0.5)
    ax.add_collection3d(Poly3DCollection(T, facecolors=colours, edgecolors=(0, 0, 0, 0.25),
                                         linewidths=0.2))
