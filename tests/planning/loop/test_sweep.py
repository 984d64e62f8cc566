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
from support import FAST_SETTINGS, LOOP_OBJECTS, LOOP_SETTINGS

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


@pytest.fixture(scope="module")
def fast_runs(tmp_path_factory):
    """The reference the parallel sweeps must reproduce: LOOP_OBJECTS at seed 0 with the
    fast settings, run one by one in this process (the sweeps' bookkeeping is under test
    here, not the runs' quality: tests/planning/loop/test_explore.py has that)."""
    root = tmp_path_factory.mktemp("one_by_one")
    return [run_one(o, 0, "task", str(root), FAST_SETTINGS) for o in LOOP_OBJECTS]


def test_a_pool_of_two_workers_gives_the_runs_one_by_one(fast_runs, tmp_path):
    r = sweep(LOOP_OBJECTS, 1, ("task",), out=tmp_path / "pool", workers=2,
              settings=FAST_SETTINGS)
    assert r["backend"] == "pool:2" and len(r["rows"]) == 2
    _same(r["rows"], fast_runs)
    rows = list(csv.DictReader((tmp_path / "pool" / "summary.csv").open()))
    assert [k for k in rows[0]] == list(ROW_KEYS) and len(rows) == 2
    s = json.loads((tmp_path / "pool" / "summary.json").read_text())
    assert s["by_policy"]["task"]["runs"] == 2
    for f in ("success_vs_touches.png", "error_vs_touches.png"):
        assert (tmp_path / "pool" / "figures" / f).exists()
    # resumable: a second sweep finds every run finished and runs nothing again
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "pool" / "runs").glob("*/run.json")}
    t0 = time.perf_counter()
    again = sweep(LOOP_OBJECTS, 1, ("task",), out=tmp_path / "pool", workers=1,
                  settings=FAST_SETTINGS)
    assert time.perf_counter() - t0 < 10
    _same(again["rows"], fast_runs)
    assert before == {p: p.stat().st_mtime_ns for p in
                      (tmp_path / "pool" / "runs").glob("*/run.json")}


def test_ray_local_gives_the_runs_one_by_one(fast_runs, tmp_path):
    pytest.importorskip("ray")
    r = sweep(LOOP_OBJECTS, 1, ("task",), out=tmp_path / "ray", workers=2, ray="local",
              settings=FAST_SETTINGS)
    assert r["backend"] == "ray:local" and len(r["rows"]) == 2
    _same(r["rows"], fast_runs)


def test_a_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # a mesh file that does not exist fails its run; the other run still happens
    rows = [run_one("missing.obj", 0, "task", str(tmp_path), LOOP_SETTINGS)]
    assert rows[0]["status"] == "failed" and "missing.obj" in rows[0]["error"]
    (rec_path,) = (tmp_path / "failed").glob("missing-0-task-*.json")
    rec = json.loads(rec_path.read_text())
    assert rec["error"] == rows[0]["error"] and rec_path.stem == rows[0]["name"]
    r = sweep(["missing.obj"], 1, ("task",), out=tmp_path / "sw", workers=1,
              settings=LOOP_SETTINGS)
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
    # four runs on two workers: when the first two are under way, two more wait, so the
    # Ctrl-C falls inside the sweep. The sweep gets Ctrl-C's default handling whatever
    # this suite inherited: a suite started in the background by a shell has SIGINT
    # ignored, a Python started so never raises KeyboardInterrupt, and the sweep would
    # finish its runs as if nothing had happened
    proc = subprocess.Popen([str(exe), "sweep", "--objects", "cube", "--seeds", "4",
                             "--workers", "2", "--views", "8", "--size", "480x360",
                             "--out", str(out)], stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while time.time() - t0 < 90 and not list(out.glob("runs/.*.partial-*/frames")):
        time.sleep(0.2)
    seen = bool(list(out.glob("runs/.*.partial-*/frames")))
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    _, err = proc.communicate(timeout=90)
    assert seen, f"no run was under way within 90 s: {err[-500:]}"
    assert proc.returncode != 0, err[-500:]
    left = [p.name for p in (out / "runs").iterdir()] if (out / "runs").exists() else []
    assert not [n for n in left if n.startswith(".")], left
    for n in left:  # whatever finished is complete
        assert (out / "runs" / n / "run.json").exists()


def _tetrahedron(path, size):
    path.write_text(f"v 0 0 0\nv {size} 0 0\nv 0 {size} 0\nv 0 0 {size}\n"
                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    return str(path)


def test_meshes_pybullet_cannot_take_fail_their_runs_and_the_others_complete(tmp_path):
    """A single-triangle mesh and a 0.1 mm one (each crashed pybullet before meshes were
    checked) are failed runs in failed/, named with their errors; the cube beside them
    finishes."""
    one = tmp_path / "one.obj"
    one.write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nf 1 2 3\n")
    tiny = _tetrahedron(tmp_path / "tiny.obj", 1e-4)
    r = sweep([str(one), tiny, "cube"], 1, ("task",), out=tmp_path / "sw", workers=2,
              settings=FAST_SETTINGS)
    by = {row["object"]: row for row in r["rows"]}
    assert by[str(one)]["status"] == "failed" and "no usable triangles" in by[str(one)]["error"]
    assert by[tiny]["status"] == "failed" and "largest extent 0.0001 m" in by[tiny]["error"]
    assert by["cube"]["status"] == "done"
    assert sorted(p.stem for p in (tmp_path / "sw" / "failed").glob("*.json")) == sorted(
        [by[str(one)]["name"], by[tiny]["name"]])


def test_a_run_whose_process_dies_is_failed_and_the_sweep_goes_on(tmp_path):
    """The guard: the first run's process is killed outright mid-run (as a crash inside
    pybullet would end it); that run is recorded failed naming the signal, the second
    one finishes, and the killed run's partial folder goes with the next build."""
    import threading

    from graspsense.modeling.base.outdirs import PARTIAL_MARKER

    out = tmp_path / "sw"
    killed = []

    def kill_first():
        t0 = time.time()
        while time.time() - t0 < 120 and not killed:
            for m in out.glob("runs/.cube-0-*.partial-*/" + PARTIAL_MARKER):
                pid = json.loads(m.read_text())["pid"]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.05)

    th = threading.Thread(target=kill_first)
    th.start()
    r = sweep(["cube"], 2, ("task",), out=out, workers=1, settings=FAST_SETTINGS)
    th.join()
    assert killed
    rows = {row["seed"]: row for row in r["rows"]}
    assert rows[0]["status"] == "failed" and "SIGKILL" in rows[0]["error"]
    assert "on cube" in rows[0]["error"] and rows[1]["status"] == "done"
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]


