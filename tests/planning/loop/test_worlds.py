"""planning.loop.worlds: a recorded run answers the agent's requests or names where it
diverges (the live workcell is exercised end to end in test_explore)."""

import numpy as np
import pytest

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
