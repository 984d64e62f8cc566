"""planning.cli.bench: the bench command."""

import json

import pytest
from support import run


@pytest.mark.slow
def test_bench_planar_command(capsys, tmp_path):
    code, out, err = run(capsys, "bench", "planar", "--seeds", "1", "--time-limit", "20",
                         "--polygons", "0",
                         "--out", str(tmp_path / "b.json"), "--plot", str(tmp_path / "b.png"))
    assert code == 0
    d = json.loads(out)
    assert d == json.loads((tmp_path / "b.json").read_text())
    assert len(d["per_config"]) == 5 and "bench planar:" in err
    assert (tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"


def test_bench_novel_command_plans_on_the_objects_named(capsys):
    """Planning only (--no-trial), one seed, two objects in a comma list (the box spec's
    numbers stay with it), no catalogue: one row each, nothing sent, the summary over
    both."""
    code, out, err = run(capsys, "bench", "novel", "--objects", "box:0.08,0.05,0.04,cube",
                         "--seeds", "1", "--no-trial", "--no-catalogue", "--workers", "1")
    assert code == 0, err
    d = json.loads(out)
    assert d["objects"] == ["box:0.08,0.05,0.04", "cube"] and "catalogue_table" not in d
    assert [r["object"] for r in d["runs"]] == d["objects"]
    assert not any(r[m]["sent"] for r in d["runs"] for m in ("behaviours", "sampling"))
    assert d["novel"]["overall"]["runs"] == 2 and "bench novel [2/2]" in err


def test_bench_novel_refuses_unknown_touch_rules(capsys):
    code, _, err = run(capsys, "bench", "novel", "--objects", "cube", "--loop",
                       "--touch-rules", "local,exact", "--no-catalogue")
    assert code == 2
    assert "unknown touch rules 'exact' in --touch-rules; expected a comma list of " \
        "local, literal" in err


def test_bench_touch_refuses_unknown_touch_rules_before_any_run(capsys, tmp_path):
    code, _, err = run(capsys, "bench", "touch", "--objects", "cube", "--touch-rules",
                       "exact", "--runs", str(tmp_path / "bt"))
    assert code == 2 and "unknown touch rules 'exact' in --touch-rules" in err
    assert not (tmp_path / "bt").exists()


def test_bench_perception_refuses_bad_elevations_before_any_render(capsys):
    # 24 views cannot share evenly over 5 circles; 95 degrees is beyond the workcell's range
    code, _, err = run(capsys, "bench", "perception", "--objects", "cube",
                       "--elevation", "10,20,30,40,50")
    assert code == 2 and "24 views do not share evenly over 5 circles" in err
    code, _, err = run(capsys, "bench", "perception", "--elevation", "95")
    assert code == 2 and "--elevation must be degrees from" in err


def test_bench_perception_refuses_bad_paths_before_any_render(capsys):
    for paths in ("fixed,exact", "fixed,fixed", ","):
        code, _, err = run(capsys, "bench", "perception", "--objects", "cube", "--paths",
                           paths)
        assert code == 2 and "--paths: expected a comma list of distinct fixed, framed, " \
            "nbv" in err
    # 24 - 5 next-best views leave 19, which two circles cannot share
    code, _, err = run(capsys, "bench", "perception", "--objects", "cube", "--paths", "nbv",
                       "--nbv", "5", "--elevation", "20,50")
    assert code == 2 and "--nbv: 5 next-best views leave 19 of the 24 to share evenly " \
        "over 2 circle(s)" in err
    code, _, err = run(capsys, "bench", "perception", "--paths", "nbv", "--nbv", "24")
    assert code == 2 and "expected a whole number from 1 to 23, got '24'" in err


def test_bench_refold_command(capsys, tmp_path, monkeypatch):
    from pathlib import Path

    dataset = Path(__file__).resolve().parents[3] / "datasets" / "cube-12"
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "cube-12").symlink_to(dataset, target_is_directory=True)
    code, out, err = run(capsys, "bench", "refold", "--runs", str(tmp_path / "sweep"),
                         "--variants", "local;local:length=0.01")
    assert code == 0, err
    d = json.loads(out)
    assert d["runs"] == 1 and d["variants"] == ["local", "local:length=0.01"]
    assert "bench refold: 1 cube-12: local near" in err
    monkeypatch.chdir(tmp_path)  # no runs/bench_loop here
    code, _, err = run(capsys, "bench", "refold")
    assert code == 2 and err.count("\n") == 1 and "bench refold needs --runs" in err
    code, _, err = run(capsys, "bench", "refold", "--runs", str(tmp_path / "sweep"),
                       "--variants", "local:size=1")
    assert code == 2 and "'size=1' is not NAME=VALUE" in err


@pytest.mark.slow
def test_a_grasp_that_does_not_hold_says_the_phase_it_slipped_in():
    """``bench novel``'s trial on a bad hand-made grasp of the cube (two fingers on one
    face, the third on the adjacent face: no force closure): not held, and it names the
    phase it slipped in, the first whose worst motion went past the limits (that a trial
    held exactly when no phase's worst did is checked in tests/sim/test_trial.py; the
    phase's end alone had missed random:888's grasp at seed 1, which turned 18.1 degrees
    in the hold and settled at 13.6)."""
    from graspsense.planning.cli.bench import novel_trial
    from graspsense.sim.bench import HAND_GRASPS

    obj, _, p, n = next(g for g in HAND_GRASPS if g[0] == "cube" and g[1] == "bad")
    out = novel_trial(obj, p, n, None)
    assert out is not None and not out["held"]
    assert out["slipped_in"] in ("hold", "push +x", "push -x", "push +y", "push -y",
                                 "push +z", "push -z")
    assert out["max_displacement_m"] >= 0.02 or out["max_rotation_deg"] >= 15
