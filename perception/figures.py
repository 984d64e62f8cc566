"""Perception figures, each saved as a PNG: detected lines over a frame, matches between two
frames with the epipolar lines of the first frame's segment ends, and the 3-D lines
coloured by label over the visual hull's surface points (the patch mesh is drawn by the
floor's :func:`graspsense.modeling.base.plots.patches_figure`)."""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.plots import mm_axes_3d, pyplot, save_png

__all__ = ["lines_figure", "matches_figure", "lines3d_figure"]


def lines_figure(image, segments, path, title=""):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    ax.imshow(image)
    for a, b in zip(segments.p0, segments.p1, strict=True):
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="lime", lw=1.5)
        ax.plot(*a, "o", color="yellow", ms=2)
    ax.set_title(title or f"{len(segments)} line segments", fontsize=10)
    ax.axis("off")
    return save_png(fig, path)


def matches_figure(img1, img2, s1, s2, matches, F, path, title=""):
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    axes[0].imshow(img1)
    axes[1].imshow(img2)
    h, w = img2.shape[:2]
    for k, (i, j) in enumerate(matches):
        c = f"C{k % 10}"
        for ax, s, idx in ((axes[0], s1, i), (axes[1], s2, j)):
            ax.plot([s.p0[idx, 0], s.p1[idx, 0]], [s.p0[idx, 1], s.p1[idx, 1]], "-", color=c,
                    lw=2)
        for p in (s1.p0[i], s1.p1[i]):  # epipolar lines of the first segment's ends
            a, b, cc = F @ np.r_[p, 1.0]
            if abs(b) > 1e-12:
                xs = np.array([0, w - 1])
                axes[1].plot(xs, -(a * xs + cc) / b, ":", color=c, lw=0.8)
    for ax in axes:
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        ax.axis("off")
    fig.suptitle(title or f"{len(matches)} matches with epipolar lines", fontsize=10)
    return save_png(fig, path)


def lines3d_figure(lines, hull_points, path, truth_edges=None, title=""):
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    if hull_points is not None and len(hull_points):
        hp = hull_points[:: max(1, len(hull_points) // 3000)]
        ax.scatter(hp[:, 0], hp[:, 1], hp[:, 2], s=1, color="0.7", alpha=0.3)
    if truth_edges is not None:
        for a, b in truth_edges:
            ax.plot(*np.c_[a, b], color="k", lw=0.6, ls="--")
    colors = {"crease": "C0", "marking": "C2", "extremal": "C3", "fixed": "C1",
              "unknown": "C7"}
    for L in lines:
        ax.plot(*L.endpoints.T, color=colors.get(L.label, "C7"), lw=2)
    for lab, c in colors.items():
        if any(L.label == lab for L in lines):
            ax.plot([], [], color=c, label=lab)
    extent = [L.endpoints for L in lines]
    if hull_points is not None and len(hull_points):
        extent.append(hull_points)
    if extent:
        mm_axes_3d(ax, np.concatenate([np.asarray(e).reshape(-1, 3) for e in extent]))
    if lines:
        ax.legend(fontsize=8, title="label" + ("; dashed: true edges"
                                               if truth_edges is not None else ""))
    ax.set_title(title or f"{len(lines)} 3-D lines over the visual hull (grey)", fontsize=10)
    return save_png(fig, path)


