"""planning.loop.explore: the live loop end to end, the run directory, replay (and its
divergence on a tampered run), NeRF-style datasets, and interrupts."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import FAST_SETTINGS, LOOP_SETTINGS

from graspsense.perception.dataset.runs import RUN_FORMAT
from graspsense.planning.cli import main
from graspsense.planning.loop.agent import AgentConfig, Divergence
from graspsense.planning.loop.explore import recorded_agent, replay, run_name

pytestmark = pytest.mark.slow


def test_run_name():
    assert run_name("cube", 3) == "cube-3"
    assert run_name("box:0.1,0.06,0.04", 0) == "box-0.1-0.06-0.04-0"
    assert run_name("/data/meshes/part.obj", 1) == "part-1"


def _run(root, obj, seed, settings=LOOP_SETTINGS):
    from graspsense.planning.loop.sweep import run_key

    return Path(root) / "runs" / f"{run_name(obj, seed)}-task-" \
        f"{run_key(obj, seed, 'task', settings)}"


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    """A recorded run of the cube at seed 0 with the fast settings (3 views, one probe):
    for the tests of what replay reads, where the run's quality does not matter."""
    from graspsense.planning.loop.sweep import run_one

    root = tmp_path_factory.mktemp("fast")
    row = run_one("cube", 0, "task", str(root), FAST_SETTINGS)
    assert row["status"] == "done", row
    return _run(root, "cube", 0, FAST_SETTINGS)


def test_explore_holds_on_two_objects_and_writes_the_run(loop_runs):
    root, rows = loop_runs
    held = {r["object"] for r in rows if r["held"]}
    assert held == {"cube", "box:0.1,0.06,0.04"}, rows
    d = _run(root, "cube", 1)
    for f in ("run.json", "frames.json", "transforms.json", "touches.jsonl", "steps.jsonl",
              "plan.jsonl", "trial.json", "metrics.json", "report.html",
              "ground_truth/pose.json", "model/step_000.npz", "model/patches_vision.npz",
              "figures/contact_sheet.png", "figures/patches_touch.png", "figures/spectra.png",
              "figures/trace.png", "figures/contacts.png", "figures/wrench.png"):
        assert (d / f).exists(), f
    manifest = json.loads((d / "run.json").read_text())
    assert manifest["format"] == RUN_FORMAT and manifest["config"]["views"] == 8
    m = manifest["metrics"]
    assert m["object_extent_m"] == pytest.approx([0.06, 0.06, 0.06])  # the cube, 6 cm
    touches = [json.loads(x) for x in (d / "touches.jsonl").read_text().splitlines()]
    # every probe and every grasp contact, in order, each with why it was asked for
    assert len(touches) == m["touches_used"] + m["grasp_contacts"]
    assert all(t["reason"] for t in touches)
    assert [t["index"] for t in touches] == list(range(len(touches)))
    # one model per update: vision, then after each touch
    assert len(list((d / "model").glob("step_*.npz"))) == len(touches) + 1
    # the report shows figures that exist, by relative path, and every image and link
    # on it resolves inside the run (the 3-D view and the final model among them)
    html = (d / "report.html").read_text()
    for src in ("figures/contact_sheet.png", "figures/patches_touch.png"):
        assert f"src='{src}'" in html
    targets = re.findall(r"""(?:src|href)=['"]([^'"]+)['"]""", html)
    assert {"view.html", "model/patches_final.obj", "figures/trial.png"} <= set(targets)
    for t in targets:
        assert "://" not in t and (d / t).is_file(), t
    assert html.count("<figcaption>") == html.count("<img ")
    assert m["timings_s"]["wall_s"] > 0 and abs(sum(m["time_share"].values()) - 1) < 0.05
    assert m["chamfer_before_m"] is not None and m["near_chamfer_after_m"] is not None
    # the model's Chamfer after each probe: vision's first, then one per probe
    assert len(m["chamfer_by_probe_m"]) == m["touches_used"] + 1
    assert m["chamfer_by_probe_m"][0] == m["chamfer_before_m"]
    assert not list(Path(root, "runs").glob(".*"))  # nothing temporary left


def test_replay_reproduces_the_run(loop_runs, tmp_path):
    root, _ = loop_runs
    d = _run(root, "cube", 1)
    s = replay(d, out=tmp_path / "replayed")
    assert s["reproduced"]
    steps = (d / "steps.jsonl").read_text().splitlines()
    assert s["steps"] == len(steps)
    last_plan = [json.loads(x) for x in steps if '"kind": "plan"' in x][-1]
    np.testing.assert_allclose(s["plan_uv"], last_plan["uv"], atol=1e-9)
    # the replay wrote the same models as the run
    for k in (0, len(list((d / "model").glob("step_*.npz"))) - 1):
        a = np.load(d / "model" / f"step_{k:03d}.npz")
        b = np.load(tmp_path / "replayed" / "model" / f"step_{k:03d}.npz")
        np.testing.assert_allclose(a["triangles"], b["triangles"], atol=1e-12)
        np.testing.assert_allclose(a["F"], b["F"], atol=1e-12)


