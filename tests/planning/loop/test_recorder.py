"""planning.loop.recorder: steps written, or compared with a recorded run's."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.planning.loop.agent import Divergence
from graspsense.planning.loop.recorder import REPLAY_TOL, RunRecorder, same_numbers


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


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"step": 1, "kind": "plan", "round": 0, "goal": True,
                         "uv": [[0.1, 0.2]]}))
def test_mutated_recorded_steps_are_read_or_one_valueerror(tmp_path_factory, raw):
    """Fuzzing: the recorded run's second step mutated; checking a replay against it
    starts, or refuses the record with ValueError, in bounded time and memory."""
    d = tmp_path_factory.mktemp("r")
    first = json.dumps({"step": 0, "kind": "sense", "patches": 9}).encode()

    def read(path):
        RunRecorder(d / "out", check=d)

    survives(read, d / "steps.jsonl", first + b"\n" + raw + b"\n")


def test_every_recorded_field_but_the_machines_times_is_compared(tmp_path):
    """Found by fuzzing: a recorded step's 'sufficient' or 'uncertainty_m' could be
    tampered with unseen; now every field is compared, times ('*_s', 'info') excepted."""
    rec = RunRecorder(tmp_path / "a")
    rec.step({"step": 0, "kind": "plan", "sufficient": True, "uncertainty_m": [1e-3, 2e-3],
              "plan_s": 0.5, "info": {"x": 1}})
    again = RunRecorder(tmp_path / "b", check=tmp_path / "a")
    again.step({"step": 0, "kind": "plan", "sufficient": True,
                "uncertainty_m": [1e-3 + 1e-9, 2e-3], "plan_s": 9.0, "info": {"x": 2}})
    third = RunRecorder(tmp_path / "c", check=tmp_path / "a")
    with pytest.raises(Divergence, match="'sufficient' is 1 in the replay but True"):
        third.step({"step": 0, "kind": "plan", "sufficient": 1, "uncertainty_m": [1e-3, 2e-3]})
    fourth = RunRecorder(tmp_path / "d", check=tmp_path / "a")
    with pytest.raises(Divergence, match="'uncertainty_m'"):
        fourth.step({"step": 0, "kind": "plan", "sufficient": True, "uncertainty_m": [1e-3]})


def test_same_numbers_compares_complex_arrays_within_the_tolerance():
    # the force model's Fourier coefficients are complex: summation order on another run
    # moves them by round-off (2.8e-17 seen), which is the same number; 1e-6 is not
    F = np.array([1.0 + 2.0j, -0.5j])
    assert same_numbers(F, F + 2.8e-17)
    assert not same_numbers(F, F + 10 * REPLAY_TOL)
    assert not same_numbers(F, F[:1]) and same_numbers("a", "a")
