"""``report.html``: one page per run, viewable offline (figures by relative path, no
scripts, no network).

Sections: the summary table (reconstruction before and after touch, touches, grasp
quality, trial, wall time and each stage's share), the frames' contact sheet, the
perception figures, the patch model before and after touch with the touches, the
force-model spectra, the touches (each with its reason and the rule it triggered), the
planning rounds and the behaviour trace, the grasp, the wrench volumes and the trial.
"""

from __future__ import annotations

import html
from pathlib import Path

__all__ = ["write_report"]

_SECTIONS = (
    ("Frames", ["contact_sheet.png"]),
    ("Perception", ["lines.png", "matches.png", "lines3d.png", "patches.png"]),
    ("Patch model before and after touch", ["patches_touch.png"]),
    ("Force-model spectra", ["spectra.png"]),
    ("Behaviour trace", ["trace.png"]),
    ("Grasp", ["contacts.png", "hand.png", "wrench.png"]),
    ("Trial", ["trial.png"]),
)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _table(rows, head=None) -> str:
    out = ["<table>"]
    if head:
        out.append("<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(_fmt(c))}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _summary_tables(summary: dict, metrics: dict) -> list:
    """The summary, the time per stage and the reconstruction metrics, as HTML."""
    keys = ("touches_used", "touch_budget", "grasp_contacts", "trusted", "held",
            "touches_to_hold", "trials", "covered", "sufficient", "epsilon", "error2",
            "chamfer_before_m", "chamfer_after_m", "near_chamfer_before_m",
            "near_chamfer_after_m", "contact_uncertainty_m")
    parts = [_table([(k, summary.get(k)) for k in keys], ["metric", "value"])]
    tm = summary.get("timings_s", {})
    share = summary.get("time_share", {})
    parts.append("<h3>Time per stage</h3>")
    parts.append(_table([(k[:-2], tm.get(k), share.get(k[:-2])) for k in tm
                         if k != "wall_s"] + [("wall", tm.get("wall_s"), 1.0)],
                        ["stage", "seconds", "share"]))
    if metrics:
        rows = []
        for name in ("before_touch", "after_touch", "near_contacts_before",
                     "near_contacts_after"):
            m = metrics.get(name)
            if m:
                rows.append((name, m.get("chamfer_m"), m.get("fscore_1pct"),
                             m.get("fscore_2pct")))
        parts.append("<h3>Reconstruction against the true mesh</h3>")
        parts.append(_table(rows, ["model", "Chamfer (m)", "F@1%", "F@2%"]))
    return parts


def _section_table(title: str, touches: list, plans: list, trials: list) -> list:
    """The table that goes with a section's figures (touches, plan rounds, trials)."""
    if title == "Patch model before and after touch":
        return ["<h3>Touches</h3>",
                _table([(t.get("index"), t.get("reason"), t.get("hit"), t.get("rule"),
                         t.get("consistent"),
                         [round(x, 4) for x in t["point"]] if t.get("point") else None)
                        for t in touches],
                       ["#", "why", "hit", "rule", "in the cones", "point (m)"])]
    if title == "Behaviour trace":
        return [_table([(k, p.get("goal"), p.get("sufficient"), p.get("error2"),
                         p.get("epsilon"), p.get("restarts"),
                         [round(u * 1e3, 2) for u in p.get("uncertainty_m", [])])
                        for k, p in enumerate(plans)],
                       ["round", "goal", "sufficient", "E^2", "epsilon", "restarts",
                        "contact uncertainty (mm)"])]
    if title == "Trial":
        return [_table([(t.get("index"), t.get("sent", True), t.get("held"),
                         t.get("max_displacement_m"), t.get("max_rotation_deg"),
                         t.get("reason")) for t in trials],
                       ["trial", "sent", "held", "max displacement (m)",
                        "max rotation (deg)", "note"])]
    return []


def write_report(run_dir, summary: dict, metrics: dict, touches: list, plans: list,
                 trials: list, figures=()) -> Path:
    """Write ``run_dir/report.html`` atomically; returns its path.

    Parameters
    ----------
    summary : dict
        The run's summary metrics (``run.json``'s ``metrics``).
    metrics : dict
        Reconstruction metrics (before/after touch, near the contacts).
    touches : list of dict
        The touch log (``touches.jsonl`` entries).
    plans : list of dict
        Each planning round's summary.
    trials : list of dict
    """
    from graspsense.modeling.base.files import write_text

    run = Path(run_dir)
    fig_dir = run / "figures"
    obj = html.escape(str(summary.get("object")))
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>graspsense run {obj}</title>",
        "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;"
        "padding:2px 8px;font-size:13px;text-align:left}img{max-width:100%;"
        "border:1px solid #ddd;margin:4px 0}h2{margin-top:1.5em}</style></head><body>",
        f"<h1>graspsense: {obj}, seed {html.escape(str(summary.get('seed')))}, policy "
        f"{html.escape(str(summary.get('policy')))}</h1>",
        "<h2>Summary</h2>",
        *_summary_tables(summary, metrics),
    ]
    for title, names in _SECTIONS:
        imgs = [n for n in names if (fig_dir / n).exists()]
        if imgs:
            parts.append(f"<h2>{html.escape(title)}</h2>")
            parts += [f"<img src='figures/{n}' alt='{n}'>" for n in imgs]
            parts += _section_table(title, touches, plans, trials)
    parts.append("</body></html>")
    return write_text(run / "report.html", "\n".join(parts) + "\n")
