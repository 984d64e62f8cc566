"""The modeling commands: fixture (vision-like patches and synthetic touches) and model
(touches into a patch model, the force model kept current)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    CONTACT_HELP,
    SEED_HELP,
    Bounded,
    UsageError,
    _add_force,
    _building,
    _check_out,
    _emit,
    _load_obj,
    _relocate,
    default_out,
)


def cmd_fixture(args):
    """A vision-like patch model and synthetic touches from a ground-truth object."""
    from graspsense.modeling.base.outdirs import run_name

    default_out(args, f"fixture-{run_name(args.object, args.seed)}")
    from graspsense.modeling.base.files import write_obj
    from graspsense.modeling.fixtures import (
        in_notch,
        object_mesh,
        synthetic_touches,
        vision_like_model,
    )
    from graspsense.perception.dataset.touches import Touch, write_touches

    _check_out(args, "fixture")
    truth = object_mesh(args.object)
    model = vision_like_model(truth, perturb=args.perturb * 1e-3, seed=args.seed)
    region = in_notch if args.region == "inner-corner" else None
    if region is not None and args.object != "lshape":
        raise UsageError("--region inner-corner goes with --object lshape")
    out = Path(args.out)
    pts, nrm = synthetic_touches(truth, args.touches, seed=args.seed + 1, region=region)
    touches = [Touch(float(k), p + 0.05 * n, -n, True, p, n, 1.0, "synthetic")
               for k, (p, n) in enumerate(zip(pts, nrm, strict=True))]
    with _building(args, "fixture") as built:
        model.save(built.path / "patches.npz")
        write_touches(built.path / "touches.jsonl", touches)
        write_obj(built.path / "ground_truth.obj", truth)
    payload = {"object": args.object, "patches": len(model), "touches": len(touches),
               "files": [str(out / f) for f in ("patches.npz", "touches.jsonl",
                                                "ground_truth.obj")]}
    _emit(args, payload, f"fixture {args.object}: {len(model)} vision-like patches, "
                         f"{len(touches)} touches, in {out}/")


def _check_near(patches, touches, where) -> None:
    """Refuse a touch farther from every patch than the model's own size (the diagonal of
    its bounding box): it cannot be a touch of the object the model is of."""
    from graspsense.modeling.base.geometry import point_triangle_distance

    v = patches.triangles.reshape(-1, 3)
    size = float(np.linalg.norm(np.ptp(v, axis=0)))
    for k, t in enumerate(touches):
        if t.hit:
            d = float(point_triangle_distance(t.point, patches.triangles).min())
            if d > size:
                raise UsageError(f"{where}: touch {k} lies {d:.3g} m from the patch model, "
                                 f"more than the model's size ({size:.3g} m): not a touch "
                                 "of this object")


def cmd_model(args):
    """Integrate touches one by one with the 3-D force model kept current."""
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.refine import parse_pair, write_refinement
    from graspsense.perception.dataset.touches import read_touches

    inputs = [p for p in (args.patches, args.touches, args.truth) if p]
    default_out(args, f"model-{Path(args.patches).resolve().parent.name or 'patches'}")
    _check_out(args, "model", inputs)
    from graspsense.modeling.base.limits import OPTIONS

    harm = parse_pair(args.harmonics, "--harmonics", OPTIONS["harmonics"])
    grid = parse_pair(args.grid, "--grid", OPTIONS["grid"])
    patches = PatchModel.load(args.patches)
    if len(patches) == 0:
        raise UsageError(f"patch file {args.patches} holds no patches")
    touches = read_touches(args.touches) if args.touches else []
    hits = [t for t in touches if t.hit]
    _check_near(patches, touches, args.touches)
    truth = _load_obj(args.truth) if args.truth else None
    out = Path(args.out)
    contact = ContactModel3D(args.contact, args.mu, args.edges)
    with _building(args, "model", inputs=inputs) as built:
        payload = _relocate(write_refinement(
            patches, np.array([t.point for t in hits]).reshape(-1, 3),
            np.array([t.normal for t in hits]).reshape(-1, 3), built.path, truth, args.param,
            grid, harm, contact, len(touches) - len(hits)), built.path, out)
        write_text(built.path / "model.json", json.dumps(clean_json(payload)) + "\n")
    kinds, metrics = payload["kinds"], payload["metrics"]
    lines = [f"model: {payload['patches_before']} -> {payload['patches_after']} patches "
             f"after {len(hits)} touches ({kinds['reposition']} repositioned, "
             f"{kinds['subdivide']} subdivided, {kinds['new']} new); force model "
             f"{grid[0]}x{grid[1]} grid, {harm[0]}x{harm[1]} harmonics"]
    if metrics:
        lines.append(f"  Chamfer {metrics['before']['chamfer_m'] * 1e3:.2f} mm -> "
                     f"{metrics['after']['chamfer_m'] * 1e3:.2f} mm")
    lines.append(f"  written to {out}/ (model/, figures/)")
    _emit(args, payload, "\n".join(lines))


#: the fixture's shapes (``graspsense.modeling.fixtures.OBJECTS``, which the suite checks;
#: not imported here, so that ``--help`` loads no geometry)
FIXTURE_OBJECTS = ("lshape", "square", "hexprism", "box", "cube", "sphere")


def add_parsers(sub) -> None:
    """Add the subcommands fixture and model to the subparsers ``sub``."""
    fx = sub.add_parser("fixture", help="vision-like patches and synthetic touches from a "
                                        "ground-truth object")
    fx.add_argument("--object", default="lshape", choices=FIXTURE_OBJECTS,
                    help="the fixture's own shapes (not the workcell catalogue): lshape and "
                         "square prisms, a hexagonal prism, a box, a cube, a sphere")
    fx.add_argument("--touches", type=Bounded("fixture_touches"), default=20,
                    help="synthetic touches drawn from the true surface")
    fx.add_argument("--perturb", type=Bounded("perturb", True), default=3.0,
                    help="patch offsets up to this (mm)")
    fx.add_argument("--region", choices=["all", "inner-corner"], default="all",
                    help="where the synthetic touches land")
    fx.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    fx.add_argument("--out", help="folder for the fixture (default "
                    "runs/fixture-<object>-<seed>; new, or an "
                    "earlier fixture with --force)")
    _add_force(fx, "fixture")
    fx.add_argument("--json", action="store_true")
    fx.set_defaults(func=cmd_fixture)

    mo = sub.add_parser("model", help="integrate touches into a patch model, force model "
                                      "kept current")
    mo.add_argument("--patches", required=True, help="patches .npz")
    mo.add_argument("--touches", help="touches.jsonl")
    mo.add_argument("--harmonics", default="8x8", help="MxN (default 8x8)")
    mo.add_argument("--grid", default="64x32", help="UxV cells (default 64x32)")
    mo.add_argument("--param", default="spherical", choices=["spherical", "prism"],
                    help="surface coordinates (u, v) on the model: spherical (azimuth and "
                    "polar angle from the centre, for star-shaped objects), prism (around "
                    "a vertical axis, for prisms and cylinders)")
    mo.add_argument("--contact", default="frictionless",
                    choices=["frictionless", "friction", "soft"], help=CONTACT_HELP)
    mo.add_argument("--mu", type=Bounded("mu", True), default=0.5,
                    help="Coulomb friction coefficient")
    mo.add_argument("--edges", type=Bounded("edges"), default=8, help="friction cone edges")
    mo.add_argument("--truth", help="ground-truth mesh (OBJ/STL) for Chamfer and F-score")
    mo.add_argument("--out", help="folder for model/, figures/ and model.json (default "
                    "runs/model-<the patches' folder>; new, or an earlier model with --force)")
    _add_force(mo, "model")
    mo.add_argument("--json", action="store_true")
    mo.set_defaults(func=cmd_model)
