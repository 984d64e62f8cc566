"""planning.cli.loop: the closed loop's options (the runs themselves are in
tests/planning/loop/)."""

import pytest
from support import run

from graspsense.planning.cli import build_parser
from graspsense.planning.cli.loop import _agent_config, _object_list


def test_object_lists_keep_the_numbers_of_a_spec():
    assert _object_list("cube,ngon:6") == ["cube", "ngon:6"]
    assert _object_list("box:0.1,0.06,0.04,cube") == ["box:0.1,0.06,0.04", "cube"]
    assert _object_list("box:0.1,0.06,0.04;cylinder:0.03,0.08") == [
        "box:0.1,0.06,0.04", "cylinder:0.03,0.08"]


@pytest.mark.parametrize("argv, match", [
    (["explore", "--views", "2"], "--views: expected a whole number from 3 to 360, got '2'"),
    (["explore", "--size", "64"], "--size must be WxH"),
    (["replay", "/nonexistent-run"], "no run directory"),
    (["explore", "--known-surface-mm", "-1"],
     "--known-surface-mm: expected a number from 0 to 1000, got '-1'"),
    (["sweep", "--objects", "cube", "--known-surface-mm", "nan"],
     "--known-surface-mm: expected a number from 0 to 1000, got 'nan'"),
    (["explore", "--touch-floor-mm", "-0.5"],
     "--touch-floor-mm: expected a number from 0 to 1000, got '-0.5'"),
    (["sweep", "--objects", "cube", "--trust-mm", "0"],
     "--trust-mm: expected a number from 0.001 to 1000, got '0'"),
])
def test_loop_usage_errors_are_one_line(capsys, argv, match):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and match in err


def test_explore_sends_the_fallback_unless_told_not_to():
    parse = build_parser().parse_args
    assert _agent_config(parse(["explore"])).fallback is True
    cfg = _agent_config(parse(["explore", "--no-fallback", "--no-contours"]))
    assert cfg.fallback is False and cfg.contours is False and cfg.trusted_first is True
    assert _agent_config(parse(["explore", "--no-trusted-first"])).trusted_first is False


def test_explore_plans_a_trial_on_the_known_surface_unless_told_not_to():
    # by default within the fingertip's radius (8 mm), the agent's own default; 0 is off
    from graspsense.modeling.hand import HandSpec
    from graspsense.planning.loop.agent import AgentConfig

    parse = build_parser().parse_args
    assert _agent_config(parse(["explore"])).known_surface == pytest.approx(
        HandSpec().tip_radius) == AgentConfig().known_surface
    assert _agent_config(parse(["explore", "--known-surface-mm", "0"])).known_surface == 0.0
    assert _agent_config(parse(["explore", "--known-surface-mm", "5"])).known_surface == \
        pytest.approx(0.005)


def test_explore_trusts_at_the_agents_level_and_touches_above_its_floor():
    # the command line's defaults are the agent's (2.5 mm and 1 mm), in mm
    from graspsense.planning.loop.agent import AgentConfig

    parse = build_parser().parse_args
    cfg = _agent_config(parse(["explore"]))
    assert (cfg.trust, cfg.touch_floor) == (AgentConfig().trust, AgentConfig().touch_floor)
    cfg = _agent_config(parse(["explore", "--trust-mm", "1", "--touch-floor-mm", "0.5"]))
    assert cfg.trust == pytest.approx(1e-3) and cfg.touch_floor == pytest.approx(5e-4)
