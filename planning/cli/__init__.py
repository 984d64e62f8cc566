"""The ``graspsense`` command line.

Every command takes ``--json`` (machine-readable output on stdout) and ``--plot PATH``
(a PNG). Usage errors (unknown shape, bad numbers, unreadable file) print one line
``graspsense: error: ...`` on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import os
import sys

from graspsense.planning.cli import bench, grasp, loop, modeling, perception, planar, sim
from graspsense.planning.cli.common import UsageError, _Parser

__all__ = ["main", "build_parser", "run"]


def build_parser() -> argparse.ArgumentParser:
    """The ``graspsense`` parser: each command group adds its own subcommands."""
    p = _Parser(prog="graspsense", description="Active-sensing grasp planning: the planar core.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for group in (planar, modeling, sim, grasp, perception, bench, loop):
        group.add_parsers(sub)
    planar.add_demo(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "plot", None) is not None and not args.plot.lower().endswith(".png"):
        parser.error(f"--plot must name a .png file, got '{args.plot}'")
    try:
        args.func(args)
    except (UsageError, ValueError, OSError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"graspsense: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("graspsense: interrupted", file=sys.stderr)
        return 130
    return 0


def run() -> None:  # pragma: no cover - the console script
    """The ``graspsense`` command: :func:`main`, its return value the exit status. After
    Ctrl-C (130, the run directory already cleaned up) the process leaves at once:
    something in the interpreter's teardown (not pinned down; native libraries are
    loaded by then) turned that status into 1 about one time in three when the
    interrupt landed in the model build."""
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
