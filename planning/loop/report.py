"""``report.html``: one page per run that tells what happened, viewable offline (figures
by relative path, no scripts, no network).

The page opens with :func:`headline`, the run in one paragraph: what was seen, where it
touched and why, the grasp, whether the plan was trusted and whether it held, and why the
loop stopped. Then the summary in the CLI's names and units (millimetres, per cent), the
time per stage in the CLI's order, a glossary of the planner's terms, and each figure
with a caption saying what to look at, beside its table (touches, planning rounds,
trials). It links the run's interactive 3-D view (``view.html``) and its data files.
"""

from __future__ import annotations

import html
from pathlib import Path

__all__ = ["write_report", "headline", "STOP_REASONS", "CAPTIONS", "GLOSSARY"]

#: why touching ended (``ExploreResult.stop_reason``), as the report says it
STOP_REASONS = {
    "trusted": "the plan was trusted: every contact lies where the model is certain to "
               "within the trust level",
    "budget": "the probe budget ran out before the plan was trusted, so the grasp was "
              "executed on an untrusted plan",
    "no_target": "the touch policy had nowhere left to touch, so the grasp was executed "
                 "on an untrusted plan",
    "budget_spent": "the whole probe budget was spent, as this run asked (touch_all: the "
                    "model after a set number of touches, whatever the plan)",
}

#: the figures in page order: (section, [(file, caption), ...])
CAPTIONS = (
    ("What the camera saw", [
        ("contact_sheet.png", "Every camera view of the run in order, and the camera path "
                              "seen from above (m), each camera's view direction drawn "
                              "in red."),
    ]),
    ("Perception", [
        ("lines.png", "Line segments found in one frame: the raw material of the 3-D edges."),
        ("matches.png", "Segments matched between two neighbouring views along epipolar "
                        "lines; each colour is one match."),
        ("lines3d.png", "The 3-D lines triangulated from the matches, coloured by label: "
                        "crease (an edge of the object), marking (paint on a face) or "
                        "extremal (a silhouette's generator)."),
        ("patches.png", "The patch model perception built, coloured by prism height: "
                        "planar faces from the lines are thin, hull triangles thicker."),
    ]),
    ("The model before and after touch", [
        ("patches_touch.png", "Left before touch (vision, its holes closed from the hull), "
                              "right after every touch and grasp contact, on one colour "
                              "scale: each patch's prism height, the model's own "
                              "uncertainty (mm). Probe touches are red, grasp contacts "
                              "blue; look for the colour darkening around them, and "
                              "nowhere else."),
    ]),
    ("Force model", [
        ("spectra.png", "The force model's Fourier coefficients, log10 |F_mn| summed over "
                        "the wrench channels, from vision (left) and after the last touch "
                        "(right): the wrenches a contact can transmit as a series over the "
                        "surface coordinates (u, v)."),
    ]),
    ("Planning", [
        ("trace.png", "The behaviour trace: the task error E² after each transition of "
                      "the behaviours, planning rounds (after each touch or trial) "
                      "separated by grey lines."),
    ]),
    ("The grasp", [
        ("contacts.png", "The planned contacts on the model (axes in mm), each with its "
                         "inward normal and the path the behaviours moved it along."),
        ("hand.png", "The hand at the planned palm pose: the palm's disc and each "
                     "finger's links from its inverse kinematics, reaching its contact."),
        ("wrench.png", "Along each task direction, what the task asks (grey) against what "
                       "the contacts' wrenches reach per unit normal force (blue): the "
                       "grasp covers the task where every blue bar reaches past the grey "
                       "one, on both sides."),
    ]),
    ("The physics trial", [
        ("trial.png", "How far the object moved (top, mm) and turned (bottom, degrees) in "
                      "the hand through the trial's phases: hold, then pushes along +-x, "
                      "+-y and +-z. The dashed lines are the limits past which it "
                      "slipped."),
    ]),
)

#: the planner's words, one line each
GLOSSARY = (
    ("prism height", "the model's uncertainty at a patch: the true surface lies within "
                     "this distance of the patch, along its normal"),
    ("trusted", "the planned grasp is sufficient and reachable on the model, and the "
                "prism height under every contact is at most the trust level (--trust-mm)"),
    ("sufficient", "the contacts can squeeze with positive forces and, together, resist "
                   "every wrench the task names"),
    ("error (E²)", "the summed squared mismatch between the task's extent along each task "
                   "direction and the contacts' wrenches there; extra reach counts too, so "
                   "a strong grasp on a unit task can have a large error while covering "
                   "all of it (the uncovered part is the residual)"),
    ("epsilon", "the Ferrari-Canny quality: the largest wrench, in any direction, that the "
                "grasp resists with unit total normal force (larger is better)"),
    ("Chamfer", "the mean distance between the model's surface and the true one (mm), "
                "both ways"),
    ("F@1%, F@2%", "the share of surface points within 1% or 2% of the object's "
                   "diagonal of the other surface (1 is perfect)"),
)

