"""planning.loop.recorder: steps written, or compared with a recorded run's."""

import json

import pytest

from graspsense.planning.loop.agent import Divergence
from graspsense.planning.loop.recorder import RunRecorder


def test_steps_are_written_then_checked_against_the_record(tmp_path):
    rec = RunRecorder(tmp_path / "a")
    rec.step({"step": 0, "kind": "sense", "patches": 9, "info": {"t_s": 1.0}})
    rec.step({"step": 1, "kind": "plan", "round": 0, "goal": True, "uv": [[0.1, 0.2]]})
    lines = (tmp_path / "a" / "steps.jsonl").read_text().splitlines()
    assert [json.loads(x)["kind"] for x in lines] == ["sense", "plan"]
    again = RunRecorder(tmp_path / "b", check=tmp_path / "a")
    again.step({"step": 0, "kind": "sense", "patches": 9, "info": {"t_s": 2.0}})  # timings
    with pytest.raises(Divergence, match="step 1 \\(plan\\): 'goal' is False in the replay"):
        again.step({"step": 1, "kind": "plan", "round": 0, "goal": False, "uv": [[0.1, 0.2]]})
    with pytest.raises(Divergence, match="recorded only 2 steps"):
        again.step({"step": 2, "kind": "touch", "touch": 0})
