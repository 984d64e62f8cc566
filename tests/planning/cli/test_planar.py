"""planning.cli.planar: the planar commands end to end (force-model, policy, plan,
regrasp, demo)."""

import json
from pathlib import Path

import pytest
from support import run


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
    code, out, _ = run(capsys, "demo-planar", "--out", str(tmp_path / "demo"))
    assert code == 0 and "regrasp" in out
    summary = json.loads((tmp_path / "demo" / "demo.json").read_text())
    assert [s["task"] for s in summary["stages"]] == ["hypercube", "deemphasise-fx", "+mz"]
    for f in summary["figures"]:
        assert Path(f).read_bytes()[:4] == b"\x89PNG"
