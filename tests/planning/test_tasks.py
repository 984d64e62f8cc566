"""planning.tasks: task specs, normalisation, subspaces and their validation."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from support import mutated_json, survives

from graspsense.planning.tasks import Task, deemphasise, hypercube, parse_task, trial_task


def test_hypercube_and_signed_axes():
    t = parse_task("hypercube")
    np.testing.assert_allclose(t.directions, np.eye(3))
    np.testing.assert_allclose(t.alpha_plus, 1)
    np.testing.assert_allclose(t.alpha_minus, -1)
    mz = parse_task("+MZ")
    np.testing.assert_allclose(mz.directions, [[0, 0, 1]])
    assert (mz.alpha_plus[0], mz.alpha_minus[0]) == (1, 0)
    fx = parse_task("-fx")
    assert (fx.alpha_plus[0], fx.alpha_minus[0]) == (0, -1)
    assert parse_task("+tz").name == "+mz"  # alias


def test_axis_subsets_span_a_subspace():
    t = parse_task("fx,fy")
    assert t.n == 2 and t.rank == 2
    np.testing.assert_allclose(t.project(np.array([1.0, 2.0, 3.0])), [1, 2, 0])


def test_deemphasise():
    t = deemphasise("fx", 0.2)
    np.testing.assert_allclose(t.alpha_plus, [0.2, 1, 1])
    np.testing.assert_allclose(t.alpha_minus, [-0.2, -1, -1])


def test_json_task_normalises_basis(tmp_path):
    p = tmp_path / "task.json"
    p.write_text(json.dumps({"dimension": 3, "name": "tilted", "origin": [0.5, 0],
                             "directions": [{"basis": [2, 0, 0], "alpha_plus": 0.2,
                                             "alpha_minus": -0.2},
                                            {"basis": [0, 3, 4]}]}))
    t = parse_task(str(p))
    np.testing.assert_allclose(t.directions, [[1, 0, 0], [0, 0.6, 0.8]])
    np.testing.assert_allclose(t.alpha_plus, [0.2, 1.0])
    np.testing.assert_allclose(t.origin, [0.5, 0])
    assert t.name == "tilted" and t.rank == 2


@pytest.mark.parametrize(
    "content, match",
    [
        ({"directions": [{"basis": [0, 0, 0]}]}, "zero vector"),
        ({"directions": [{"basis": [1, 0, 0], "alpha_plus": -1}]}, "alpha_plus must be >= 0"),
        ({"directions": [{"basis": [1, 0, 0], "alpha_minus": 0.5}]}, "alpha_minus must be <= 0"),
        ({"directions": [{"basis": [1, 0]}]}, r"expected an array of shape \(3,\), got \(2,\)"),
        ({"dimension": 6, "directions": []}, "dimension 6 does not match 3"),
        ({"directions": []}, "no directions"),
        ({"directions": [{"basis": "x"}]}, "'basis': expected an array of real numbers"),
        ({"directions": [{"alpha_plus": 1}]}, "needs a numeric 'basis'"),
        ({"directions": [{"basis": [1, 0, 0], "alpha_plus": "1"}]},
         "'alpha_plus': expected a number, got str"),
        # the fuzzing issue's cases: a direction asking for nothing, an overflowing one
        ({"directions": [{"basis": [1, 0, 0], "alpha_plus": 0, "alpha_minus": 0}]},
         "asks for nothing: alpha_plus must exceed alpha_minus"),
        ({"directions": [{"basis": [1, 0, 0], "alpha_plus": 1e308}]},
         "task magnitudes must be at most 1e\\+06"),
        ({"directions": [{"basis": [1, 0, 0]}] * 5000}, "5000 directions, over the limit"),
        ({"nothing": 1}, '"directions" list'),
        ({"directions": [{"basis": [1, 0, 0]}], "origin": [1, 2, 3]}, "origin must be"),
    ],
)
def test_invalid_json_tasks(tmp_path, content, match):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(content))
    with pytest.raises(ValueError, match=match):
        parse_task(str(p))


def test_unreadable_and_malformed_task_files(tmp_path):
    with pytest.raises(ValueError, match="cannot read task file"):
        parse_task(str(tmp_path / "none.json"))
    p = tmp_path / "broken.json"
    p.write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        parse_task(str(p))


@pytest.mark.parametrize(
    "spec, match",
    [("+qq", "unknown task axis"), ("fx,zz", "unknown task"), ("fx,fx", "given twice"),
     ("", "empty task spec")],
)
def test_invalid_specs(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_task(spec)


def test_task_constructor_validation():
    with pytest.raises(ValueError, match=r"shape \(N, 3\) or \(N, 6\)"):
        Task(np.eye(2), [1, 1], [-1, -1])
    with pytest.raises(ValueError, match="expected 3 magnitudes"):
        Task(np.eye(3), [1, 1], [-1, -1, -1])
    with pytest.raises(ValueError, match="finite"):
        Task(np.eye(3), [1, np.inf, 1], [-1, -1, -1])
    with pytest.raises(ValueError, match="wrench dimension must be 3"):
        hypercube(4)


def test_spatial_hypercube_for_later_stages():
    t = hypercube(6)
    assert t.dim == 6 and t.rank == 6
    assert parse_task("+mz", dim=6).directions[0, 5] == 1.0


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_json({"name": "t", "directions": [
    {"basis": [1, 0, 0], "alpha_plus": 1, "alpha_minus": -1}, {"basis": [0, 1, 0]}],
    "origin": [0, 0]}))
def test_mutated_task_files_give_a_task_or_one_valueerror(tmp_path_factory, raw):
    survives(lambda p: parse_task(str(p)), tmp_path_factory.mktemp("t") / "task.json", raw)


def test_trial_task_magnitudes_by_hand():
    # 200 g: weight 0.2 * 9.81 = 1.962 N on every force axis. A push of that force at a
    # 2 cm lever is 1.962 * 0.02 = 0.03924 N m; over the planner's 5 cm moment scale the
    # moment channels ask for 0.03924 / 0.05 = 0.7848.
    t = trial_task(0.2, 0.05, lever_m=0.02)
    assert t.name == "trial" and t.dim == 6 and t.rank == 6
    np.testing.assert_allclose(t.directions, np.eye(6))
    np.testing.assert_allclose(t.alpha_plus, [1.962] * 3 + [0.7848] * 3)
    np.testing.assert_allclose(t.alpha_minus, -t.alpha_plus)
    # the lever defaults to the moment scale: moments ask for the weight too
    np.testing.assert_allclose(trial_task(0.2, 0.05).alpha_plus, [1.962] * 6)
    # no lever: forces only
    np.testing.assert_allclose(trial_task(0.1, 0.05, lever_m=0.0, gravity=10).directions,
                               np.eye(6)[:3])


@pytest.mark.parametrize("args, match", [
    ((0.0, 0.05), "mass_kg must be a positive number, got 0.0"),
    ((float("nan"), 0.05), "mass_kg must be a positive"),
    ((0.1, -1.0), "moment_scale_m must be a positive number, got -1.0"),
    ((0.1, 0.05, -0.01), "lever_m must be a number >= 0, got -0.01"),
    ((0.1, 0.05, None, 0.0), "gravity must be a positive number, got 0.0"),
])
def test_trial_task_validation(args, match):
    with pytest.raises(ValueError, match=match):
        trial_task(*args)
