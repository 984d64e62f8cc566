"""planning.cli.view: ``graspsense view RUN`` writes the run's interactive page (headless:
no window), and refuses what it cannot write."""

import json

from support import run, view_run


def test_view_writes_the_page_into_the_run(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)  # headless: the page, never a window
    r = view_run(tmp_path)
    code, out, _ = run(capsys, "view", str(r), "--json")
    d = json.loads(out)
    assert code == 0 and d == {"page": str(r / "view.html"), "step": 3, "steps": 4,
                               "patches": 2, "probes": 1, "contacts": 1, "truth": True,
                               "window": False}
    assert (r / "view.html").read_text().startswith("<!doctype html>")
    code, out, _ = run(capsys, "view", str(r), "--step", "0", "--out", str(tmp_path / "a.html"))
    assert code == 0 and "step 0 of 3" in out and f"interactive page: {tmp_path / 'a.html'}" in out


def test_view_refuses_by_name(capsys, tmp_path):
    r = view_run(tmp_path)
    for argv, msg in ((["--out", str(tmp_path / "v.txt")], "--out must name an .html file"),
                      (["--step", "9"], "--step must be 0 to 3"),
                      (["--step", "-1"], "--step: expected a whole number from 0")):
        code, _, err = run(capsys, "view", str(r), *argv)
        assert code == 2 and msg in err and err.count("\n") == 1, err
    (tmp_path / "d.html").mkdir()
    code, _, err = run(capsys, "view", str(r), "--out", str(tmp_path / "d.html"))
    assert code == 2 and "is a folder" in err
    code, _, err = run(capsys, "view", str(tmp_path / "none"))
    assert code == 2 and "no run directory" in err
