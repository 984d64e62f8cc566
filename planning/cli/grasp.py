"""The grasp command: plan a spatial grasp on a model, execute it with the hand, run the
trial."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    _emit,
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
        pose = Path(args.model).resolve().parent.parent / "ground_truth" / "pose.json"
        tris = pm.triangles
        if args.model_frame == "run" and pose.exists():
            # perception writes patches in its run's world frame: back to the object frame
            X_WO = np.asarray(json.loads(pose.read_text())["X_WO"], dtype=np.float64)
            X_OW = np.linalg.inv(X_WO)
            tris = tris @ X_OW[:3, :3].T + X_OW[:3, 3]
    from graspsense.planning.spatial.problem import default_param

    param = default_param(args.object) if args.param == "auto" else args.param
    return spec, tris, param


def cmd_grasp(args):
    from graspsense.modeling.hand import HandSpec
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.planning.spatial.figures import (
        contacts_figure,
        hand_figure,
        hand_index_figure,
        wrench_figure,
    )
    from graspsense.planning.spatial.problem import SpatialProblem
    from graspsense.planning.spatial.reach import reach
    from graspsense.planning.spatial.state_machine import Planner3DConfig, plan_grasp_3d
    from graspsense.planning.tasks import parse_task

    out = Path(args.out)
    spec, tris, param = _grasp_model(args)
    hand = HandSpec(fingers=args.fingers)
    task = parse_task(args.task, dim=6)
    P = SpatialProblem(tris, ContactModel3D(args.contact, mu=args.mu), task, param=param,
                       edge_margin=hand.tip_radius)
    P.v_range = P.side_band()
    cfg = Planner3DConfig(n_contacts=args.fingers, seed=args.seed, hand=hand,
                          refine=args.refine)
    t0 = time.perf_counter()
    if args.method == "behaviours":
        plan = plan_grasp_3d(P, cfg)
        uv, r = plan.uv, plan.reach
        trace, paths = plan.trace, plan.paths
        hidx, htrace = plan.hand_index, plan.hand_index_trace
    else:
        from graspsense.planning.spatial.astar import astar_plan_3d

        rng = np.random.default_rng(args.seed)
        start = np.array([P.sample(rng, j) for j in range(args.fingers)])
        a = astar_plan_3d(P, start, time_limit=args.time_limit)
        uv, r = a.uv, None
        trace = [{"method": "astar", "found": a.found, "reason": a.reason,
                  "expansions": a.expansions, "cost_m": a.cost, "t": a.time_s}]
        paths = [[tuple(x), tuple(y)] for x, y in zip(start.tolist(), uv.tolist(),
                                                       strict=True)]
        hidx, htrace = None, []
    plan_s = time.perf_counter() - t0
    h = P.surface(uv)
    if r is None and h.valid.all():
        r = reach(h.points, h.normals, hand)
    q = P.evaluate(uv)
    write_text(out / "plan.jsonl", "".join(json.dumps(clean_json(e)) + "\n" for e in trace))
    from types import SimpleNamespace

    view = SimpleNamespace(points=h.points, normals=h.normals, paths=paths, quality=q)
    contacts_figure(P, view, out / "figures" / "contacts.png",
                    f"{args.object}, {args.method}: "
                    f"{'sufficient' if q.sufficient else 'not sufficient'}")
    wrench_figure(q, task, out / "figures" / "wrench.png")
    if r is not None:
        hand_figure(P, h.points, h.normals, r.X_OH, hand, r.joints,
                    out / "figures" / "hand.png",
                    f"palm pose ({'reachable' if r.reachable else 'unreachable'})")
    if htrace:
        hand_index_figure(htrace, out / "figures" / "hand_index.png")
    trial = None
    if not args.no_trial:
        from graspsense.sim.trial import UnreachableGrasp, run_trial, trial_figure

        if r is None or not r.reachable:
            trial = {"held": False, "sent": False,
                     "reason": "the hand cannot reach the plan (not sent)"}
        else:
            try:
                res = run_trial(spec, h.points, h.normals, palm=(r.X_OH, r.assignment))
                trial = dict(res.to_json(), sent=True)
                trial_figure(res, out / "figures" / "trial.png",
                             f"{args.object}: {'held' if res.held else 'not held'}")
            except UnreachableGrasp as exc:
                trial = {"held": False, "sent": False, "reason": str(exc)}
        write_text(out / "trial.json", json.dumps(clean_json(trial)) + "\n")
    payload = {
        "object": args.object, "method": args.method, "model": args.model,
        "contacts": [{"p_O": p.tolist(), "n_O": n.tolist()} for p, n in
                     zip(h.points, h.normals, strict=True)],
        "uv": uv.tolist(), "covered": q.covered, "sufficient": q.sufficient,
        "error2": q.error2, "epsilon": q.epsilon, "hand_index": hidx,
        "reachable": None if r is None else r.reachable,
        "planning_time_s": plan_s,
        "trial": None if trial is None else {k: v for k, v in trial.items() if k != "trace"},
        "out": str(out)}
    text = (f"grasp {args.object} ({args.method}): "
            f"{'covered' if q.covered else 'not covered'}, "
            f"{'sufficient' if q.sufficient else 'not sufficient'}, epsilon {q.epsilon:.3f}, "
            f"planned in {plan_s:.2f} s")
    if trial is not None:
        text += f"\n  trial: {'held' if trial['held'] else 'not held'}"
        if not trial.get("sent", True):
            text += f" ({trial['reason']})"
    _emit(args, clean_json(payload), text + f"\n  written to {out}/")


def add_parsers(sub) -> None:
    gp = sub.add_parser("grasp", help="plan a spatial grasp on a model of a catalogue "
                                      "object, execute it with the hand, run the trial")
    gp.add_argument("--object", default="box:0.1,0.06,0.04")
    gp.add_argument("--task", default="hypercube", help="6-D task (moments in units of "
                    "moment / rho)")
    gp.add_argument("--fingers", type=int, default=3)
    gp.add_argument("--method", choices=["behaviours", "astar"], default="behaviours")
    gp.add_argument("--model", default="ground-truth",
                    help="ground-truth or a patch file (.npz)")
    gp.add_argument("--model-frame", choices=["run", "object"], default="run",
                    help="a patch file's frame: its run's world (default) or the object's")
    gp.add_argument("--param", choices=["auto", "prism", "spherical"], default="auto")
    gp.add_argument("--contact", choices=["frictionless", "friction", "soft"],
                    default="friction")
    gp.add_argument("--mu", type=float, default=0.5)
    gp.add_argument("--time-limit", type=float, default=60.0, help="A*: seconds")
    gp.add_argument("--refine", choices=["manipulability", "pka"], default="manipulability",
                    help="the palm refinement after a goal")
    gp.add_argument("--seed", type=int, default=0)
    gp.add_argument("--no-trial", action="store_true", help="plan only")
    gp.add_argument("--out", required=True)
    gp.add_argument("--json", action="store_true")
    gp.set_defaults(func=cmd_grasp)
