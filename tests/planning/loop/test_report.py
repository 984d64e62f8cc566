"""planning.loop.report: the run's HTML page and its headline."""

import re

from graspsense.planning.loop.report import CAPTIONS, STOP_REASONS, headline, write_report


def _summary(**kw):
    s = {"object": "cube<1>", "seed": 0, "policy": "task", "views": 12, "touches_used": 2,
         "touch_budget": 8, "trusted": True, "held": True, "stop_reason": "trusted",
         "sufficient": True, "epsilon": 0.0712345, "error2": 215.04,
         "chamfer_before_m": 0.0021844, "contact_uncertainty_m": [0.0005, 0.005],
         "timings_s": {"plan_s": 1.0, "render_s": 3.0, "wall_s": 4.0},
         "time_share": {"render": 0.75, "plan": 0.25}}
    s.update(kw)
    return s


def test_report_shows_what_exists_and_escapes_text(tmp_path):
    (tmp_path / "figures").mkdir()
    for f in ("contact_sheet.png", "trace.png", "patches_touch.png"):
        (tmp_path / "figures" / f).write_bytes(b"\x89PNG")
    touches = [{"index": 0, "reason": "task: contact 1 <uncertain>", "hit": True,
                "rule": "reposition", "consistent": True, "point": [0.01, 0.02, 0.03]}]
    plans = [{"goal": True, "sufficient": True, "error2": 1.5, "epsilon": 0.07,
              "restarts": 0, "uncertainty_m": [0.0005, 0.005]}]
    trials = [{"index": 0, "held": True, "max_displacement_m": 0.001,
               "max_rotation_deg": 0.5}]
    metrics = {"before_touch": {"chamfer_m": 0.002, "fscore_1pct": 0.5, "fscore_2pct": 0.9}}
    p = write_report(tmp_path, _summary(), metrics, touches, plans, trials)
    html = p.read_text()
    assert p.name == "report.html" and html.startswith("<!doctype html>")
    # figures by relative path, only those that exist (no trial figure: no section)
    assert "src='figures/contact_sheet.png'" in html and "src='figures/trace.png'" in html
    assert "figures/trial.png" not in html and "The physics trial" not in html
    # text is escaped; lengths in mm as the CLI prints them (2.1844 mm -> "2.18 mm"),
    # time shares in per cent and stages in the CLI's order (render before plan)
    assert "cube&lt;1&gt;" in html and "contact 1 &lt;uncertain&gt;" in html
    assert "<td>Chamfer before touch</td><td>2.18 mm</td>" in html
    assert "<td>0.5 mm, 5.00 mm</td>" not in html and "0.50 mm, 5.00 mm" in html
    assert "<td>render</td><td>3.00</td><td>75%</td>" in html
    assert html.index("<td>render</td>") < html.index("<td>plan</td>")
    assert "chamfer_before_m" not in html and "touches_used" not in html  # no raw keys
    assert "<td>10, 20, 30</td>" in html  # the touch's point in mm
    assert not list(tmp_path.glob(".*tmp*"))


def test_every_figure_has_a_caption_as_its_alt_text(tmp_path):
    (tmp_path / "figures").mkdir()
    names = [n for _, figs in CAPTIONS for n, _ in figs]
    for n in names:
        (tmp_path / "figures" / n).write_bytes(b"\x89PNG")
    html = write_report(tmp_path, _summary(), {}, [], [], []).read_text()
    imgs = re.findall(r"<figure><img src='figures/([^']+)' alt='([^']*)'>"
                      r"<figcaption>([^<]*)</figcaption>", html)
    assert [i[0] for i in imgs] == names
    assert all(alt == cap and len(cap) > 30 for _, alt, cap in imgs)


def test_report_of_a_run_without_figures_or_metrics(tmp_path):
    html = write_report(tmp_path, _summary(), {}, [], [], []).read_text()
    assert "<h2>Summary</h2>" in html and "<img" not in html
    assert "<dt>epsilon</dt>" in html and "<dt>error (E²)</dt>" in html  # the glossary


def test_headline_of_a_trusted_run_that_held():
    s = headline(_summary(), [{"held": True, "sent": True}])
    assert s.startswith("graspsense looked at cube<1> from 12 camera views")
    assert "touched it 2 times of a budget of 8, with the task policy" in s
    assert STOP_REASONS["trusted"] in s and "(epsilon 0.071)" in s
    assert s.endswith("In the physics trial it held (trial 1 of 1).")


def test_headline_says_the_budget_ran_out_and_the_grasp_went_anyway():
    s = headline(_summary(trusted=False, stop_reason="budget", touches_used=8, held=True),
                 [{"held": False}, {"held": True}])
    assert "the probe budget ran out before the plan was trusted, so the grasp was " \
           "executed on an untrusted plan" in s
    assert "it held (trial 2 of 2)" in s


def test_headline_of_a_run_that_sent_no_grasp():
    s = headline(_summary(touches_used=0, stop_reason="no_target", held=False,
                          sufficient=False, trusted=False),
                 [{"held": False, "sent": False,
                   "reason": "no reachable sufficient grasp on the model"}])
    assert "It did not touch it (budget 8)." in s and "nowhere left to touch" in s
    assert "No grasp was sent to the hand: no reachable sufficient grasp on the model." in s
    assert "held" not in s.replace("the hand", "")


def test_headline_of_a_grasp_that_slipped_in_both_trials():
    s = headline(_summary(held=False, stop_reason="budget"),
                 [{"held": False}, {"held": False}])
    assert s.endswith("It did not hold in 2 physics trials.")


def test_headline_of_a_fallback_grasp_that_was_not_sufficient_on_the_model():
    s = headline(_summary(held=True, sufficient=False, trusted=False, stop_reason="budget"),
                 [{"held": True, "sent": True, "goal": False}])
    assert "No grasp the hand closes on was covered and sufficient on the model; the one " \
           "sent was the planner's best that it closes on." in s
    assert s.endswith("In the physics trial it held (trial 1 of 1).")


def test_headline_says_a_trial_was_planned_on_the_known_surface():
    planned = {"held": True, "sent": True,
               "planned": "trial 0 on the surface known within 8 mm"}
    s = headline(_summary(held=True), [planned])
    assert "Before its trial the grasp was planned again with every contact where the " \
           "model knew the surface within a fingertip's radius." in s
    assert "planned again" not in headline(_summary(held=True),
                                           [{"held": True, "planned": "after touch 1"}])
    first = {"held": True, "sent": True, "planned": "on the surface trusted within 2.5 mm"}
    s = headline(_summary(held=True), [first])
    assert "Before any touch, the first plan was planned again with every contact where " \
           "the model was within the trust level; that plan was trusted." in s
    assert "fingertip's radius" not in s
