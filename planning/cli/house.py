"""Housekeeping: ``graspsense clean``, which removes what graspsense processes that are
gone left behind (partial run folders, temporary files)."""

from __future__ import annotations

from pathlib import Path

from graspsense.planning.cli.common import UsageError, _emit


def _size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink())


def cmd_clean(args):
    """Find (and unless ``--dry-run``, remove) stale leftovers under the given folders."""
    from graspsense.modeling.base.outdirs import clean, stale_leftovers

    roots = [Path(p) for p in (args.paths or [".", "runs"])]
    for r in args.paths or []:
        if not Path(r).is_dir():
            raise UsageError(f"clean: {r} is not a folder")
    found = []
    for r in roots:
        if r.is_dir():
            found += [(p, _size(p)) for p in stale_leftovers(r, args.depth)]
    if not args.dry_run:
        gone = set()
        for r in roots:
            if r.is_dir():
                gone |= set(clean(r, args.depth))
        found = [(p, n) for p, n in found if p in gone]
    total = sum(n for _, n in found)
    verb = "would remove" if args.dry_run else "removed"
    lines = [f"clean: {verb} {len(found)} leftover(s), {total / 1e6:.1f} MB"]
    lines += [f"  {p} ({n / 1e6:.1f} MB)" for p, n in found]
    _emit(args, {"removed" if not args.dry_run else "would_remove": [str(p) for p, _ in found],
                 "bytes": total}, "\n".join(lines))


def add_parsers(sub) -> None:
    """Add the subcommand clean to the subparsers ``sub``."""
    c = sub.add_parser("clean", help="remove partial run folders and temporary files that "
                                     "killed graspsense processes left behind")
    c.add_argument("paths", nargs="*", help="folders to look in (default: . and runs)")
    c.add_argument("--depth", type=int, default=3, choices=range(0, 9), metavar="0..8",
                   help="how many folder levels below each to look (default 3)")
    c.add_argument("--dry-run", action="store_true", help="list, do not remove")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(func=cmd_clean)