_STOP_SHORT = {"trusted": "the plan was trusted", "budget": "the probe budget ran out",
               "no_target": "nowhere left to touch", "budget_spent": "the whole budget, as asked"}

#: the CLI's stage order
_STAGES = ("render", "sense", "model", "plan", "touch", "update", "trial", "report")


def _mm(x) -> str:
    return "-" if x is None else f"{x * 1e3:.2f} mm"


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


def headline(summary: dict, trials=()) -> str:
    """The run in a few plain sentences (text, not HTML): what was seen, the touches and
    why, the grasp, trust, the trial, and why the loop stopped."""
    s = summary
    parts = [f"graspsense looked at {s.get('object')} from {s.get('views', '?')} camera "
             f"views and built a model of it."]
    used, budget = s.get("touches_used") or 0, s.get("touch_budget")
    if used:
        parts.append(f"It touched it {used} time{'s' if used != 1 else ''} of a budget of "
                     f"{budget}, with the {s.get('policy')} policy"
                     + (" (where the planned contacts were least certain)."
                        if s.get("policy") == "task" else "."))
    else:
        parts.append(f"It did not touch it (budget {budget}).")
    why = STOP_REASONS.get(s.get("stop_reason") or "")
    if why:
        parts.append(f"Touching stopped because {why}.")
    elif s.get("trusted") is not None:
        parts.append(f"The plan was {'trusted' if s.get('trusted') else 'not trusted'}.")
    sent = [t for t in trials if t.get("sent", True)]
    if s.get("sufficient"):
        eps = s.get("epsilon")
        parts.append("The grasp is sufficient on the model"
                     + (f" (epsilon {eps:.3f})." if isinstance(eps, float) else "."))
    elif not sent:
        parts.append("The planner found no reachable sufficient grasp on the model.")
    else:
        parts.append("No grasp the hand closes on was covered and sufficient on the model; "
                     "the one sent was the planner's best that it closes on.")
    if any("surface trusted" in str(t.get("planned", "")) for t in sent):
        parts.append("Before any touch, the first plan was planned again with every contact "
                     "where the model was within the trust level; that plan was trusted.")
    if any("surface known" in str(t.get("planned", "")) for t in sent):
        parts.append("Before its trial the grasp was planned again with every contact where "
                     "the model knew the surface within a fingertip's radius.")
    if not sent and trials:
        note = trials[0].get("reason")
        parts.append("No grasp was sent to the hand" + (f": {note}." if note else "."))
    elif s.get("held"):
        k = next((i for i, t in enumerate(trials) if t.get("held")), len(trials) - 1)
        parts.append(f"In the physics trial it held (trial {k + 1} of {len(trials)})."
                     if trials else "In the physics trial it held.")
    elif trials:
        parts.append(f"It did not hold in {len(sent)} physics trial"
                     f"{'s' if len(sent) != 1 else ''}.")
    return " ".join(parts)


def _summary_rows(s: dict) -> list:
    eps = s.get("epsilon")
    return [
        ("object", s.get("object")), ("seed", s.get("seed")), ("touch policy", s.get("policy")),
        ("camera views", s.get("views")),
        ("probe touches", f"{s.get('touches_used')} of {s.get('touch_budget')}"),
        ("grasp contacts integrated", s.get("grasp_contacts")),
        ("plan trusted", s.get("trusted")),
        ("why touching stopped", _STOP_SHORT.get(s.get("stop_reason") or "", "-")),
        ("grasp covered", s.get("covered")), ("grasp sufficient", s.get("sufficient")),
        ("epsilon", None if eps is None else round(eps, 4)),
        ("error E²", None if s.get("error2") is None else round(s["error2"], 1)),
        ("prism height at the contacts",
         ", ".join(_mm(u) for u in s.get("contact_uncertainty_m") or []) or "-"),
        ("held in the trial", s.get("held")), ("trials", s.get("trials")),
        ("probe touches before the hold", s.get("touches_to_hold")),
        ("Chamfer before touch", _mm(s.get("chamfer_before_m"))),
        ("Chamfer after touch", _mm(s.get("chamfer_after_m"))),
        ("Chamfer near the contacts, before", _mm(s.get("near_chamfer_before_m"))),
        ("Chamfer near the contacts, after", _mm(s.get("near_chamfer_after_m"))),
    ]


def _time_rows(s: dict) -> list:
    tm, share = s.get("timings_s", {}), s.get("time_share", {})
    rows = [(k, f"{tm[k + '_s']:.2f}", f"{share.get(k, 0.0) * 100:.0f}%")
            for k in _STAGES if k + "_s" in tm]
    if "wall_s" in tm:
        rows.append(("wall", f"{tm['wall_s']:.2f}", "100%"))
    return rows


