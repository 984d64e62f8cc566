"""What every command shares: the one-line usage error, the parser class, common options
and their parsing, and output (text or ``--json``)."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json

CONTACT_HELP = ("contact model: frictionless (a normal force only), friction (a Coulomb "
                "cone, --mu) or soft (the cone and a finger pad's moment, --gamma)")
TASK_HELP = ("the wrench task: 'hypercube' (every axis, both signs, unit magnitude), a "
             "signed axis such as +fz or -mz, a comma list of axes such as fx,fy (their "
             "hypercube), or a task JSON file; axes fx,fy,mz in the plane, fx,fy,fz,tx,ty,tz "
             "in 3-D (moments in units of moment / rho)")
METHOD_HELP = "behaviours (the wrench-space behaviours) or astar (the A* baseline)"
HARMONICS_HELP = "Fourier harmonics of the planning model: a whole number K, or 'exact'"
RULE_HELP = ("nested optimality: which contact moves next (steepest: the one whose move "
             "lowers the error fastest; least: the one whose own wrenches leave the "
             "largest error)")
SEED_HELP = "random seed (runs with the same seed repeat exactly)"
SHAPE_HELP = "square, lshape, triangle, circle, ngon:N, ellipse:A,B, or polygon with --vertices"


class UsageError(ValueError):
    """Bad input from the command line."""


class _Parser(argparse.ArgumentParser):
    """The parser of every command: one-line usage errors (exit 2), and an epilog (the
    command's example) shown as written."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def add_subparsers(self, **kwargs):
        self._commands = super().add_subparsers(**kwargs)
        return self._commands

    def error(self, message):  # one line, exit 2
        cmds = getattr(self, "_commands", None)
        if cmds is not None and message.startswith("the following arguments are required") \
                and (cmds.metavar or cmds.dest) in message:
            names = [n for n, sub in cmds.choices.items() if sub.prog.split()[-1] == n]
            message = (f"'{self.prog}' needs a command: one of {', '.join(names)} (see "
                       f"'{self.prog} --help')")
        self.exit(2, f"graspsense: error: {message}\n")


class Bounded:
    """An argparse ``type`` for an option with a range from
    :mod:`graspsense.modeling.base.limits`: a whole number (``OPTIONS[key]``) or, with
    ``real``, a finite number (``REALS[key]``), refused outside it with the range and
    where it is set."""

    def __init__(self, key: str, real: bool = False):
        from graspsense.modeling.base import limits

        self.key, self.real = key, real
        self.lo, self.hi = (limits.REALS if real else limits.OPTIONS)[key]
        self.__name__ = "number" if real else "whole number"

    @property
    def range_text(self) -> str:
        return f"{self.lo:g} to {self.hi:g}" if self.real else f"{self.lo} to {self.hi}"

    def __call__(self, text):
        table = "REALS" if self.real else "OPTIONS"
        want = f"a {'number' if self.real else 'whole number'} from {self.range_text}"
        try:
            v = float(text) if self.real else int(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"expected {want}, got '{text}'") from None
        if not (np.isfinite(v) and self.lo <= v <= self.hi):
            raise argparse.ArgumentTypeError(
                f"expected {want}, got '{text}' (limits: graspsense.modeling.base.limits."
                f"{table}['{self.key}'])")
        return v


JSON_HELP = "print the result as JSON on stdout instead of text"


def _shown_default(action) -> bool:
    d = action.default
    return (d is not None and d is not False and d is not argparse.SUPPRESS
            and "default" not in (action.help or "").lower())


def finish_help(parser, examples: dict, path: tuple = ()) -> None:
    """Complete the help of ``parser`` and all its subcommands: each bounded option's
    range and default, every other option's default, ``--json``'s shared text, and each
    subcommand's example from ``examples`` (keyed by the command words after
    ``graspsense``, e.g. ``"sim render"``) as its epilog."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if sub.prog.split()[-1] == name:  # an alias shares its parser: once
                    finish_help(sub, examples, path + (name,))
        elif isinstance(action.type, Bounded) and "range " not in (action.help or ""):
            extra = f"range {action.type.range_text}"
            if action.default is not None and action.default is not argparse.SUPPRESS:
                extra += f", default {action.default}"
            action.help = f"{action.help} ({extra})" if action.help else extra
        elif action.dest == "json" and not action.help:
            action.help = JSON_HELP
        elif action.option_strings and action.help and _shown_default(action):
            action.help = f"{action.help} (default: {action.default})"
    key = " ".join(path)
    if key in examples and not parser.epilog:
        lines = examples[key] if isinstance(examples[key], (list, tuple)) else [examples[key]]
        parser.epilog = "example" + ("s" if len(lines) > 1 else "") + ":\n" + "\n".join(
            f"  {line}" for line in lines)


def _add_shape(p, required=True):
    p.add_argument("--shape", required=required, help=SHAPE_HELP)
    p.add_argument("--vertices", help="JSON file {\"vertices\": [[x, y], ...]} for --shape polygon")


def _add_contact(p):
    p.add_argument("--contact", default="frictionless",
                   choices=["frictionless", "friction", "soft"], help=CONTACT_HELP)
    p.add_argument("--mu", type=Bounded("mu", True), default=0.5,
                   help="Coulomb friction coefficient")
    p.add_argument("--gamma", type=Bounded("gamma", True), default=0.1,
                   help="soft contact: the finger pad's half-width, in contour units")


def _add_out(p):
    p.add_argument("--json", action="store_true", help=JSON_HELP)
    p.add_argument("--plot", metavar="PATH", help="write a PNG figure here")


def _harmonics(text):
    if text is None:
        return None
    if str(text).lower() == "exact":
        return "exact"
    try:
        k = int(text)
    except ValueError as exc:
        raise UsageError(f"--harmonics must be a whole number or 'exact', got '{text}'") from exc
    return k


def _floats(text, what):
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as exc:
        raise UsageError(f"{what} must be a comma list of numbers, got '{text}'") from exc
    if not vals or not all(np.isfinite(vals)):
        raise UsageError(f"{what} must be a comma list of finite numbers, got '{text}'")
    return vals


def _contour(args):
    from graspsense.modeling.planar.contours import make_contour

    if args.vertices and args.shape.lower() != "polygon":
        raise UsageError("--vertices goes with --shape polygon")
    return make_contour(args.shape, args.vertices)


def _contact(args):
    from graspsense.modeling.planar.contacts import ContactModel

    return ContactModel(args.contact, args.mu, args.gamma)


def _problem(args, task_spec, contour=None, ranges=None):
    from graspsense.planning.planar.problem import Constraints, PlanarProblem, parse_arcs
    from graspsense.planning.tasks import parse_task

    contour = contour or _contour(args)
    task = parse_task(task_spec)
    spec = getattr(args, "inaccessible", None)
    arcs = parse_arcs(spec, contour.length) if spec else []
    cons = Constraints(contour.length, arcs, ranges)
    return PlanarProblem(contour, _contact(args), task, samples=args.samples,
                         harmonics=_harmonics(getattr(args, "harmonics", None)), constraints=cons)


def _emit(args, payload: dict, text: str, out=None):
    """Print the command's result: ``payload`` as strict JSON with ``--json`` (numpy
    values as numbers and lists, non-finite numbers as null), else ``text`` (and where
    the files went, when ``out`` is given)."""
    if args.json:
        print(json.dumps(clean_json(payload), indent=None, default=_jsonable,
                         allow_nan=False))
    else:
        print(text if out is None else f"{text}\n  written to {out}/")


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.floating | np.integer):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    raise TypeError(f"not JSON serialisable: {type(x)}")


def _triple(text, what):
    vals = _floats(text, what)
    if len(vals) != 3:
        raise UsageError(f"{what} must be three numbers X,Y,Z, got '{text}'")
    return vals


def parse_size(text):
    """``--size WxH``: whole numbers within :data:`graspsense.modeling.base.limits.OPTIONS`'
    width and height (8x8 to 4096x4096)."""
    from graspsense.modeling.base.limits import OPTIONS

    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError as exc:
        raise UsageError(f"--size must be WxH, got '{text}'") from exc
    (wlo, whi), (hlo, hhi) = OPTIONS["width"], OPTIONS["height"]
    if w < wlo or h < hlo:
        raise UsageError(f"--size must be at least {wlo}x{hlo}, got '{text}'")
    if w > whi or h > hhi:
        raise UsageError(f"--size must be at most {whi}x{hhi}, got '{text}' (limits: "
                         "graspsense.modeling.base.limits.OPTIONS)")
    return w, h


def _stderr_progress(args):
    import time as _time

    t0 = _time.perf_counter()

    def progress(msg):
        if not getattr(args, "json", False) or getattr(args, "verbose", False):
            print(f"[{_time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    return progress


def _load_obj(path):
    """A ground-truth mesh file's triangles (n, 3, 3), m (its own frame)."""
    from graspsense.modeling.base.files import read_mesh

    return read_mesh(path)


