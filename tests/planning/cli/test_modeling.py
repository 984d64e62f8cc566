"""planning.cli.modeling: fixture and model end to end, and their errors."""

import json
from pathlib import Path

import numpy as np
import pytest
from support import run

from graspsense.planning.cli import main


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