def test_runs_are_keyed_by_their_settings_and_object_not_their_name(tmp_path):
    """Another file called cube.obj is not the catalogue cube; a changed setting is a new
    run; a finished run whose run.json is damaged is recorded failed, not a crash."""
    from graspsense.planning.loop.sweep import run_key

    mesh = tmp_path / "cube.obj"
    from graspsense.modeling.base.files import write_obj
    from graspsense.sim.objects import make_object

    write_obj(mesh, make_object("box:0.05,0.04,0.03").triangles)
    keys = {run_key("cube", 0, "task", LOOP_SETTINGS), run_key(str(mesh), 0, "task",
                                                              LOOP_SETTINGS),
            run_key("cube", 0, "task", LOOP_SETTINGS | {"touches": 4}),
            run_key("cube", 1, "task", LOOP_SETTINGS), run_key("cube", 0, "random",
                                                              LOOP_SETTINGS)}
    assert len(keys) == 5
    assert run_key("cube", 0, "task", dict(LOOP_SETTINGS)) == run_key(
        "cube", 0, "task", dict(reversed(list(LOOP_SETTINGS.items()))))
    # other code is another run: a sweep of it in the same folder does not count the
    # first code's runs as its own
    import graspsense.planning.loop.sweep as sw

    before = run_key("cube", 0, "task", LOOP_SETTINGS)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sw, "_code", lambda: "0123456789ab")
        assert run_key("cube", 0, "task", LOOP_SETTINGS) != before
    assert run_key("cube", 0, "task", LOOP_SETTINGS) == before
    # a finished run (as a sweep would have left it) whose run.json is since damaged
    from graspsense.planning.loop.sweep import _name, _sweep_root

    run = _sweep_root(tmp_path / "sw") / "runs" / _name("cube", 0, "task", FAST_SETTINGS)
    run.mkdir(parents=True)
    (run / "run.json").write_text("{damaged")
    r = sweep(["cube"], 1, ("task",), out=tmp_path / "sw", workers=1, settings=FAST_SETTINGS)
    assert r["rows"][0]["status"] == "failed"
    assert "the finished run is damaged" in r["rows"][0]["error"]
    assert (run / "run.json").read_text() == "{damaged"  # recorded, not removed


def test_a_sweep_refuses_a_folder_that_is_not_a_sweep(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.txt").write_text("keep")
    with pytest.raises(ValueError, match="folder with other files in it"):
        sweep(["cube"], 1, ("task",), out=tmp_path / "mine", workers=1)
    assert os.listdir(tmp_path / "mine") == ["thesis.txt"]
