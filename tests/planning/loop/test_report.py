"""planning.loop.report: the run's HTML page."""

from graspsense.planning.loop.report import write_report


def _summary():
    return {"object": "cube<1>", "seed": 0, "policy": "task", "touches_used": 2,
            "touch_budget": 8, "held": True, "epsilon": 0.0712345,
            "timings_s": {"render_s": 3.0, "plan_s": 1.0, "wall_s": 4.0},
            "time_share": {"render": 0.75, "plan": 0.25}}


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
    assert "figures/trial.png" not in html and "<h2>Trial</h2>" not in html
    # text is escaped, numbers are short, the wall time has its shares
    assert "cube&lt;1&gt;" in html and "contact 1 &lt;uncertain&gt;" in html
    assert "0.07123" in html and "<td>render</td><td>3</td><td>0.75</td>" in html
    assert "0.5, 5" in html  # contact uncertainty in mm
    assert not list(tmp_path.glob(".*tmp*"))


def test_report_of_a_run_without_figures_or_metrics(tmp_path):
    html = write_report(tmp_path, _summary(), {}, [], [], []).read_text()
    assert "<h2>Summary</h2>" in html and "<img" not in html
