"""perception.dataset.touches: the touch record and touches.jsonl."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.perception.dataset.touches import Touch, read_touches, write_touches


def _touch(k=0.0, hit=True):
    p = np.array([0.01, 0.02, 0.03]) if hit else None
    n = np.array([0.0, 0.0, 1.0]) if hit else None
    return Touch(k, np.array([0, 0, 0.2]), np.array([0, 0, -1.0]), hit, p, n, 1.5, "task")


def test_round_trip_is_lossless(tmp_path):
    path = write_touches(tmp_path / "touches.jsonl", [_touch(0.0), _touch(1.0, hit=False)])
    back = read_touches(path)
    assert len(back) == 2 and back[0].reason == "task" and not back[1].hit
    np.testing.assert_array_equal(back[0].point, [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(back[0].normal, [0, 0, 1])
    assert back[1].point is None and back[1].travel is None
    assert not list(tmp_path.glob(".*tmp*"))


def test_a_miss_keeps_its_free_travel(tmp_path):
    miss = Touch(0.0, np.zeros(3), np.array([1.0, 0, 0]), False, None, None, 0.0, "random",
                 0.25)
    back = read_touches(write_touches(tmp_path / "t.jsonl", [miss]))[0]
    assert not back.hit and back.travel == 0.25
    (tmp_path / "bad.jsonl").write_text('{"hit": false, "travel": -1}\n')
    with pytest.raises(ValueError, match=r"'travel': expected a number in \[0, 100\]"):
        read_touches(tmp_path / "bad.jsonl")


@pytest.mark.parametrize(
    "line, match",
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "must be a JSON object"),
        ('{"hit": true, "normal": [0, 0, 1]}', "missing field 'point'"),
        ('{"point": [0, 0], "normal": [0, 0, 1]}', r"'point' .*shape \(3,\), got \(2,\)"),
        ('{"point": [0, 0, "a"], "normal": [0, 0, 1]}', "'point' .*real numbers, got dtype"),
        ('{"point": [0, 0, 1e999], "normal": [0, 0, 1]}', "'point' .*finite values, got inf"),
        ('{"point": [0, 0, 0], "normal": [0, 0, 2]}', "must be a unit vector"),
        ('{"point": [0, 0, 0], "normal": [0, 0, 1], "t": "x"}', "'t': expected a number, got str"),
        # the fuzzing issue's cases: infinite force, NaN time, "hit" as a string
        ('{"point": [0, 0, 0], "normal": [0, 0, 1], "force": 1e999}',
         r"'force' \(N\): expected a finite"),
        ('{"point": [0, 0, 0], "normal": [0, 0, 1], "t": NaN}', "'t': expected a finite"),
        ('{"point": [0, 0, 0], "normal": [0, 0, 1], "force": -1}',
         r"'force' \(N\): .*\[0, 10000\]"),
        ('{"hit": "false"}', "'hit': expected true or false, got str"),
        ('{"hit": 1, "point": [0, 0, 0], "normal": [0, 0, 1]}', "'hit': expected true or false"),
        ('{"point": [0, 0, 0], "normal": [0, 0, 1], "reason": 5}', "'reason': expected a string"),
        ("[" * 50 + "]" * 50, "nested 50 deep, deeper than the limit of 32"),
    ],
)
def test_bad_lines_name_file_line_and_field(tmp_path, line, match):
    p = tmp_path / "t.jsonl"
    p.write_text(json.dumps({"point": [0, 0, 0], "normal": [1, 0, 0]}) + "\n\n" + line + "\n")
    with pytest.raises(ValueError, match=match) as err:
        read_touches(p)
    assert "t.jsonl:3" in str(err.value)


def test_missing_file():
    with pytest.raises(ValueError, match="cannot read touches file"):
        read_touches("/nonexistent/touches.jsonl")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"t": 1.0, "origin": [0, 0, 0.2], "direction": [0, 0, -1],
                         "hit": True, "point": [0.01, 0.02, 0.03], "normal": [0, 0, 1],
                         "force": 1.5, "reason": "task"}))
def test_mutated_touch_lines_give_touches_or_one_valueerror(tmp_path_factory, raw):
    """Fuzzing: a valid line truncated, retyped, deepened, made huge or replaced by
    bytes is read or refused with ValueError, in bounded time and memory."""
    p = tmp_path_factory.mktemp("t") / "t.jsonl"
    survives(read_touches, p, raw + b"\n")
