"""The closed loop's figures: the patch model before and after touch with the touches,
the force model's spectra, the behaviour trace over planning rounds, and the final
grasp (contacts, wrench space, palm pose).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import read_jsonl
from graspsense.modeling.base.plots import (
    CONTACT_COLOUR,
    PROBE_COLOUR,
    draw_patches,
    mark_points,
    mm_axes_3d,
    pyplot,
    save_png,
)

__all__ = ["loop_figures", "grasp_figures"]


def loop_figures(run_dir: Path, result, before) -> list:
    """The run's patch model before and after touch, force spectra and behaviour trace,
    as PNGs in ``run_dir/figures``; returns their paths."""
    fig_dir = run_dir / "figures"
    made = []
    plt = pyplot()
    made.append(_before_after(fig_dir / "patches_touch.png", before, result))
    # force-model spectra before and after
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (name, F) in zip(axes, _spectra(run_dir), strict=False):
        im = ax.imshow(np.log10(1e-9 + np.abs(F).sum(-1)), cmap="viridis")
        ax.set_title(f"log10 |F_mn| summed over channels: {name}", fontsize=8)
        ax.set_xlabel("n (v harmonic)")
        ax.set_ylabel("m (u harmonic)")
        fig.colorbar(im, ax=ax)
    made.append(save_png(fig, fig_dir / "spectra.png", dpi=80))
    # behaviour trace: error over the steps of every round
    trace = read_jsonl(run_dir / "plan.jsonl")
    fig, ax = plt.subplots(figsize=(8, 3.5))
    if trace:
        x = np.arange(len(trace))
        ax.semilogy(x, [max(e["error2"], 1e-12) for e in trace], "-o", ms=3)
        for i, e in enumerate(trace):
            if i == 0 or e["round"] != trace[i - 1]["round"]:
                ax.axvline(i, color="0.8", lw=0.8)
        ax.set_xlabel("transition (rounds separated by grey lines)")
        ax.set_ylabel("task error E^2")
    ax.set_title("behaviour trace over planning rounds", fontsize=9)
    made.append(save_png(fig, fig_dir / "trace.png", dpi=80))
    return made


def _before_after(path: Path, before, result) -> Path:
    """The patch model before and after touch on one colour scale (prism height, mm),
    with the probe touches and grasp contacts on top of the second."""
    plt = pyplot()
    models = [m for m in (before, result.patches) if m is not None and len(m)]
    from matplotlib.colors import LogNorm

    # a log scale: a touch takes millimetres of prism height down to tenths
    top = max([float(m.uncertainty.max()) * 1e3 for m in models] + [1.0])
    norm = LogNorm(vmin=min(0.1, top / 10), vmax=top)
    fig = plt.figure(figsize=(12, 5.4))
    pts = np.concatenate([m.triangles.reshape(-1, 3) for m in models]) if models else \
        np.zeros((0, 3))
    hits = [t for t in result.touches if t.hit]
    for k, (m, title) in enumerate(((before, "before touch"), (result.patches, "after touch"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        if m is not None and len(m):
            draw_patches(ax, m.triangles, m.uncertainty, norm)
        mm_axes_3d(ax, pts)
        if k == 1:
            probes = [t.point for t in hits if not t.reason.startswith("grasp")]
            grasp = [t.point for t in hits if t.reason.startswith("grasp")]
            mark_points(ax, probes, PROBE_COLOUR, f"probe touches ({len(probes)})")
            mark_points(ax, grasp, CONTACT_COLOUR, f"grasp contacts ({len(grasp)})")
            if probes or grasp:
                ax.legend(loc="upper left")
        ax.set_title(f"patch model {title} ({0 if m is None else len(m)} patches)")
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=fig.axes, shrink=0.7,
                 label="prism height: the model's uncertainty (mm, log scale)")
    return save_png(fig, path, dpi=80)


def _spectra(run_dir: Path):
    steps = sorted((run_dir / "model").glob("step_*.npz"))
    out = []
    for name, p in (("vision", steps[0] if steps else None),
                    ("final", steps[-1] if steps else None)):
        if p is not None:
            with np.load(p) as d:
                out.append((f"{name} ({p.stem})", d["F"]))
    return out


def grasp_figures(run_dir: Path, result, cfg) -> list:
    """The final grasp on the problem it was planned on (contacts and their paths, wrench
    space, the palm pose when reachable), as PNGs in ``run_dir/figures``."""
    from graspsense.modeling.hand import HandSpec
    from graspsense.planning.spatial.figures import contacts_figure, hand_figure, wrench_figure

    made = []
    P, task = result.problem, result.problem.task
    plan = result.plan
    q = plan.quality
    fig_dir = run_dir / "figures"
    try:
        made.append(contacts_figure(P, plan, fig_dir / "contacts.png",
                                    f"final grasp: {'sufficient' if q.sufficient else 'not'}"))
    except ValueError:
        pass
    made.append(wrench_figure(q, task, fig_dir / "wrench.png"))
    r = plan.reach
    if r is not None and r.reachable:
        made.append(hand_figure(P, plan.points, plan.normals, r.X_OH,
                                HandSpec(fingers=cfg.fingers), r.joints,
                                fig_dir / "hand.png", "palm pose"))
    return made
