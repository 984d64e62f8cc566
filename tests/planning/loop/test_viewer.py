"""planning.loop.viewer: a run's scene (model step, touches, contacts, truth) and its
offline interactive page."""

import json
import re

import numpy as np
import pytest
from support import VIEW_TRIANGLES, view_run

from graspsense.planning.loop.viewer import load_scene, model_steps, write_view_html

TRI = np.asarray(VIEW_TRIANGLES)


def test_the_scene_after_each_step_shows_what_had_happened_by_then(tmp_path):
    run = view_run(tmp_path)
    assert len(model_steps(run)) == 4
    s0 = load_scene(run, 0)  # vision: no touch yet
    assert (s0.step, s0.steps, len(s0.triangles_W)) == (0, 4, 1)
    assert len(s0.probes_W) == 0 and len(s0.contacts_W) == 0
    s1 = load_scene(run, 1)  # after touch 0 (a probe that hit)
    np.testing.assert_allclose(s1.probes_W, [[0.001, 0.002, 0.02]])
    np.testing.assert_allclose(s1.probe_normals_W, [[0, 0, 1]])
    last = load_scene(run)  # default: the last step; the miss is not drawn
    assert last.step == 3 and len(last.probes_W) == 1
    np.testing.assert_allclose(last.contacts_W, [[0.003, 0, 0]])
    np.testing.assert_allclose(last.uncertainty_m, [5e-3 / 4] * 2)
    # the truth is moved into the world by the recorded pose: z + 1 m
    np.testing.assert_allclose(last.truth_W, TRI[:1] + [0, 0, 1.0])
    assert repr(last) == ("ViewScene(run, step 3 of 3: 2 patches, 1 probes, 1 contacts, "
                          "truth 1 triangles)")


def test_bad_runs_and_steps_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="no run directory"):
        load_scene(tmp_path / "nothing")
    with pytest.raises(ValueError, match="has no model steps .* 'graspsense explore' run"):
        load_scene(tmp_path)
    run = view_run(tmp_path)
    with pytest.raises(ValueError, match=r"--step must be 0 to 3 .* got 4"):
        load_scene(run, 4)
    np.savez(run / "model" / "step_004.npz", triangles=TRI, uncertainty=np.zeros(3))
    with pytest.raises(ValueError, match="2 triangles but 3 uncertainties"):
        load_scene(run, 4)


def test_a_scene_without_truth_or_touches(tmp_path):
    run = tmp_path / "r"
    (run / "model").mkdir(parents=True)
    np.savez(run / "model" / "step_000.npz", triangles=TRI, uncertainty=np.zeros(2))
    s = load_scene(run)
    assert s.truth_W is None and len(s.probes_W) == 0 and "no truth" in repr(s)


def test_the_page_is_offline_and_holds_the_scene_in_millimetres(tmp_path):
    run = view_run(tmp_path)
    page = write_view_html(load_scene(run), tmp_path / "v.html").read_text()
    assert page.startswith("<!doctype html>") and "run, model step 3 of 3" in page
    # nothing fetched: no external script, style, image or link
    assert not re.search(r"(src|href)\s*=\s*['\"]?(https?:)?//", page)
    data = json.loads(re.search(r'<script id="scene" type="application/json">(.*?)</script>',
                                page, re.S).group(1))
    # centred on the model's corners: their mean is (10/3, 10/3, 10) mm; the first
    # corner (0, 0, 0) m is then (-3.33, -3.33, -10) mm at 0.01 mm
    assert data["model"][:3] == [-3.33, -3.33, -10.0]
    assert data["uncertainty"] == [1.25, 1.25] and len(data["model"]) == 18
    assert data["probes"] == [-2.33, -1.33, 10.0] and data["contacts"] == [-0.33, -3.33, -10.0]
    assert data["truth"][2] == 990.0  # 1 m up, less the 10 mm centre


def test_text_that_would_close_the_script_is_escaped(tmp_path):
    run = view_run(tmp_path)
    (run / "run.json").write_text("not json")  # the name falls back to the folder's
    scene = load_scene(run)
    object.__setattr__(scene, "name", "x</script><b>")
    page = write_view_html(scene, tmp_path / "v.html").read_text()
    assert "x</script>" not in page and "x&lt;/script&gt;&lt;b&gt;" in page
