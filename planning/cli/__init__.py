"""The ``graspsense`` command line.

Every command takes ``--json`` (machine-readable output on stdout). Bad input (unknown
shape, a number out of its range, an unreadable or malformed file, an ``--out`` that
would cost the user something) prints one line ``graspsense: error: ...`` on stderr and
exits with code 2. Anything unexpected prints one line naming it and a hint to rerun
with ``graspsense --debug ...`` for the traceback, and exits with code 1. Ctrl-C exits
with 130 and SIGTERM with 143, each after the output being built is removed.
"""

from __future__ import annotations

import argparse
import os
import sys

from graspsense.modeling.base.outdirs import Terminated
from graspsense.planning.cli import (
    bench,
    grasp,
    house,
    loop,
    modeling,
    perception,
    planar,
    sim,
    view,
)
from graspsense.planning.cli.common import UsageError, _Parser, finish_help
from graspsense.planning.cli.examples import EXAMPLES

__all__ = ["main", "build_parser", "run", "version"]

DESCRIPTION = (
    "Active-sensing grasp planning for multifingered hands: a simulated camera looks at an "
    "unknown object, perception builds a model of triangle patches, touch refines it, and "
    "grasp behaviours plan in wrench space until a grasp holds in a physics trial. "
    "'graspsense explore' runs all of it on one object (the main job); each stage also "
    "has a command of its own.")


def build_parser() -> argparse.ArgumentParser:
    """The ``graspsense`` parser: each command group adds its own subcommands."""
    p = _Parser(prog="graspsense", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"graspsense {version()}")
    p.add_argument("--debug", action="store_true",
                   help="show the Python traceback of an unexpected error")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser,
                           metavar="COMMAND", title="commands")
    for group in (loop, view, perception, grasp, sim, modeling, planar, bench, house):
        group.add_parsers(sub)
    planar.add_demo(sub)
    finish_help(p, EXAMPLES)
    return p


def version() -> str:
    """The installed package's version (``pyproject.toml``'s), or ``unknown`` when the
    source is imported without being installed."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _version

    try:
        return _version("graspsense")
    except PackageNotFoundError:
        return "unknown"


def _on_sigterm(signum, frame):
    raise Terminated


def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip()
    return msg.splitlines()[0][:500] if msg else type(exc).__name__


def main(argv=None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit status
    (module doc)."""
    import signal
    import threading

    parser = build_parser()
    try:  # argparse leaves through SystemExit: its usage errors (2), --help (0)
        args = parser.parse_args(argv)
        if getattr(args, "plot", None) is not None and not args.plot.lower().endswith(".png"):
            parser.error(f"--plot must name a .png file, got '{args.plot}'")
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        args.func(args)
    except (UsageError, ValueError, OSError) as exc:
        print(f"graspsense: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Terminated:
        print("graspsense: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("graspsense: interrupted", file=sys.stderr)
        return 130
    except (Exception, RecursionError, MemoryError) as exc:
        if args.debug:
            raise
        print(f"graspsense: unexpected error: {type(exc).__name__}: {_one_line(exc)} (rerun "
              "as 'graspsense --debug ...' for the traceback)", file=sys.stderr)
        return 1
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    return 0


def run() -> None:  # pragma: no cover - the console script
    """The ``graspsense`` command: :func:`main`, its return value the exit status. After
    Ctrl-C or SIGTERM (130 or 143, the run directory already cleaned up) the process
    leaves at once:
    something in the interpreter's teardown (not pinned down; native libraries are
    loaded by then) turned that status into 1 about one time in three when the
    interrupt landed in the model build."""
    code = main()
    if code in (130, 143):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
