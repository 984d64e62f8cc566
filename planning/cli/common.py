"""What every command shares: the one-line usage error, the parser class, common options
and their parsing, and output (text or ``--json``)."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import contextmanager

import numpy as np

from graspsense.modeling.base.files import clean_json

SHAPE_HELP = "square, lshape, triangle, circle, ngon:N, ellipse:A,B, or polygon with --vertices"


class UsageError(ValueError):
    """Bad input from the command line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(2, f"graspsense: error: {message}\n")


def _add_shape(p, required=True):
    p.add_argument("--shape", required=required, help=SHAPE_HELP)
    p.add_argument("--vertices", help="JSON file {\"vertices\": [[x, y], ...]} for --shape polygon")


def _add_contact(p):
    p.add_argument("--contact", default="frictionless",
                   choices=["frictionless", "friction", "soft"])
    p.add_argument("--mu", type=float, default=0.5, help="friction coefficient (default 0.5)")
    p.add_argument("--gamma", type=float, default=0.1,
                   help="soft-contact patch half-width, contour units (default 0.1)")


def _add_out(p):
    p.add_argument("--json", action="store_true", help="machine-readable output")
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
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError as exc:
        raise UsageError(f"--size must be WxH, got '{text}'") from exc
    if w < 8 or h < 8:
        raise UsageError(f"--size must be at least 8x8, got '{text}'")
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
    for r in built.removed:
        print(f"graspsense: removed {r}, left by a graspsense process that is gone",
              file=sys.stderr)
    if built.previous is not None:
        print(f"graspsense: the earlier {kind} output is kept as {built.previous}",
              file=sys.stderr)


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
