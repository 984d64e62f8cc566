"""The closed loop's commands: explore, replay and sweep."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from graspsense.planning.cli.common import (
    SEED_HELP,
    TASK_HELP,
    Bounded,
    _emit,
    _say_built,
    _stderr_progress,
    parse_size,
)

#: ``--known-surface-mm``'s default: the agent's (the fingertip's radius), in mm.
KNOWN_SURFACE_MM = 8.0
#: ``--trust-mm`` and ``--touch-floor-mm``'s defaults: the agent's, in mm.
TRUST_MM = 2.5
TOUCH_FLOOR_MM = 1.0


def _agent_config(args):
    from graspsense.planning.loop.agent import AgentConfig

    return AgentConfig(touches=args.touches, policy=args.policy, trust=args.trust_mm * 1e-3,
                       trials=args.trials, fingers=args.fingers, task=args.task,
                       seed=args.seed, touch_rules=args.touch_rules,
                       contours=not args.no_contours, fallback=not args.no_fallback,
                       trusted_first=not args.no_trusted_first,
                       known_surface=args.known_surface_mm * 1e-3,
                       touch_floor=args.touch_floor_mm * 1e-3)


def _wrapped(text: str, indent: str = "  ") -> str:
    import textwrap

    return textwrap.fill(text, width=90, initial_indent=indent, subsequent_indent=indent)


def _trials(summary: dict) -> list:
    """The trials of the run just written (its ``trial.json``), for the headline."""
    from graspsense.modeling.base.files import read_json

    path = Path(summary["report"]).parent / "trial.json"
    return read_json(path, "trial record")["trials"] if path.is_file() else []


def cmd_explore(args):
    from graspsense.planning.loop.explore import DEFAULT_OBJECT, explore
    from graspsense.planning.loop.report import headline

    obj = args.object or DEFAULT_OBJECT
    s = explore(obj, out=args.out, views=args.views, seed=args.seed,
                config=_agent_config(args), size=parse_size(args.size),
                progress=_stderr_progress(args), force=args.force, frame=args.frame)
    _say_built("run", s.get("previous"), s.get("removed"))
    tm = s["timings_s"]

    def mm(x):
        return "-" if x is None else f"{x * 1e3:.2f} mm"

    shares = ", ".join(f"{k} {v * 100:.0f}%" for k, v in s["time_share"].items())
    text = (f"explore {obj} (seed {args.seed}, policy {args.policy}):\n"
            f"{_wrapped(headline(s, _trials(s)))}\n"
            f"  reconstruction Chamfer: {mm(s['chamfer_before_m'])} before touch, "
            f"{mm(s['chamfer_after_m'])} after; near the contacts "
            f"{mm(s['near_chamfer_before_m'])} -> {mm(s['near_chamfer_after_m'])}\n"
            f"  touches: {s['touches_used']} of {s['touch_budget']} probes, "
            f"{s['grasp_contacts']} grasp contacts; plan "
            f"{'trusted' if s['trusted'] else 'not trusted'}\n"
            f"  grasp: {'covered' if s['covered'] else 'not covered'}, "
            f"{'sufficient' if s['sufficient'] else 'not sufficient'}, epsilon "
            f"{s['epsilon'] if s['epsilon'] is None else round(s['epsilon'], 4)}\n"
            f"  trial: {'held' if s['held'] else 'not held'} after {s['trials']} trial(s)\n"
            f"  wall time {tm['wall_s']:.1f} s ({shares})\n"
            f"  report: {s['report']}")
    _emit(args, s, text)


def cmd_replay(args):
    from graspsense.planning.loop.agent import Divergence
    from graspsense.planning.loop.explore import replay

    try:
        s = replay(args.run, out=args.out, progress=_stderr_progress(args), force=args.force)
    except Divergence as exc:
        print(f"graspsense: replay diverges: {str(exc).splitlines()[0]}", file=sys.stderr)
        raise SystemExit(1) from exc
    if "steps" in s:
        text = (f"replay of {args.run}: reproduced {s['steps']} steps, {s['touches']} "
                f"touches, the plan and the trial record ({'held' if s['held'] else 'not held'})"
                f"\n  written to {s['out']}/")
    else:
        text = (f"replay of the dataset {args.run}: {s['frames']} frames, {s['patches']} "
                f"patches ({s.get('contour_patches', 0)} from the contour generators, "
                f"{s['hull_patches']} from the hull)\n  written to {s['out']}/")
    _emit(args, s, text)


def _object_list(text: str) -> list:
    """Objects of ``--objects``: split on ';' when there is one, else on ',' with the
    numbers of a spec (``box:0.1,0.06,0.04``) kept with their object."""
    if ";" in text:
        return [o.strip() for o in text.split(";") if o.strip()]
    out: list = []
    for piece in (x.strip() for x in text.split(",")):
        if not piece:
            continue
        if out and re.match(r"^[-+.\d]", piece) and ":" in out[-1]:
            out[-1] += "," + piece
        else:
            out.append(piece)
    return out


def cmd_sweep(args):
    from graspsense.planning.loop.sweep import sweep

    objects = _object_list(args.objects)
    policies = [p.strip() for p in args.policy.split(",") if p.strip()]
    settings = {"touches": args.touches, "views": args.views, "size": list(parse_size(args.size)),
                "trust": args.trust_mm * 1e-3, "task": args.task,
                "touch_rules": args.touch_rules}
    if args.no_contours:  # only then, so that the default's run names stay as they were
        settings["contours"] = False
    if args.no_fallback:
        settings["fallback"] = False
    if args.no_trusted_first:
        settings["trusted_first"] = False
    if args.known_surface_mm != KNOWN_SURFACE_MM:
        settings["known_surface"] = args.known_surface_mm * 1e-3
    if args.touch_floor_mm != TOUCH_FLOOR_MM:
        settings["touch_floor"] = args.touch_floor_mm * 1e-3
    r = sweep(objects, args.seeds, policies, out=args.out, workers=args.workers, ray=args.ray,
              settings=settings, progress=_stderr_progress(args))
    lines = [f"sweep: {len(r['rows'])} runs ({r['backend']}) in {args.out}/"]
    for p, b in r["by_policy"].items():
        near = b["median_near_chamfer_after_m"]
        lines.append(f"  {p:12s} held {b['held']}/{b['runs']}, median touches to hold "
                     f"{b['median_touches_to_hold']}, median near-contact Chamfer "
                     f"{'-' if near is None else round(near * 1e3, 3)} mm")
    failed = [x for x in r["rows"] if x["status"] == "failed"]
    for x in failed:
        lines.append(f"  failed: {x['name']}: {x['error']}")
    _emit(args, r, "\n".join(lines))


def loop_options(x, touches: int = 8) -> None:
    """The options explore and sweep share, added to the parser ``x``."""
    x.add_argument("--task", default="hypercube", help=TASK_HELP)
    x.add_argument("--views", type=Bounded("orbit_views"), default=12,
                   help="camera views (one orbit)")
    x.add_argument("--touches", type=Bounded("touches"), default=touches, help="probe budget")
    x.add_argument("--size", default="640x480", help="image width x height, pixels")
    x.add_argument("--touch-rules", choices=["local", "literal"], default="local",
                   help="how a touch changes the model: local (a surface estimate in a "
                        "window around the touch) or literal (the seed's reposition, "
                        "subdivide and new-triangle rules: the baseline)")
    x.add_argument("--no-contours", action="store_true",
                   help="perceive without the silhouettes' contour generators (the "
                        "model as before they were meshed into it)")
    x.add_argument("--no-fallback", action="store_true",
                   help="send only a plan that is covered and sufficient on the model "
                        "(by default, when none is, the planner's best contacts that "
                        "the hand closes on are sent, as 'graspsense grasp' does)")
    x.add_argument("--no-trusted-first", action="store_true",
                   help="touch before trying a plan on the surface the model already "
                        "knows within --trust-mm (by default an untrusted first plan "
                        "is planned once more there, and a reachable goal there goes "
                        "to its trial untouched)")
    x.add_argument("--known-surface-mm", type=Bounded("known-surface-mm", True),
                   default=KNOWN_SURFACE_MM,
                   help="before a trial, a plan with a contact where the model is "
                        "uncertain by more than this (mm) is planned once more on the "
                        "surface known within it, and sent if it is a reachable goal "
                        "(default: the fingertip's radius; 0 turns it off)")
    x.add_argument("--trust-mm", type=Bounded("trust-mm", True), default=TRUST_MM,
                   help="model uncertainty at the contacts under which a plan is "
                        "trusted and goes to its trial without more touches (mm)")
    x.add_argument("--touch-floor-mm", type=Bounded("touch-floor-mm", True),
                   default=TOUCH_FLOOR_MM,
                   help="the task policy touches a planned contact, or a patch near "
                        "the contacts, only where the model's uncertainty is above "
                        "this (mm)")


def add_parsers(sub) -> None:
    """Add the subcommands explore, replay and sweep to the subparsers ``sub``."""
    ex = sub.add_parser("explore", aliases=["demo"],
                        help="the main job: sense, model, plan and touch until a grasp "
                             "holds, into a run directory (also: demo)")
    ex.add_argument("--object", help="catalogue name or mesh file (default: cube)")
    ex.add_argument("--frame", type=float, default=None, metavar="FILL",
                    help="frame the object: look once, then place the orbit so that the "
                         "object spans FILL of the frame's smaller side, in (0, 1] "
                         "(default: the fixed orbit, 0.35 m out)")
    loop_options(ex)
    ex.add_argument("--policy", choices=["task", "uncertainty", "random", "even"],
                    default="task", help="where to touch")
    ex.add_argument("--trials", type=Bounded("trials"), default=2,
                    help="physics trials (a failed one is re-planned with the grasp's "
                         "contacts integrated)")
    ex.add_argument("--fingers", type=Bounded("fingers"), default=3,
                    help="fingers on the hand (each makes one contact)")
    ex.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    ex.add_argument("--out", help="run directory (default runs/<object>-<seed>; an earlier "
                    "run there is replaced only with --force)")
    ex.add_argument("--force", action="store_true",
                    help="replace an earlier run at --out (it is kept as NAME.prev)")
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(func=cmd_explore)
    rp = sub.add_parser("replay", help="re-run a recorded run without pybullet and check it "
                                       "(or perceive a NeRF-style dataset)")
    rp.add_argument("run", help="run directory, or a folder with transforms.json and images")
    rp.add_argument("--out", help="where to write (default RUN-replay; never the run or a "
                    "folder inside or around it)")
    rp.add_argument("--force", action="store_true",
                    help="replace an earlier replay at --out (it is kept as NAME.prev)")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(func=cmd_replay)
    sw = sub.add_parser("sweep", help="many exploration runs in parallel (process pool or Ray)")
    sw.add_argument("--objects", required=True,
                    help="comma list of objects (use ';' between objects whose names have "
                         "commas, e.g. 'box:0.1,0.06,0.04;cube')")
    sw.add_argument("--seeds", type=Bounded("seeds"), required=True, help="seeds 0..N-1 per object")
    sw.add_argument("--policy", default="task", help="comma list of touch policies")
    loop_options(sw)
    sw.add_argument("--workers", type=Bounded("workers"), default=2, help="local worker processes")
    sw.add_argument("--ray", metavar="ADDRESS",
                    help="run on Ray: a cluster address, or 'local' to start one")
    sw.add_argument("--out", default="runs/sweep", help="sweep directory (resumable)")
    sw.add_argument("--json", action="store_true")
    sw.set_defaults(func=cmd_sweep)
