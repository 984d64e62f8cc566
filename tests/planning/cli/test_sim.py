"""planning.cli.sim: objects and the sim commands."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from support import run

from graspsense.planning.cli import main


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
    (["sim", "render", "--object", "cube", "--frame", "1.5", "--out", "X"],
     "--frame must be a share of the frame in (0, 1]"),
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
    g.write_text(json.dumps({"contacts": [  # one finger against two on the box's long faces
        {"p_O": [0, 0.03, 0.02], "n_O": [0, -1, 0]},
        {"p_O": [0.015, -0.03, 0.02], "n_O": [0, 1, 0]},
        {"p_O": [-0.015, -0.03, 0.02], "n_O": [0, 1, 0]}]}))
    code, out, _ = run(capsys, "sim", "trial", "--object", "box:0.1,0.06,0.04", "--grasp",
                       str(g), "--out", str(tmp_path / "t"))
    assert code == 0 and json.loads(out)["held"] is True
    assert "trace" in json.loads((tmp_path / "t" / "trial.json").read_text())
    assert (tmp_path / "t" / "figures" / "trial.png").read_bytes()[:4] == b"\x89PNG"
    g.write_text(json.dumps({"contacts": [{"p_O": [0, 0, 0.5], "n_O": [0, 0, 1]},
                                          {"p_O": [0.3, 0, 0], "n_O": [-1, 0, 0]}]}))
    code, _, err = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g))
    assert code == 2 and "contact 0 lies 440.0 mm from the object's surface" in err
    assert err.count("\n") == 1
    # the fuzzing issue's case: a grasp on the cube with its normals pointing outward
    g.write_text(json.dumps({"contacts": [
        {"p_O": [0.03, 0, 0.03], "n_O": [1, 0, 0]},
        {"p_O": [-0.03, 0.012, 0.03], "n_O": [-1, 0, 0]},
        {"p_O": [-0.03, -0.012, 0.03], "n_O": [-1, 0, 0]}]}))
    code, _, err = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g))
    assert code == 2 and "contact 0's normal points out of the object" in err
    g.write_text("{broken")
    code, _, err = run(capsys, "sim", "trial", "--object", "cube", "--grasp", str(g))
    assert code == 2 and "not valid JSON" in err


@pytest.mark.parametrize("obj", ["cube:0.03", "box:0.2,0.12,0.1"])
def test_sim_render_frames_objects_of_3_and_20_cm(capsys, tmp_path, obj):
    """With --frame 0.5 every frame's silhouette stays inside the frame and spans a fair
    share of its smaller side (a ball of the object's size would span half of it, so a
    box spans less, more than a quarter here); the default orbit, 0.35 m out, shows the
    3 cm cube at a tenth of it."""
    from graspsense.perception.dataset.runs import read_background, read_frames
    from graspsense.perception.hull.silhouettes import silhouette

    def spans(run_dir):
        _, frames = read_frames(run_dir)
        out = []
        for f in frames:
            m = silhouette(f.image, read_background(run_dir, f.index))
            assert not (m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any())
            rows, cols = np.flatnonzero(m.any(1)), np.flatnonzero(m.any(0))
            out.append(max(rows[-1] - rows[0], cols[-1] - cols[0]) / min(m.shape))
        return np.array(out)

    code, out, err = run(capsys, "sim", "render", "--object", obj, "--views", "4", "--size",
                         "160x120", "--frame", "0.5", "--out", str(tmp_path / "f"), "--json")
    assert code == 0, err
    framing = json.loads(out)["framing"]
    assert framing["fill"] == 0.5 and framing["radius_m"] > framing["size_m"]
    assert np.all(spans(tmp_path / "f") > 0.25)
    if obj == "cube:0.03":
        code, _, _ = run(capsys, "sim", "render", "--object", obj, "--views", "4", "--size",
                         "160x120", "--out", str(tmp_path / "d"))
        assert code == 0 and np.all(spans(tmp_path / "d") < 0.15)
