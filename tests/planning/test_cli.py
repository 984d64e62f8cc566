"""planning.cli: every command end to end, JSON shapes, and one-line usage errors."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from graspsense.planning.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_force_model_json_and_plot(capsys, tmp_path):
    png = tmp_path / "fm.png"
    code, out, _ = run(capsys, "force-model", "--shape", "square", "--samples", "64",
                       "--harmonics", "4", "--json", "--plot", str(png))
    assert code == 0
    d = json.loads(out)
    assert d["channels"] == ["fx", "fy", "mz"] and d["length"] == 8.0
    assert len(d["A"]) == 5 and len(d["A"][0]) == 3 and d["harmonics"] == 4
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_force_model_table_for_friction(capsys):
    code, out, _ = run(capsys, "force-model", "--shape", "ngon:5", "--contact", "friction",
                       "--harmonics", "2")
    assert code == 0 and "g1.mz" in out and out.count("\n") >= 4


def test_policy_json_zeros(capsys, tmp_path):
    code, out, _ = run(capsys, "policy", "--shape", "square", "--fixed", "0", "--harmonics",
                       "1", "--json", "--plot", str(tmp_path / "p.png"))
    assert code == 0
    d = json.loads(out)
    assert len(d["u"]) == len(d["du"]) == 512
    stable = [z["u"] for z in d["zeros"] if z["kind"] == "stable"]
    assert stable == [pytest.approx(4.0, abs=1e-6)]


def test_plan_behaviours_and_astar(capsys, tmp_path):
    code, out, _ = run(capsys, "plan", "--shape", "square", "--contacts", "3", "--contact",
                       "friction", "--task", "hypercube", "--init", "0.3,3.1,5.9", "--json",
                       "--plot", str(tmp_path / "plan.png"))
    assert code == 0
    d = json.loads(out)
    for key in ("contacts", "points", "normals", "covered", "sufficient", "error2", "epsilon",
                "steps", "time_s", "trace"):
        assert key in d
    assert d["covered"] and d["sufficient"] and len(d["points"]) == 3
    code, out, _ = run(capsys, "plan", "--shape", "square", "--contacts", "3", "--contact",
                       "friction", "--task", "hypercube", "--init", "0.3,3.1,5.9",
                       "--method", "astar", "--json")
    d = json.loads(out)
    assert code == 0 and d["method"] == "astar" and d["found"] and d["sufficient"]


def test_plan_with_inaccessible_arcs_and_ranges(capsys):
    code, out, _ = run(capsys, "plan", "--shape", "lshape", "--contacts", "4", "--task",
                       "hypercube", "--inaccessible", "0:1.5", "--seed", "2", "--json")
    assert code == 0
    d = json.loads(out)
    assert all(not (0 < u < 1.5) for u in d["contacts"])
    code, out, _ = run(capsys, "plan", "--shape", "square", "--contacts", "3", "--contact",
                       "friction", "--task", "hypercube", "--ranges", "7:1,1:5,3:7", "--json")
    assert code == 0


def test_polygon_from_file(capsys, tmp_path):
    f = tmp_path / "poly.json"
    f.write_text(json.dumps({"vertices": [[0, 0], [0, 2], [3, 2], [3, 0]]}))  # clockwise
    code, out, _ = run(capsys, "plan", "--shape", "polygon", "--vertices", str(f),
                       "--contacts", "3", "--contact", "friction", "--task", "fx,fy",
                       "--json")
    assert code == 0 and json.loads(out)["sufficient"]


def test_regrasp_sequence(capsys, tmp_path):
    code, out, _ = run(capsys, "regrasp", "--shape", "square", "--contact", "friction",
                       "--tasks", "hypercube;+mz", "--json", "--plot", str(tmp_path / "r.png"))
    assert code == 0
    d = json.loads(out)
    assert len(d["stages"]) == 2 and all(s["sufficient"] for s in d["stages"])


def test_demo_writes_figures_and_summary(capsys, tmp_path):
    code, out, _ = run(capsys, "demo", "--out", str(tmp_path / "demo"))
    assert code == 0 and "regrasp" in out
    summary = json.loads((tmp_path / "demo" / "demo.json").read_text())
    assert [s["task"] for s in summary["stages"]] == ["hypercube", "deemphasise-fx", "+mz"]
    for f in summary["figures"]:
        assert Path(f).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "argv, match",
    [
        (["plan", "--shape", "blob", "--contacts", "3", "--task", "hypercube"], "unknown shape"),
        (["policy", "--shape", "square", "--fixed", "abc"], "invalid float value"),
        (["plan", "--shape", "polygon", "--vertices", "/nonexistent.json", "--contacts", "3",
          "--task", "hypercube"], "cannot read vertices file"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "+qq"], "unknown task axis"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube", "--init",
          "1,2"], "--init gives 2 contacts"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube", "--init",
          "1,x,2"], "comma list of numbers"),
        (["plan", "--shape", "square", "--contacts", "0", "--task", "hypercube"],
         "--contacts must be >= 1"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--inaccessible", "1-2"], "must be written A:B"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--ranges", "0:1"], "one LO:HI per contact"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--harmonics", "many"], "--harmonics must be"),
        (["force-model", "--shape", "square", "--samples", "8", "--harmonics", "6"],
         "need at least 13 samples"),
        (["force-model", "--shape", "square", "--plot", "out.jpg"], "must name a .png"),
        (["force-model", "--shape", "square", "--vertices", "x.json"], "goes with --shape polygon"),
        (["bench", "nothing"], "unknown benchmark"),
        (["regrasp", "--shape", "square", "--tasks", ";"], "at least one task"),
    ],
)
def test_usage_errors_are_one_line_with_exit_code_2(capsys, argv, match):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors leave through SystemExit
        code = exc.code
    _, err = capsys.readouterr()
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("graspsense: error:") and match in lines[0]


def test_console_script_exit_code(tmp_path):
    exe = Path(sys.executable).with_name("graspsense")
    if not exe.exists():
        pytest.skip("console script not installed in this environment")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    ok = subprocess.run([str(exe), "force-model", "--shape", "triangle", "--json"],
                        capture_output=True, text=True, env=env, cwd=tmp_path)
    assert ok.returncode == 0 and json.loads(ok.stdout)["shape"] == "triangle"
    bad = subprocess.run([str(exe), "force-model", "--shape", "blob"], capture_output=True,
                         text=True, env=env, cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


@pytest.mark.slow
def test_bench_planar_command(capsys, tmp_path):
    code, out, err = run(capsys, "bench", "planar", "--seeds", "1", "--time-limit", "20",
                         "--out", str(tmp_path / "b.json"), "--plot", str(tmp_path / "b.png"))
    assert code == 0
    d = json.loads(out)
    assert d == json.loads((tmp_path / "b.json").read_text())
    assert len(d["per_config"]) == 5 and "bench planar:" in err
    assert (tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"


def test_fixture_then_model_end_to_end(capsys, tmp_path):
    code, out, _ = run(capsys, "fixture", "--object", "lshape", "--touches", "10", "--out",
                       str(tmp_path / "fx"), "--json")
    assert code == 0 and json.loads(out)["touches"] == 10
    code, out, _ = run(capsys, "model", "--patches", str(tmp_path / "fx" / "patches.npz"),
                       "--touches", str(tmp_path / "fx" / "touches.jsonl"), "--truth",
                       str(tmp_path / "fx" / "ground_truth.obj"), "--param", "prism",
                       "--harmonics", "6x6", "--grid", "48x24", "--out", str(tmp_path / "mo"),
                       "--json")
    assert code == 0
    d = json.loads(out)
    assert d["touches"] == 10 and sum(d["kinds"].values()) == 10
    assert d["metrics"]["after"]["chamfer_m"] < d["metrics"]["before"]["chamfer_m"]
    coeffs = np.load(tmp_path / "mo" / "model" / "coefficients.npz")
    assert coeffs["F"].shape == (11, 13, 13, 6)
    steps = (tmp_path / "mo" / "model" / "steps.jsonl").read_text().splitlines()
    assert len(steps) == 10
    for f in d["figures"]:
        assert Path(f).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "extra, match",
    [
        (["model", "--patches", "{missing}"], "cannot read patch file"),
        (["model", "--patches", "{patches}", "--harmonics", "8"], "AxB"),
        (["model", "--patches", "{patches}", "--harmonics", "40x2"], "need a grid of at least"),
        (["fixture", "--object", "cube", "--region", "inner-corner"], "goes with --object lshape"),
    ],
)
def test_model_usage_errors(capsys, tmp_path, extra, match):
    from graspsense.modeling.fixtures import object_mesh, vision_like_model

    vision_like_model(object_mesh("cube")).save(tmp_path / "p.npz")
    argv = [a.format(missing=tmp_path / "none.npz", patches=tmp_path / "p.npz") for a in extra]
    code = main(argv + ["--out", str(tmp_path / "out")])
    _, err = capsys.readouterr()
    assert code == 2 and match in err and err.count("\n") == 1


def test_model_rejects_a_broken_touches_file(capsys, tmp_path):
    from graspsense.modeling.fixtures import object_mesh, vision_like_model

    vision_like_model(object_mesh("cube")).save(tmp_path / "p.npz")
    (tmp_path / "t.jsonl").write_text('{"point": [0, 0], "normal": [0, 0, 1]}\n')
    code = main(["model", "--patches", str(tmp_path / "p.npz"), "--touches",
                 str(tmp_path / "t.jsonl"), "--out", str(tmp_path / "o")])
    _, err = capsys.readouterr()
    assert code == 2 and "t.jsonl:1: field 'point'" in err
    assert not (tmp_path / "o").exists()  # nothing half-written


def test_objects_and_sim_commands(capsys, tmp_path):
    code, out, _ = run(capsys, "objects", "--json")
    assert code == 0 and "lshape" in json.loads(out)["objects"]
    code, out, _ = run(capsys, "sim", "probe", "--object", "box:0.1,0.06,0.04", "--origin",
                       "0.2,0.01,0.02", "--toward", "0,0.01,0.02", "--mode", "ray")
    t = json.loads(out)
    assert code == 0 and t["hit"] and abs(t["point"][0] - 0.05) < 2e-4
    code, out, err = run(capsys, "sim", "render", "--object", "lshape", "--views", "3",
                         "--size", "160x120", "--out", str(tmp_path / "run"), "--json")
    assert code == 0 and json.loads(out)["frames"] == 3
    assert (tmp_path / "run" / "frames.json").exists()


@pytest.mark.parametrize("argv, match", [
    (["sim", "render", "--object", "teapot", "--out", "X"], "unknown object"),
    (["sim", "render", "--object", "cube", "--size", "big", "--out", "X"], "--size must be WxH"),
    (["sim", "render", "--object", "/no/mesh.obj", "--out", "X"], "does not exist"),
    (["sim", "probe", "--object", "cube", "--origin", "0,0", "--toward", "0,0,0"],
     "three numbers"),
    (["sim", "probe", "--object", "cube", "--origin", "0,0,1", "--toward", "0,0,1"],
     "non-zero"),
])
def test_sim_usage_errors(capsys, tmp_path, argv, match):
    argv = [str(tmp_path / "out") if a == "X" else a for a in argv]
    code = main(argv)
    _, err = capsys.readouterr()
    assert code == 2 and match in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_sim_console_script_prints_clean_json(tmp_path):
    exe = Path(sys.executable).with_name("graspsense")
    if not exe.exists():
        pytest.skip("console script not installed in this environment")
    r = subprocess.run([str(exe), "sim", "probe", "--object", "cube", "--origin", "0.2,0,0.03",
                        "--toward", "0,0,0.03"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "" and json.loads(r.stdout)["hit"]


def test_sim_trial_command(capsys, tmp_path):
    g = tmp_path / "g.json"
    g.write_text(json.dumps({"contacts": [
        {"p_O": [0.03, 0, 0.03], "n_O": [-1, 0, 0]},
        {"p_O": [-0.03, 0.012, 0.03], "n_O": [1, 0, 0]},
        {"p_O": [-0.03, -0.012, 0.03], "n_O": [1, 0, 0]}]}))
    code, out, _ = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g), "--out",
                       str(tmp_path / "t"))
    assert code == 0 and json.loads(out)["held"] is True
    assert "trace" in json.loads((tmp_path / "t" / "trial.json").read_text())
    assert (tmp_path / "t" / "figures" / "trial.png").read_bytes()[:4] == b"\x89PNG"
    g.write_text(json.dumps({"contacts": [{"p_O": [0, 0, 0.5], "n_O": [0, 0, 1]},
                                          {"p_O": [0.3, 0, 0], "n_O": [-1, 0, 0]}]}))
    code, _, err = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g))
    assert code == 2 and "cannot reach contact" in err and err.count("\n") == 1
    g.write_text("{broken")
    code, _, err = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g))
    assert code == 2 and "not valid JSON" in err


def test_perceive_command(capsys, tmp_path):
    from graspsense.sim.record import render_run

    render_run("cube", tmp_path / "run", views=12, size=(320, 240), seed=0)
    code, out, _ = run(capsys, "perceive", str(tmp_path / "run"), "--out",
                       str(tmp_path / "p"), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["frames"] == 12 and d["lines3d"] > 0 and "lines" in d["metrics"]
    assert d["faces"] >= 1 and d["patches"] > 0 and {"patches", "edges"} <= set(d["metrics"])
    for f in ("model/lines3d.json", "model/visual_hull.npz", "model/patches_vision.npz",
              "model/patches_vision.obj", "metrics.json", "figures/lines.png",
              "figures/matches.png", "figures/lines3d.png", "figures/patches.png"):
        assert (tmp_path / "p" / f).exists(), f
    lines = json.loads((tmp_path / "p" / "model" / "lines3d.json").read_text())["lines"]
    assert all("evidence" in L and L["label"] in ("crease", "marking", "extremal", "fixed")
               for L in lines)
    code, _, err = run(capsys, "perceive", str(tmp_path / "nothing"))
    assert code == 2 and "missing file" in err and err.count("\n") == 1


def test_grasp_command(capsys, tmp_path):
    code, out, _ = run(capsys, "grasp", "--object", "cube", "--out", str(tmp_path / "g"),
                       "--json")
    assert code == 0
    d = json.loads(out)
    assert d["sufficient"] and d["covered"] and len(d["contacts"]) == 3
    assert d["reachable"] and d["trial"]["sent"] and "held" in d["trial"]
    assert d["hand_index"] > 0
    for f in ("plan.jsonl", "trial.json", "figures/contacts.png", "figures/wrench.png",
              "figures/hand.png", "figures/hand_index.png", "figures/trial.png"):
        assert (tmp_path / "g" / f).exists(), f
    code, out, _ = run(capsys, "grasp", "--object", "ngon:6", "--method", "astar",
                       "--no-trial", "--out", str(tmp_path / "a"), "--json")
    assert code == 0 and json.loads(out)["trial"] is None
    code, _, err = run(capsys, "grasp", "--object", "nosuch", "--out", str(tmp_path / "x"))
    assert code == 2 and err.count("\n") == 1
    (tmp_path / "bad.npz").write_text("not a patch file")
    code, _, err = run(capsys, "grasp", "--object", "cube", "--model",
                       str(tmp_path / "bad.npz"), "--no-trial", "--out", str(tmp_path / "b"))
    assert code == 2 and "cannot read patch file" in err and err.count("\n") == 1
    assert not (tmp_path / "b").exists()  # nothing written for a refused model
    code, _, err = run(capsys, "grasp", "--object", "cube", "--fingers", "1", "--no-trial",
                       "--out", str(tmp_path / "f"))
    assert code == 2 and "at least 2 fingers" in err


def test_grasp_on_a_patch_model_from_perception(capsys, tmp_path):
    # render, perceive, then plan on the vision patches (in the run's world frame; the
    # grasp command maps them back to the object frame with the run's pose)
    from graspsense.sim.record import render_run

    render_run("box:0.1,0.06,0.04", tmp_path / "run", views=16, size=(480, 360), seed=0)
    code, _, _ = run(capsys, "perceive", str(tmp_path / "run"), "--json")
    assert code == 0
    patches = tmp_path / "run" / "model" / "patches_vision.npz"
    code, out, _ = run(capsys, "grasp", "--object", "box:0.1,0.06,0.04", "--model",
                       str(patches), "--no-trial", "--out", str(tmp_path / "g"), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["sufficient"] and d["model"] == str(patches)
    # the contacts lie on the true box (object frame): |x| = 5 cm or |y| = 3 cm
    p = np.array([c["p_O"] for c in d["contacts"]])
    on_face = np.minimum(np.abs(np.abs(p[:, 0]) - 0.05), np.abs(np.abs(p[:, 1]) - 0.03))
    assert np.all(on_face < 2e-3)