def test_a_run_recorded_before_the_contour_generators_replays_without_them(fast_run,
                                                                          tmp_path,
                                                                          monkeypatch):
    # The run's manifest says it was perceived with them (the default); a manifest without
    # the key is read as a run from before them, perceived again without them.
    import graspsense.planning.loop.explore as ex

    seen = []
    real = ex.RecordedWorld

    def spy(run, progress=None, contours=True):
        seen.append(contours)
        return real(run, progress, contours=contours)

    monkeypatch.setattr(ex, "RecordedWorld", spy)
    dst = tmp_path / "older"
    shutil.copytree(fast_run, dst)
    assert replay(dst, out=tmp_path / "now")["reproduced"]
    m = json.loads((dst / "run.json").read_text())
    assert m["config"]["agent"]["contours"] is True
    del m["config"]["agent"]["contours"]
    (dst / "run.json").write_text(json.dumps(m))
    replay(dst, out=tmp_path / "before")  # 3 views 120 degrees apart: no strips either way
    assert seen == [True, False]


def test_a_run_recorded_before_the_touch_floor_touches_above_its_trust():
    # the task policy's floor was the trust level before the two were apart: a manifest
    # without it replays with its own trust as the floor; the other missing settings
    # are what the loop did before them; a recorded value is kept as it is
    old = recorded_agent({"trust": 1e-3, "policy": "task"})
    assert old["touch_floor"] == 1e-3 and old["known_surface"] == 0.0
    assert old["touch_rules"] == "literal" and old["fallback"] is False
    assert old["trusted_first"] is False
    assert recorded_agent({"trust": 2.5e-3, "touch_floor": 1e-3})["touch_floor"] == 1e-3
    assert AgentConfig(**recorded_agent({"trust": 2e-3})).check().touch_floor == 2e-3


def _tampered(run, tmp_path, edit, which):
    """A copy of the recorded ``run`` with the last touch that ``which`` accepts edited;
    returns (the copy, that touch's index)."""
    dst = tmp_path / "tampered"
    shutil.copytree(run, dst)
    p = dst / "touches.jsonl"
    lines = [json.loads(x) for x in p.read_text().splitlines()]
    k = max(i for i, t in enumerate(lines) if which(t))
    edit(lines[k])
    p.write_text("".join(json.dumps(x) + "\n" for x in lines))
    return dst, k


