"""planning.loop.sweep: the process pool and Ray give the rows of the runs one by one;
resumable; a failed run is recorded; the summary files and figures."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import LOOP_OBJECTS, LOOP_SETTINGS

from graspsense.planning.loop.sweep import ROW_KEYS, run_one, sweep

pytestmark = pytest.mark.slow

#: What must be equal run for run (timings are the machine's, not the run's).
SAME = ("name", "status", "held", "trusted", "touches_used", "touches_to_hold",
        "grasp_contacts", "epsilon", "chamfer_before_m", "chamfer_after_m",
        "near_chamfer_before_m", "near_chamfer_after_m")


def _same(rows_a, rows_b):
    a = sorted(({k: r[k] for k in SAME} for r in rows_a), key=lambda r: r["name"])
    b = sorted(({k: r[k] for k in SAME} for r in rows_b), key=lambda r: r["name"])
    assert a == b


def test_a_pool_of_two_workers_gives_the_runs_one_by_one(loop_runs, tmp_path):
    _, ref = loop_runs
    r = sweep(LOOP_OBJECTS, 2, ("task",), out=tmp_path / "pool", workers=2,
              settings=LOOP_SETTINGS)
    assert r["backend"] == "pool:2" and len(r["rows"]) == 4
    _same(r["rows"], ref)
    rows = list(csv.DictReader((tmp_path / "pool" / "summary.csv").open()))
    assert [k for k in rows[0]] == list(ROW_KEYS) and len(rows) == 4
    s = json.loads((tmp_path / "pool" / "summary.json").read_text())
    assert s["by_policy"]["task"]["runs"] == 4
    for f in ("success_vs_touches.png", "error_vs_touches.png"):
        assert (tmp_path / "pool" / "figures" / f).exists()
    # resumable: a second sweep finds every run finished and runs nothing again
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "pool" / "runs").glob("*/run.json")}
    t0 = time.perf_counter()
    again = sweep(LOOP_OBJECTS, 2, ("task",), out=tmp_path / "pool", workers=1,
                  settings=LOOP_SETTINGS)
    assert time.perf_counter() - t0 < 10
    _same(again["rows"], ref)
    assert before == {p: p.stat().st_mtime_ns for p in
                      (tmp_path / "pool" / "runs").glob("*/run.json")}


def test_ray_local_gives_the_runs_one_by_one(loop_runs, tmp_path):
    pytest.importorskip("ray")
    _, ref = loop_runs
    r = sweep(LOOP_OBJECTS, 2, ("task",), out=tmp_path / "ray", workers=2, ray="local",
              settings=LOOP_SETTINGS)
    assert r["backend"] == "ray:local"
    _same(r["rows"], ref)


def test_a_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # a mesh file that does not exist fails its run; the other run still happens
    rows = [run_one("missing.obj", 0, "task", str(tmp_path), LOOP_SETTINGS)]
    assert rows[0]["status"] == "failed" and "missing.obj" in rows[0]["error"]
    rec = json.loads((tmp_path / "failed" / "missing-0-task.json").read_text())
    assert rec["error"] == rows[0]["error"]
    r = sweep(["missing.obj"], 1, ("task",), out=tmp_path, workers=1, settings=LOOP_SETTINGS)
    assert r["rows"][0]["status"] == "failed" and r["by_policy"] == {}


@pytest.mark.parametrize("kw, match", [
    ({"objects": []}, "at least one object"),
    ({"seeds": 0}, "seeds must be"),
    ({"workers": 0}, "workers must be"),
    ({"policies": ("closest",)}, "unknown policy"),
])
def test_sweep_validation(kw, match, tmp_path):
    args = {"objects": ["cube"], "seeds": 1, "policies": ("task",), "workers": 1} | kw
    with pytest.raises(ValueError, match=match):
        sweep(args["objects"], args["seeds"], args["policies"], out=tmp_path,
              workers=args["workers"])


def test_interrupting_a_sweep_leaves_no_half_written_run(tmp_path):
    exe = Path(sys.executable).with_name("graspsense")
    out = tmp_path / "sw"
    proc = subprocess.Popen([str(exe), "sweep", "--objects", "cube", "--seeds", "2",
                             "--workers", "2", "--views", "8", "--size", "480x360",
                             "--out", str(out)], stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    t0 = time.time()
    while time.time() - t0 < 90 and not list(out.glob("runs/.*.partial-*/frames")):
        time.sleep(0.2)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    proc.communicate(timeout=90)
    assert proc.returncode != 0
    left = [p.name for p in (out / "runs").iterdir()] if (out / "runs").exists() else []
    assert not [n for n in left if n.startswith(".")], left
    for n in left:  # whatever finished is complete
        assert (out / "runs" / n / "run.json").exists()