def _add_force(p, what="output"):
    p.add_argument("--force", action="store_true",
                   help=f"replace an earlier {what} at --out (it is kept as NAME.prev)")


def default_out(args, name: str) -> str:
    """``args.out``, or when it was not given ``runs/NAME`` (NAME made a folder name by
    :func:`graspsense.modeling.base.outdirs.safe_name`), set on ``args`` too."""
    from graspsense.modeling.base.outdirs import safe_name

    if args.out is None:
        args.out = str(Path("runs") / safe_name(name))
    return args.out


def _check_out(args, kind: str, inputs=()):
    """Refuse ``args.out`` up front, before the command's work (the same test
    :func:`_building` makes again when it starts writing)."""
    from graspsense.modeling.base.outdirs import check_out

    return check_out(args.out, kind, getattr(args, "force", False), inputs)


@contextmanager
def _building(args, kind: str, out=None, inputs=()):
    """Build the command's output folder (``out``, default ``args.out``) atomically with
    :func:`graspsense.modeling.base.outdirs.build_dir`, ``--force`` from ``args``; says
    on stderr where a replaced output went and which leftovers were cleared."""
    from graspsense.modeling.base.outdirs import build_dir

    with build_dir(args.out if out is None else out, kind,
                   force=getattr(args, "force", False), inputs=inputs) as built:
        yield built
    _say_built(f"{kind} output", built.previous, built.removed)


def _say_built(what: str, previous, removed) -> None:
    """On stderr: the leftovers a build cleared beside it, and where the earlier output it
    replaced (``what``, e.g. "run") went."""
    for r in removed or []:
        print(f"graspsense: removed {r}, left by a graspsense process that is gone",
              file=sys.stderr)
    if previous:
        print(f"graspsense: the earlier {what} is kept as {previous}", file=sys.stderr)


def _relocate(payload, tmp, final):
    """``payload`` with every string that names a path in ``tmp`` (the folder being
    built) naming the same path in ``final``."""
    a, b = str(tmp), str(final)
    if isinstance(payload, str):
        return b + payload[len(a):] if payload == a or payload.startswith(a + "/") else payload
    if isinstance(payload, dict):
        return {k: _relocate(v, tmp, final) for k, v in payload.items()}
    if isinstance(payload, list | tuple):
        return [_relocate(v, tmp, final) for v in payload]
    return payload