def test_replay_of_a_tampered_touch_fails_at_that_touch(fast_run, tmp_path):
    def move(t):
        t["point"][2] += 0.002  # the datum of a touch, 2 mm off

    d, k = _tampered(fast_run, tmp_path, move, lambda t: t["hit"])  # a probe or a finger
    with pytest.raises(Divergence, match=rf"model step {k + 1} \(after touch {k}\)"):
        replay(d, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_replay_of_a_tampered_request_names_the_touch(fast_run, tmp_path, capsys):
    def turn(t):
        t["origin"][0] += 0.01  # the run "asked" for the touch from elsewhere

    d, k = _tampered(fast_run, tmp_path, turn, lambda t: not t["reason"].startswith("grasp"))
    code = None
    try:
        main(["replay", str(d), "--out", str(tmp_path / "out"), "--json"])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 1 and err.startswith(f"graspsense: replay diverges: touch {k}:")


def test_replay_of_a_nerf_dataset_runs_perception_and_modeling(loop_runs, tmp_path):
    root, _ = loop_runs
    src = _run(root, "box:0.1,0.06,0.04", 0)
    ds = tmp_path / "nerf"
    shutil.copytree(src / "frames", ds / "frames")
    shutil.copy(src / "transforms.json", ds / "transforms.json")
    shutil.copytree(src / "background", ds / "background")  # plates for silhouettes
    s = replay(ds, out=tmp_path / "out")
    assert s["frames"] == 8 and s["patches"] > 0 and s["vision_patches"] > 0
    for f in ("model/patches.npz", "model/force_model.npz", "replay.json",
              "figures/lines.png"):
        assert (tmp_path / "out" / f).exists(), f
    # without plates: no silhouettes, still lines and faces
    shutil.rmtree(ds / "background")
    s = replay(ds, out=tmp_path / "out2")
    assert any("silhouettes" in w for w in s["warnings"]) and s["hull_patches"] == 0


def test_replay_validation(tmp_path):
    with pytest.raises(ValueError, match="no run directory"):
        replay(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="neither a recorded run"):
        replay(tmp_path / "empty")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "steps.jsonl").write_text("")
    with pytest.raises(ValueError, match="cannot read run manifest file"):
        replay(bad)
    for manifest, match in ((["x"], "format None"), ({"format": "old"}, "format 'old'"),
                            ({"format": RUN_FORMAT}, "missing field 'kind'"),
                            ({"format": RUN_FORMAT, "kind": "render"}, "a render's manifest"),
                            ({"format": RUN_FORMAT, "kind": "explore"},
                             "missing the agent's configuration"),
                            ({"format": "graspsense-run-2"},
                             "missing the agent's configuration"),
                            ({"format": RUN_FORMAT, "kind": "explore", "object": "cube",
                              "seed": 0, "config": {"agent": {"speed": 1}}},
                             "bad agent configuration"),
                            ({"format": RUN_FORMAT, "kind": "explore", "seed": 0,
                              "config": {"agent": {}}}, "field 'object': expected a string"),
                            ({"format": RUN_FORMAT, "kind": "explore", "object": "cube",
                              "seed": 0, "config": {"agent": {}, "views": float("nan")}},
                             "config.views: expected a whole number")):
        (bad / "run.json").write_text(json.dumps(manifest))
        with pytest.raises(ValueError, match=match):
            replay(bad, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_explore_cli_errors_are_one_line(capsys, tmp_path):
    code = main(["explore", "--touches", "-1", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "--touches: expected a whole number from 0 to 1000, got '-1'" in err
    assert err.count("\n") == 1
    code = main(["explore", "--views", "2", "--out", str(tmp_path / "x")])
    assert code == 2 and "--views: expected a whole number from 3" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_interrupting_explore_leaves_no_run_directory(tmp_path):
    out = tmp_path / "runs" / "cube-0"
    exe = Path(sys.executable).with_name("graspsense")
    proc = subprocess.Popen([str(exe), "explore", "--out", str(out), "--views", "8",
                             "--size", "480x360"], stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    # wait until it is well inside the loop (rendering is done), then Ctrl-C
    t0 = time.time()
    while time.time() - t0 < 60 and not list(tmp_path.glob("runs/.cube-0.partial-*/frames")):
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert not out.exists()
    assert os.listdir(tmp_path / "runs") == []  # no partial directory either


def _edited(loop_runs, tmp_path, name, edit):
    """A copy of the cube-1 run with the file ``name`` edited (``edit`` takes and returns
    its text)."""
    root, _ = loop_runs
    dst = tmp_path / "edited"
    shutil.copytree(_run(root, "cube", 1), dst)
    (dst / name).write_text(edit((dst / name).read_text()))
    return dst


def _step_of_line(text, k, value):
    lines = text.splitlines()
    lines[k] = json.dumps(json.loads(lines[k]) | {"step": value})
    return "\n".join(lines) + "\n"


def _agent(change):
    def edit(text):
        d = json.loads(text)
        d["config"]["agent"].update(change)
        return json.dumps(d)
    return edit


@pytest.mark.parametrize("name, edit, match", [
    ("run.json", _agent({"fingers": 100}), r"config.agent: fingers: expected a whole number"),
    ("run.json", _agent({"task": "/etc/passwd"}), "config.agent.task: expected a path inside"),
    ("run.json", _agent({"task": "../../task.json"}), "leads out of it"),
    ("run.json", _agent({"task": "task.json"}), "the task file task.json is not in the run"),
    ("run.json", _agent({"touches": "8"}), "touches: expected a whole number, got str"),
    ("run.json", lambda t: "[" * 10000 + "]" * 10000, "nested 10000 deep"),
    ("steps.jsonl", lambda t: "[1, 2]\n" + t, "steps.jsonl:1: each step must be a JSON object"),
    ("steps.jsonl", lambda t: _step_of_line(t, 1, "1"), "steps.jsonl:2: expected step 1"),
    ("trial.json", lambda t: "[]", "expected an object with a 'trials' list"),
    ("trial.json", lambda t: json.dumps({"trials": [{"held": "yes"}]}),
     "trials[0].held: expected true or false"),
])
def test_replay_refuses_a_recorded_run_of_the_wrong_shape(loop_runs, tmp_path, capsys, name,
                                                          edit, match):
    """The fuzzing issue's cases: run.json and steps.jsonl of the wrong shape, and a task
    naming a file outside the run, are one line and exit 2, with nothing written."""
    d = _edited(loop_runs, tmp_path, name, edit)
    code = main(["replay", str(d), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and match in err, err
    assert not (tmp_path / "out").exists()


def test_a_signal_the_process_ignores_stays_ignored_during_a_run():
    """A sweep's run ignores Ctrl-C (its parent decides, and ends it with SIGTERM); the run's
    own handlers must not take the group's Ctrl-C back."""
    from graspsense.planning.loop.explore import _Interrupts

    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with _Interrupts():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_IGN, signal.SIG_DFL)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, old)
