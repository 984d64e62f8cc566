"""The grasp command: plan a spatial grasp on a model, execute it with the hand, run the
trial."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    CONTACT_HELP,
    METHOD_HELP,
    SEED_HELP,
    TASK_HELP,
    Bounded,
    _add_force,
    _building,
    _check_out,
    _emit,
    _relocate,
    default_out,
)


def _grasp_model(args):
    """The object spec, the planning surface (object frame) and its parameterisation."""
    from graspsense.sim.objects import make_object

    spec = make_object(args.object)
    if args.model == "ground-truth":
        tris = spec.triangles
    else:
        from graspsense.modeling.spatial.patches import PatchModel

        pm = PatchModel.load(args.model)
        from graspsense.perception.dataset.runs import RUN_FILES, read_pose

        run = Path(args.model).resolve().parent.parent
        tris = pm.triangles
        if args.model_frame == "run" and (run / RUN_FILES["pose"]).exists():
            # perception writes patches in its run's world frame: back to the object frame
            X_OW = np.linalg.inv(read_pose(run))
            tris = tris @ X_OW[:3, :3].T + X_OW[:3, 3]
    param = spec.param if args.param == "auto" else args.param
    return spec, tris, param


def _trial(spec, g, out: Path, name: str):
    """The physics trial of a planned grasp (``trial.json`` and its figure); a grasp the
    hand cannot reach is not sent."""
    from graspsense.sim.trial import UnreachableGrasp, run_trial, trial_figure

    r = g.reach
    if r is None or not r.reachable:
        trial = {"held": False, "sent": False,
                 "reason": "the hand cannot reach the plan (not sent)"}
    else:
        try:
            res = run_trial(spec, g.points, g.normals, palm=(r.X_OH, r.assignment, r.joints))
            trial = dict(res.to_json(), sent=True)
            trial_figure(res, out / "figures" / "trial.png",
                         f"{name}: {'held' if res.held else 'not held'}")
        except UnreachableGrasp as exc:
            trial = {"held": False, "sent": False, "reason": str(exc)}
    write_text(out / "trial.json", json.dumps(clean_json(trial)) + "\n")
    return trial


def _trial_line(trial) -> str:
    """The trial's outcome for the text output ('' without a trial)."""
    if trial is None:
        return ""
    line = f"\n  trial: {'held' if trial['held'] else 'not held'}"
    return line if trial.get("sent", True) else f"{line} ({trial['reason']})"


def cmd_grasp(args):
    from graspsense.modeling.base.outdirs import run_name
    from graspsense.modeling.hand import HandSpec
    from graspsense.planning.spatial.grasp import grasp_figures, plan_spatial_grasp
    from graspsense.planning.spatial.scenario import SpatialScenario

    default_out(args, f"grasp-{run_name(args.object, args.seed)}")
    model_input = [] if args.model == "ground-truth" else [args.model]
    out = _check_out(args, "grasp", model_input)
    spec, tris, param = _grasp_model(args)
    hand = HandSpec(fingers=args.fingers)
    P = SpatialScenario.for_hand(hand, contact=args.contact, mu=args.mu, task=args.task,
                                 param=param).problem(tris)
    g = plan_spatial_grasp(P, hand, args.method, seed=args.seed, refine=args.refine,
                           time_limit=args.time_limit)
    q, r = g.quality, g.reach
    with _building(args, "grasp", inputs=model_input) as built:
        tmp = built.path
        write_text(tmp / "plan.jsonl",
                   "".join(json.dumps(clean_json(e)) + "\n" for e in g.trace))
        grasp_figures(P, g, hand, tmp / "figures", f"{args.object}, {args.method}")
        trial = None if args.no_trial else _relocate(_trial(spec, g, tmp, args.object),
                                                     tmp, out)
    payload = {
        "object": args.object, "method": args.method, "model": args.model,
        "contacts": [{"p_O": p.tolist(), "n_O": n.tolist()} for p, n in
                     zip(g.points, g.normals, strict=True)],
        "uv": g.uv.tolist(), "covered": q.covered, "sufficient": q.sufficient,
        "error2": q.error2, "epsilon": q.epsilon, "hand_index": g.hand_index,
        "reachable": None if r is None else r.reachable,
        "planning_time_s": g.plan_s,
        "trial": None if trial is None else {k: v for k, v in trial.items() if k != "trace"},
        "out": str(out)}
    text = (f"grasp {args.object} ({args.method}): "
            f"{'covered' if q.covered else 'not covered'}, "
            f"{'sufficient' if q.sufficient else 'not sufficient'}, epsilon {q.epsilon:.3f}, "
            f"planned in {g.plan_s:.2f} s")
    _emit(args, payload, text + _trial_line(trial), out)


def add_parsers(sub) -> None:
    """Add the subcommand grasp to the subparsers ``sub``."""
    gp = sub.add_parser("grasp", help="plan a spatial grasp on a model of a catalogue "
                                      "object, execute it with the hand, run the trial")
    gp.add_argument("--object", default="box:0.1,0.06,0.04",
                    help="the object (graspsense objects lists them)")
    gp.add_argument("--task", default="hypercube", help=TASK_HELP)
    gp.add_argument("--fingers", type=Bounded("fingers"), default=3,
                    help="fingers on the hand (each makes one contact)")
    gp.add_argument("--method", choices=["behaviours", "astar"], default="behaviours",
                    help=METHOD_HELP)
    gp.add_argument("--model", default="ground-truth",
                    help="ground-truth or a patch file (.npz)")
    gp.add_argument("--model-frame", choices=["run", "object"], default="run",
                    help="a patch file's frame: its run's world (default) or the object's")
    gp.add_argument("--param", choices=["auto", "prism", "spherical"], default="auto",
                    help="surface coordinates (u, v) on the model: spherical (azimuth and "
                    "polar angle from the centre, for star-shaped objects), prism (around "
                    "a vertical axis, for prisms and cylinders) or auto (the object's own)")
    gp.add_argument("--contact", choices=["frictionless", "friction", "soft"],
                    default="friction", help=CONTACT_HELP)
    gp.add_argument("--mu", type=Bounded("mu", True), default=0.5,
                    help="Coulomb friction coefficient")
    gp.add_argument("--time-limit", type=Bounded("time-limit", True), default=60.0,
                    help="A*: seconds")
    gp.add_argument("--refine", choices=["manipulability", "pka"], default="manipulability",
                    help="the palm refinement after a goal")
    gp.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    gp.add_argument("--no-trial", action="store_true", help="plan only")
    gp.add_argument("--out", help="folder for plan.jsonl, trial.json and figures/ (default "
                    "runs/grasp-<object>-<seed>; new, or an earlier grasp with --force)")
    _add_force(gp, "grasp")
    gp.add_argument("--json", action="store_true")
    gp.set_defaults(func=cmd_grasp)
