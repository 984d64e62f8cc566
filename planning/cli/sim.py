"""The workcell's commands: objects, and sim render, probe and trial."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    SEED_HELP,
    Bounded,
    UsageError,
    _add_force,
    _building,
    _check_out,
    _emit,
    _floats,
    _Parser,
    _say_built,
    _triple,
    default_out,
    parse_size,
)


def cmd_objects(args):
    from graspsense.sim.objects import catalogue

    cat = catalogue()
    _emit(args, {"objects": cat}, "\n".join(f"  {k:<20} {v}" for k, v in cat.items()))


def parse_elevations(text: str) -> tuple:
    """``--elevation DEG,...`` as a tuple of degrees within the workcell's range."""
    from graspsense.modeling.base.limits import REALS

    elev = tuple(_floats(text, "--elevation"))
    lo, hi = REALS["elevation"]
    if not all(lo <= e <= hi for e in elev):
        raise UsageError(f"--elevation must be degrees from {lo:g} to {hi:g}, got '{text}'")
    return elev


def cmd_sim_render(args):
    from graspsense.modeling.base.outdirs import run_name
    from graspsense.sim.camera import poses_from_file
    from graspsense.sim.record import render_run

    default_out(args, f"render-{run_name(args.object, args.seed)}")
    _check_out(args, "render")
    size = parse_size(args.size)
    elev = parse_elevations(args.elevation)
    poses = poses_from_file(args.poses) if args.poses else None
    if args.views < 1:
        raise UsageError(f"--views must be >= 1, got {args.views}")
    framing = None
    if args.frame is not None:
        if poses is not None:
            raise UsageError("--frame places the orbit itself; leave out --poses")
        from graspsense.perception.hull.framing import check_fill
        from graspsense.planning.loop.worlds import framed_poses

        check_fill(args.frame, "--frame")

        poses, framing = framed_poses(args.object, args.views, elev, size, args.fov,
                                      args.seed, args.frame)

    def progress(msg):
        if not args.json:
            print(msg, file=sys.stderr, flush=True)

    summary = render_run(args.object, args.out, views=args.views, radius=args.radius,
                         elevations=elev, size=size, fov=args.fov, markings=args.markings,
                         seed=args.seed, poses=poses, progress=progress,
                         touches=args.touches, force=args.force)
    if framing is not None:
        summary["framing"] = framing.to_json()
    _say_built("run", summary.get("previous"), summary.get("removed"))
    _emit(args, summary, f"rendered {summary['frames']} frames of {args.object} "
                         f"({size[0]}x{size[1]}, {summary['render_s_per_frame'] * 1e3:.0f} "
                         f"ms/frame) into {args.out}/; contact sheet "
                         f"{Path(args.out) / 'figures' / 'contact_sheet.png'}")


def cmd_sim_probe(args):
    from graspsense.sim.engine import Session
    from graspsense.sim.objects import make_object, spawn
    from graspsense.sim.probe import ProbeNoise, probe

    origin = _triple(args.origin, "--origin")
    toward = _triple(args.toward, "--toward")
    noise = ProbeNoise(args.sigma_p, np.radians(args.sigma_n_deg), args.sigma_f)
    with Session() as s:
        body = spawn(s, make_object(args.object), fixed=True)
        t = probe(s, body, origin, toward, mode=args.mode, reach=args.reach, force=args.force,
                  noise=noise, rng=np.random.default_rng(args.seed), reason="cli")
    print(json.dumps(clean_json(t.to_json()), allow_nan=False))


def cmd_sim_trial(args):
    from graspsense.sim.objects import make_object
    from graspsense.sim.trial import check_grasp, read_grasp, run_trial, trial_figure

    if args.out:
        _check_out(args, "trial", [args.grasp])
    pts, nrm = read_grasp(args.grasp)
    spec = make_object(args.object)
    check_grasp(spec, pts, nrm, f"grasp file {args.grasp}")
    res = run_trial(spec, pts, nrm)
    payload = res.to_json()
    if args.out:
        with _building(args, "trial", inputs=[args.grasp]) as built:
            write_text(built.path / "trial.json", json.dumps(payload) + "\n")
            trial_figure(res, built.path / "figures" / "trial.png",
                         f"{args.object}: {'held' if res.held else 'not held'}")
    print(json.dumps(clean_json({k: v for k, v in payload.items() if k != "trace"}),
                     allow_nan=False))