def _metric_rows(metrics: dict) -> list:
    names = (("before_touch", "whole model, before touch"),
             ("after_touch", "whole model, after touch"),
             ("near_contacts_before", "near the contacts, before"),
             ("near_contacts_after", "near the contacts, after"))
    return [(label, _mm(m.get("chamfer_m")), m.get("fscore_1pct"), m.get("fscore_2pct"))
            for key, label in names if (m := metrics.get(key))]


def _section_table(title: str, touches: list, plans: list, trials: list) -> list:
    """The table that goes with a section's figures (touches, plan rounds, trials)."""
    if title == "The model before and after touch" and touches:
        return ["<h3>Touches</h3>",
                _table([(t.get("index"), t.get("reason"), t.get("hit"), t.get("rule"),
                         t.get("consistent"),
                         [round(x * 1e3, 1) for x in t["point"]] if t.get("point") else None)
                        for t in touches],
                       ["#", "why", "hit", "rule", "in the visual cones", "point (mm)"])]
    if title == "Planning" and plans:
        return ["<h3>Planning rounds</h3>",
                _table([(k, p.get("goal"), p.get("sufficient"), p.get("error2"),
                         p.get("epsilon"), p.get("restarts"),
                         [round(u * 1e3, 2) for u in p.get("uncertainty_m", [])])
                        for k, p in enumerate(plans)],
                       ["round", "goal", "sufficient", "error E²", "epsilon", "restarts",
                        "prism height at the contacts (mm)"])]
    if title == "The physics trial" and trials:
        return [_table([(t.get("index", k) + 1, t.get("sent", True), t.get("held"),
                         _mm(t.get("max_displacement_m")), t.get("max_rotation_deg"),
                         t.get("reason")) for k, t in enumerate(trials)],
                       ["trial", "sent", "held", "largest displacement",
                        "largest rotation (deg)", "note"])]
    return []


_STYLE = ("body{font-family:sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;"
          "color:#222;line-height:1.4}p.lead{font-size:17px;background:#f4f6fa;padding:"
          "0.8em 1em;border-left:4px solid #4a6fa5}table{border-collapse:collapse;margin:"
          "0.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;font-size:13px;text-align:"
          "left}figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}figcaption{"
          "font-size:14px;color:#444;margin-top:4px}h2{margin-top:1.6em;border-bottom:1px "
          "solid #ddd}dl{font-size:14px}dt{font-weight:bold;float:left;clear:left;width:9em}"
          "dd{margin-left:10em;margin-bottom:4px}.cols{display:flex;gap:2em;flex-wrap:wrap}")


def _links(run: Path) -> str:
    files = [("view.html", "the model in 3-D (interactive)"),
             ("model/patches_final.obj", "the final model (OBJ)"),
             ("run.json", "the run's manifest"), ("touches.jsonl", "every touch"),
             ("plan.jsonl", "the behaviour traces"), ("metrics.json", "all metrics")]
    items = [f"<li><a href='{f}'>{html.escape(f)}</a>: {html.escape(what)}</li>"
             for f, what in files if (run / f).exists()]
    return "<ul>" + "".join(items) + "</ul>" if items else ""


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
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>graspsense run {obj}</title><style>{_STYLE}</style></head><body>",
        f"<h1>graspsense: {obj}, seed {html.escape(str(summary.get('seed')))}, policy "
        f"{html.escape(str(summary.get('policy')))}</h1>",
        f"<p class='lead'>{html.escape(headline(summary, trials))}</p>",
        _links(run),
        "<h2>Summary</h2><div class='cols'><div>",
        _table(_summary_rows(summary)),
        "</div><div><h3>Time per stage</h3>",
        _table(_time_rows(summary), ["stage", "seconds", "share"]),
    ]
    if metrics:
        parts += ["<h3>Reconstruction against the true mesh</h3>",
                  _table(_metric_rows(metrics), ["model", "Chamfer", "F@1%", "F@2%"])]
    parts.append("</div></div><h3>Words</h3><dl>" + "".join(
        f"<dt>{html.escape(w)}</dt><dd>{html.escape(d)}</dd>" for w, d in GLOSSARY) + "</dl>")
    for title, figs in CAPTIONS:
        shown = [(n, c) for n, c in figs if (fig_dir / n).exists()]
        if shown:
            parts.append(f"<h2>{html.escape(title)}</h2>")
            parts += [f"<figure><img src='figures/{n}' alt='{html.escape(c)}'>"
                      f"<figcaption>{html.escape(c)}</figcaption></figure>" for n, c in shown]
            parts += _section_table(title, touches, plans, trials)
    parts.append("</body></html>")
    return write_text(run / "report.html", "\n".join(parts) + "\n")
