"""Figures of a spatial grasp, each saved as a PNG: the object with the contacts, their
inward normals and migration paths; the hand pose (palm and fingers, from the hand's own
kinematics, over the object); and the task against the contact wrench volume per axis
(the extents ``beta+-`` of the grasp's generators beside the task's ``alpha+-``); and the
hand index along the Manipulability behaviour's moves."""

from __future__ import annotations

import numpy as np

from graspsense.modeling.base.plots import (
    CONTACT_COLOUR,
    finger_colour,
    mark_points,
    mm_axes_3d,
    pyplot,
    save_png,
)

__all__ = ["contacts_figure", "hand_figure", "wrench_figure", "hand_index_figure"]

_AXES6 = ("fx", "fy", "fz", "mx/rho", "my/rho", "mz/rho")


def _mesh(ax, tris, alpha=0.25):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax.add_collection3d(Poly3DCollection(tris, facecolors=(0.85, 0.55, 0.35, alpha),
                                         edgecolors=(0, 0, 0, 0.15), linewidths=0.3))
    v = np.asarray(tris, dtype=np.float64).reshape(-1, 3)
    c, r = (v.min(0) + v.max(0)) / 2, float(np.ptp(v, axis=0).max()) / 2 * 1.3
    mm_axes_3d(ax, np.array([c - r, c + r]))


def contacts_figure(problem, plan, path, title=""):
    """The object, the plan's contacts with inward normals, and each contact's path."""
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    _mesh(ax, problem.triangles)
    for j, pj in enumerate(plan.paths):
        uv = np.array([x for x in pj if np.all(np.isfinite(x))], dtype=float).reshape(-1, 2)
        if len(uv) > 1:
            h = problem.surface(uv)
            p = h.points[h.valid]
            ax.plot(*p.T, "-", color=finger_colour(j), lw=1.2, alpha=0.8)
    L = 0.3 * problem.rho
    for j, (p, n) in enumerate(zip(plan.points, plan.normals, strict=True)):
        ax.quiver(*(p - L * n), *(L * n), color=finger_colour(j), lw=2)
        mark_points(ax, p, finger_colour(j), f"contact {j + 1}")
    ax.legend(loc="upper left", title="inward normals; lines: paths")
    q = plan.quality
    ax.set_title(title or f"{'sufficient' if q.sufficient else 'not sufficient'}, "
                 f"E2 {q.error2:.3g}", fontsize=10)
    return save_png(fig, path)


def hand_figure(problem, points, normals, X_OH, hand, joints, path, title=""):
    """The palm (a circle), each finger's links from its IK solution, and the contacts."""
    from graspsense.modeling.hand import finger_base

    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    _mesh(ax, problem.triangles, alpha=0.2)
    a = np.linspace(0, 2 * np.pi, 50)
    rim = np.c_[hand.palm_radius * np.cos(a), hand.palm_radius * np.sin(a), np.zeros(50)]
    rim = rim @ X_OH[:3, :3].T + X_OH[:3, 3]
    ax.plot(*rim.T, "-", color="0.3", lw=1.5,
            label=f"palm (disc, radius {hand.palm_radius * 1e3:.0f} mm)")
    lengths = np.asarray(hand.link_lengths)
    for f, q in enumerate(joints):
        if q is None:
            continue
        XB = X_OH @ finger_base(hand, f)
        s = np.cumsum(q[1:])
        steps = np.c_[lengths * np.cos(s), np.zeros(len(s)), -lengths * np.sin(s)]
        c0, s0 = np.cos(q[0]), np.sin(q[0])
        Rz = np.array([[c0, -s0, 0], [s0, c0, 0], [0, 0, 1.0]])
        pts_B = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)]) @ Rz.T
        pts = pts_B @ XB[:3, :3].T + XB[:3, 3]
        ax.plot(*pts.T, "-o", color=finger_colour(f), lw=2, ms=3, label=f"finger {f + 1}")
    mark_points(ax, points, CONTACT_COLOUR, "planned contacts", size=50)
    ax.legend(loc="upper left")
    ax.set_title(title or "hand pose", fontsize=10)
    return save_png(fig, path)


def wrench_figure(quality, task, path, title=""):
    """Bars of the task's ``alpha+-`` against the grasp's ``beta+-`` per task axis."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    k = np.arange(task.n)
    names = [_AXES6[int(np.argmax(np.abs(t)))] if np.count_nonzero(np.round(t, 9)) == 1
             else f"t{i}" for i, t in enumerate(task.directions)]
    ax.bar(k - 0.2, task.alpha_plus, 0.4, color="0.7", label="task: alpha+- (what it asks)")
    ax.bar(k - 0.2, task.alpha_minus, 0.4, color="0.7")
    ax.bar(k + 0.2, quality.beta_plus, 0.4, color="C0",
           label="grasp: beta+- (what its contacts reach)")
    ax.bar(k + 0.2, quality.beta_minus, 0.4, color="C0")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(k, names)
    ax.set_ylabel("extent per unit normal force")
    ax.set_xlabel("task direction (moments over the object's radius rho)")
    ax.legend(fontsize=8)
    ax.set_title(title or ("covered" if quality.covered else "not covered"), fontsize=10)
    return save_png(fig, path)


def hand_index_figure(values, path, title=""):
    """The hand index after each accepted Manipulability move."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    v = np.asarray(values, dtype=float)
    ax.plot(np.arange(len(v)), v, "o-")
    ax.set_xlabel("Manipulability move")
    ax.set_ylabel("hand index (m^3, weighted)")
    ax.set_title(title or "hand index along the trace", fontsize=10)
    return save_png(fig, path)
