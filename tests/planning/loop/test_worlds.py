"""planning.loop.worlds: a recorded run answers the agent's requests or names where it
diverges (the live workcell is exercised end to end in test_explore)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.perception.dataset.touches import Touch, write_touches
from graspsense.planning.loop.agent import Divergence
from graspsense.planning.loop.worlds import RecordedWorld


def _recorded(tmp_path):
    t = Touch(0.0, np.array([0.2, 0.0, 0.02]), np.array([-1.0, 0, 0]), True,
              np.array([0.03, 0, 0.02]), np.array([1.0, 0, 0]), 1.0, "task: contact 0")
    write_touches(tmp_path / "touches.jsonl", [t])
    return RecordedWorld(tmp_path)


def test_a_recorded_probe_is_answered_when_asked_for_again(tmp_path):
    w = _recorded(tmp_path)
    rec = w.probe(0, [0.2, 0.0, 0.02], [0.0, 0.0, 0.02], "task: contact 0")
    assert rec.hit and np.allclose(rec.point, [0.03, 0, 0.02])


def test_another_probe_or_one_too_many_diverges(tmp_path):
    w = _recorded(tmp_path)
    with pytest.raises(Divergence, match="touch 0: the replay asks for a probe from"):
        w.probe(0, [0.0, 0.2, 0.02], [0.0, 0.0, 0.02], "random")
    with pytest.raises(Divergence, match="recorded only 1"):
        w.probe(1, [0.2, 0.0, 0.02], [0.0, 0.0, 0.02], "task")
    with pytest.raises(Divergence, match="never tried"):
        w.execute(0, np.zeros((3, 3)), np.zeros((3, 3)), np.eye(4), [0, 1, 2])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"trials": [{"held": True, "grasp_contacts": 3,
                                     "grasp_points_W": [[0, 0, 0.03]] * 3}], "held": True}))
def test_mutated_trial_records_are_read_or_one_valueerror(tmp_path_factory, raw):
    d = tmp_path_factory.mktemp("w")
    survives(lambda p: RecordedWorld(p.parent), d / "trial.json", raw)


@pytest.mark.parametrize("trial, match", [
    ({"held": True, "X_WH": [[1, 2]]}, "trials[0].X_WH: expected an array of shape"),
    ({"held": True, "assignment": [0, "x"]}, "assignment[1]: expected a whole number"),
    ({"held": True, "contacts": [{"point_W": [0, 0, None]}]}, "contacts[0].point_W"),
    ({"held": True, "sim_time_s": float("inf")}, "sim_time_s: expected a finite number"),
    ({"held": True, "phases": [{"phase": None}]}, "phases[0].phase: expected a string"),
    ({"held": True, "phases": True}, "phases: expected a list")])
def test_a_recorded_trial_is_checked_field_by_field(tmp_path, trial, match):
    """Found by fuzzing: a trial record's pose, contacts and numbers were taken as they
    were."""
    import json
    import re

    (tmp_path / "trial.json").write_text(json.dumps({"trials": [trial]}))
    with pytest.raises(ValueError, match=re.escape(match)):
        RecordedWorld(tmp_path)


@pytest.mark.parametrize("extra", [0, 8, 3, 2.5])
def test_nbv_poses_refuses_a_budget_it_cannot_share(extra):
    # 4 views on each of 2 circles: 1 to 7 next-best views, leaving an even number
    from graspsense.planning.loop.worlds import nbv_poses

    with pytest.raises(ValueError, match="next-best views: expected a whole number from 1 to 7"):
        nbv_poses("cube", 4, extra, elevations=(20.0, 50.0))


@pytest.mark.slow
def test_nbv_poses_end_to_end_on_the_cube():
    """Six views on the default orbit, then two chosen among the candidates: all at the
    orbit's distance from its centre, none within 10 degrees of a first view, and a
    choice that predicts no more uncertain volume than before."""
    from graspsense.planning.loop.worlds import NBV_ELEVATIONS, nbv_poses
    from graspsense.sim.camera import orbit

    poses, choice = nbv_poses("cube", 8, 2, size=(320, 240))
    assert poses.shape == (8, 4, 4)
    centre = np.array([0.0, 0.0, 0.03])  # the 6 cm cube's middle, where render_run aims
    np.testing.assert_allclose(poses[:6], orbit(centre, 0.35, 6, (25.0,)), atol=1e-12)
    d = poses[:, :3, 3] - centre
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 0.35, atol=1e-9)
    u = d / 0.35
    assert np.all((u[6:] @ u[:6].T).max(axis=1) < np.cos(np.radians(10.0)))
    el = np.degrees(np.arcsin(u[6:, 2]))
    assert all(min(abs(e - c) for c in NBV_ELEVATIONS) < 1e-6 for e in el)
    assert len(choice.chosen) == 2 and np.all(choice.gains >= 0)
    assert 0 <= choice.volume_after_m3 <= choice.volume_before_m3
