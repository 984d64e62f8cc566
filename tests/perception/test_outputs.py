"""perception.outputs: perception's files in a run, and metrics only with ground truth."""

import json

import pytest

from graspsense.perception.outputs import write_outputs
from graspsense.perception.pipeline import perceive

pytestmark = pytest.mark.slow


def test_outputs_of_a_rendered_box(tmp_path):
    from graspsense.sim.record import render_run

    run = tmp_path / "run"
    render_run("box:0.1,0.06,0.04", run, views=8, size=(320, 240), seed=0)
    res = perceive(run)
    out = tmp_path / "out"
    metrics = write_outputs(run, res, out)
    for f in ("model/lines3d.json", "model/patches_vision.npz", "model/patches_vision.obj",
              "figures/lines.png", "figures/lines3d.png", "figures/patches.png",
              "metrics.json"):
        assert (out / f).exists(), f
    assert json.loads((out / "metrics.json").read_text()) == json.loads(json.dumps(metrics))
    assert {"lines", "patches", "visual_hull"} <= set(metrics)
    assert 0 < metrics["patches"]["chamfer_m"] < 0.05  # a coarse run: 8 views, 320 x 240
    # no ground truth: the files, and no metrics
    import shutil

    shutil.rmtree(run / "ground_truth")
    assert write_outputs(run, res, tmp_path / "bare") == {}
    assert not (tmp_path / "bare" / "metrics.json").exists()
