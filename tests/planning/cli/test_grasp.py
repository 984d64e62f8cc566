"""planning.cli.grasp: the grasp command, on the ground truth and on perception's patches."""

import json

import numpy as np
from support import run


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
    assert code == 2 and "--fingers: expected a whole number from 2 to 5, got '1'" in err
    assert not (tmp_path / "f").exists()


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