def add_parsers(sub) -> None:
    """Add the subcommands objects and sim (render, probe, trial) to the subparsers ``sub``."""
    ob = sub.add_parser("objects", help="the workcell's object catalogue")
    ob.add_argument("--json", action="store_true")
    ob.set_defaults(func=cmd_objects)

    si = sub.add_parser("sim", help="the simulated workcell")
    ssub = si.add_subparsers(dest="sim_command", required=True, parser_class=_Parser,
                             metavar="COMMAND", title="commands")
    sr = ssub.add_parser("render", help="render an object from a camera path into a run")
    sr.add_argument("--object", required=True, help="catalogue name or mesh file")
    sr.add_argument("--views", type=Bounded("views"), default=12, help="views per elevation")
    sr.add_argument("--radius", type=Bounded("radius", True), default=0.35, help="orbit radius (m)")
    sr.add_argument("--elevation", default="25", help="elevations in degrees, DEG,...")
    sr.add_argument("--poses", help="camera poses JSON instead of an orbit")
    sr.add_argument("--frame", type=float, default=None, metavar="FILL",
                    help="frame the object: look once, then place the orbit (radius and "
                         "centre, replacing --radius) so that the object spans FILL of the "
                         "frame's smaller side, in (0, 1]")
    sr.add_argument("--size", default="640x480", help="WxH pixels")
    sr.add_argument("--fov", type=Bounded("fov", True), default=45.0,
                    help="vertical field of view (deg)")
    sr.add_argument("--markings", action="store_true", help="paint stripes on the object")
    sr.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    sr.add_argument("--touches", type=Bounded("touches"), default=0,
                    help="also record this many seeded probe touches")
    sr.add_argument("--out", help="run folder (default runs/render-<object>-<seed>; new, "
                    "or an earlier render with --force)")
    _add_force(sr, "render run")
    sr.add_argument("--json", action="store_true")
    sr.set_defaults(func=cmd_sim_render)
    sp = ssub.add_parser("probe", help="touch the object along a ray (JSON out)")
    sp.add_argument("--object", required=True, help="catalogue name or mesh file")
    sp.add_argument("--origin", required=True, help="X,Y,Z (m)")
    sp.add_argument("--toward", required=True, help="X,Y,Z (m), a point on the ray")
    sp.add_argument("--mode", choices=["contact", "ray"], default="contact",
                    help="contact: a probe body pushed through the physics engine; ray: a "
                         "ray test against the collision shape")
    sp.add_argument("--reach", type=Bounded("reach", True), default=0.5,
                    help="how far the probe travels along the ray before it gives up (m)")
    sp.add_argument("--force", type=Bounded("force", True), default=2.0, help="probe push (N)")
    sp.add_argument("--sigma-p", type=Bounded("sigma-p", True), default=0.0,
                    help="position noise (m)")
    sp.add_argument("--sigma-n-deg", type=Bounded("sigma-n-deg", True), default=0.0,
                    help="normal noise (deg)")
    sp.add_argument("--sigma-f", type=Bounded("sigma-f", True), default=0.0,
                    help="relative force noise")
    sp.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    sp.add_argument("--json", action="store_true",
                    help="JSON on stdout (this command's only output, so the default)")
    sp.set_defaults(func=cmd_sim_probe)
    st = ssub.add_parser("trial", help="execute a grasp with the hand and test that it holds")
    st.add_argument("--object", required=True, help="catalogue name or mesh file")
    st.add_argument("--grasp", required=True,
                    help='JSON {"contacts": [{"p_O": [x,y,z], "n_O": [nx,ny,nz]}, ...]}')
    st.add_argument("--out", help="folder for trial.json and figures/trial.png")
    _add_force(st, "trial")
    st.add_argument("--json", action="store_true",
                    help="JSON on stdout (this command's only output, so the default)")
    st.set_defaults(func=cmd_sim_trial)
