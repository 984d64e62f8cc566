"""planning.cli.perception: the perceive command."""

import json
import re

from support import run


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
    # the progress line counts what the file holds (the lines on the object)
    code, _, err = run(capsys, "perceive", str(tmp_path / "run"), "--out",
                       str(tmp_path / "p2"))
    said = re.search(r"perceive: (\d+) 3-D lines", err)
    assert code == 0 and said and int(said.group(1)) == len(lines) == d["lines3d"], err
    code, _, err = run(capsys, "perceive", str(tmp_path / "nothing"))
    assert code == 2 and "missing file" in err and err.count("\n") == 1
