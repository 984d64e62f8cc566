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
