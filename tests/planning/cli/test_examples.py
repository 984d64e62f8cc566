"""planning.cli.examples, and the help they end: every command has an example that the
real parser accepts, every option says what it is, --version works."""

import argparse
import shlex

import pytest
from support import run

from graspsense.planning.cli import build_parser, version
from graspsense.planning.cli.examples import EXAMPLES


def _commands(parser, path=()):
    """(words, parser) of every command and subcommand, aliases once."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if sub.prog.split()[-1] == name:
                    yield from _commands(sub, path + (name,))


def _lines(key):
    v = EXAMPLES[key]
    return v if isinstance(v, list) else [v]


def test_every_command_has_an_example_in_its_help():
    commands = {" ".join(p): sub for p, sub in _commands(build_parser())}
    assert set(commands) == set(EXAMPLES), "a command without an example, or the reverse"
    for key, sub in commands.items():
        assert sub.epilog.startswith("example"), key
        assert all(line in sub.format_help() for line in _lines(key)), key


@pytest.mark.parametrize("key", sorted(EXAMPLES))
def test_each_example_parses_with_the_real_parser(key):
    for line in _lines(key):
        words = shlex.split(line, comments=True)
        assert words[0] == "graspsense" and " ".join(words[1:]).startswith(key)
        args = build_parser().parse_args(words[1:])  # SystemExit on a wrong option
        assert callable(args.func)


def test_every_option_has_help_of_its_own():
    missing = []
    for path, sub in _commands(build_parser()):
        for a in sub._actions:
            if a.help == argparse.SUPPRESS or isinstance(a, argparse._SubParsersAction):
                continue
            # a bounded option's range alone ("range 1 to 360, default 12") is not help
            if not a.help or a.help.startswith(("range ", "(default")):
                missing.append(f"{' '.join(path)} {a.option_strings or a.dest}")
    assert not missing, missing


def test_defaults_are_shown_once():
    p = build_parser()
    explore = dict(_commands(p))[("explore",)]
    helps = {a.dest: a.help for a in explore._actions}
    assert helps["policy"].endswith("(default: task)")
    assert helps["views"].endswith("(range 3 to 360, default 12)")
    assert "default" not in helps["force"]  # a flag's False is not a default worth saying
    assert helps["touch_rules"].count("default") == 1


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"graspsense {version()}"
    assert version() != "unknown"  # the suite runs on the installed package


def test_a_command_group_alone_names_its_commands(capsys):
    code, _, err = run(capsys, "sim")
    assert code == 2
    assert err.strip() == ("graspsense: error: 'graspsense sim' needs a command: one of "
                           "render, probe, trial (see 'graspsense sim --help')")
    code, _, err = run(capsys)
    assert code == 2 and "'graspsense' needs a command: one of explore, " in err
    assert "demo," not in err  # an alias is not listed twice


def test_demo_is_the_main_job_and_the_planar_demo_has_its_own_name():
    p = build_parser()
    assert p.parse_args(["demo"]).func is p.parse_args(["explore"]).func
    assert p.parse_args(["demo-planar"]).func.__name__ == "cmd_demo"


def test_the_fixture_shapes_are_the_fixtures_own():
    from graspsense.modeling.fixtures import OBJECTS
    from graspsense.planning.cli.modeling import FIXTURE_OBJECTS

    assert FIXTURE_OBJECTS == OBJECTS
