"""The bench command: every benchmark, JSON out."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    Bounded,
    UsageError,
)

#: every benchmark ``graspsense bench`` runs
BENCHES = ("planar", "model", "sim", "perception", "grasp", "loop", "novel", "touch",
           "refold")

RUNS_DEFAULT = "runs/bench_loop"


def cmd_bench(args):
    if args.what not in BENCHES:
        raise UsageError(f"unknown benchmark '{args.what}'; available: {', '.join(BENCHES)}")
    if args.seeds is None:
        args.seeds = {"novel": 2, "touch": 1}.get(args.what, 10)
    args.count_given = args.count is not None
    if args.count is None:
        args.count = 10 if args.what == "touch" else 40

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    if args.what == "planar":
        from graspsense.planning.planar.bench import bench_planar

        result = bench_planar(seeds=args.seeds, bins=args.bins, time_limit=args.time_limit,
                              repeats=args.repeats, polygons=args.polygons,
                              first_polygon=args.first_polygon,
                              progress=None if args.quiet else progress)
    elif args.what == "sim":
        result = cmd_bench_sim(args)
    elif args.what == "grasp":
        from graspsense.planning.spatial.bench import bench_grasp
        from graspsense.sim.objects import make_object
        from graspsense.sim.trial import UnreachableGrasp, run_trial

        def trial(obj, points, normals, palm):
            try:
                return run_trial(obj, points, normals, palm=palm).held
            except UnreachableGrasp:
                return False

        def _surface(obj):
            spec = make_object(obj)
            return spec.triangles, spec.param

        result = bench_grasp(seeds=args.seeds, surface=_surface,
                             trial=None if args.no_trial else trial, starts=args.starts,
                             progress=None if args.quiet else progress)
    elif args.what == "novel":
        result = cmd_bench_novel(args, None if args.quiet else progress)
    elif args.what == "touch":
        result = cmd_bench_touch(args, None if args.quiet else progress)
    elif args.what == "refold":
        from graspsense.planning.loop.refold import bench_refold

        if args.runs == RUNS_DEFAULT and not Path(args.runs).is_dir():
            raise UsageError("bench refold needs --runs: a folder of recorded closed-loop "
                             "runs (a sweep's, say)")
        variants = [v.strip() for v in args.variants.split(";") if v.strip()]
        result = bench_refold(args.runs, variants, progress=None if args.quiet else progress)
    elif args.what == "loop":
        from graspsense.planning.loop.bench import bench_loop

        result = bench_loop(seeds=args.seeds, workers=args.workers, out=args.runs,
                            progress=None if args.quiet else progress)
    elif args.what == "perception":
        result = cmd_bench_perception(args, None if args.quiet else progress)
    else:
        from graspsense.modeling.bench import bench_model

        result = bench_model(progress=None if args.quiet else progress)
    if args.plot and args.what != "planar":
        raise UsageError(f"bench {args.what} has no --plot; its figures are in the JSON")
    text = json.dumps(clean_json(result), indent=2)
    if args.out:
        write_text(Path(args.out), text + "\n")
    if args.plot and args.what == "planar":
        from graspsense.planning.planar.figures import bench_figure

        bench_figure(result, args.plot)
        progress(f"figure: {args.plot}")
    print(text)


def novel_surface(obj):
    """The ground truth of an object for ``bench novel``: triangles, coordinates, facts."""
    from graspsense.sim.objects import make_object

    spec = make_object(obj)
    return spec.triangles, spec.param, {"extent_m": spec.extent_m.tolist(),
                                        "mass_kg": spec.mass}


def novel_trial(obj, points, normals, palm):
    """The physics trial for ``bench novel``: its outcome, or None when a finger cannot
    reach its contact."""
    from graspsense.sim.trial import TrialConfig, UnreachableGrasp, run_trial

    try:
        res = run_trial(obj, points, normals, palm=palm)
    except UnreachableGrasp:
        return None
    limits = TrialConfig()
    slipped = [ph["phase"] for ph in res.phases[1:]
               if ph["max_displacement_m"] >= limits.max_displacement
               or ph["max_rotation_deg"] >= limits.max_rotation_deg]
    return {"held": res.held, "max_rotation_deg": res.max_rotation_deg,
            "max_displacement_m": res.max_displacement_m,
            "close_tip_contacts": res.phases[0]["tip_contacts_mean"],
            "grip_N": res.phases[0]["normal_force_mean_N"],
            "hold_grip_N": res.phases[1]["normal_force_mean_N"],
            "slipped_in": slipped[0] if slipped else None}


#: bench perception's camera paths: the fixed orbit, framed (``--frame``), next-best views
#: (``--nbv``).
PATHS = ("fixed", "framed", "nbv")


def _perception_paths(args) -> list:
    """The --paths list (default: ``framed`` with --frame, else ``fixed``), checked."""
    if args.paths is None:
        return ["framed" if args.frame is not None else "fixed"]
    paths = [p.strip() for p in args.paths.split(",") if p.strip()]
    bad = [p for p in paths if p not in PATHS]
    if bad or not paths or len(set(paths)) != len(paths):
        raise UsageError(f"--paths: expected a comma list of distinct {', '.join(PATHS)}, "
                         f"got '{args.paths[:60]}'")
    return paths


def cmd_bench_perception(args, progress):
    """bench perception: the catalogue's renders, or with --objects / --set / --count an
    object set (unpainted), 24 views over the --elevation circles, along each of the
    --paths side by side."""
    from graspsense.perception.bench import BENCH_OBJECTS, bench_perception, side_by_side
    from graspsense.planning.cli.sim import parse_elevations
    from graspsense.sim.record import render_run

    elevations = parse_elevations(args.elevation)
    paths = _perception_paths(args)
    fill = 0.5 if args.frame is None else args.frame
    from graspsense.perception.hull.framing import check_fill

    check_fill(fill, "--frame")
    if 24 % len(elevations):
        raise UsageError(f"--elevation: 24 views do not share evenly over "
                         f"{len(elevations)} circles; give 1, 2, 3, 4, 6 or 8 elevations")
    if "nbv" in paths and (24 - args.nbv) % len(elevations):
        raise UsageError(f"--nbv: {args.nbv} next-best views leave {24 - args.nbv} of the "
                         f"24 to share evenly over {len(elevations)} circle(s)")
    chosen = {}

    def render_along(path):
        def render(obj, d, views, size, markings):
            poses = None
            if path == "framed":
                from graspsense.planning.loop.worlds import framed_poses

                poses, _ = framed_poses(obj, views // len(elevations), elevations, size,
                                        fill=fill)
            elif path == "nbv":
                from graspsense.planning.loop.worlds import nbv_poses

                poses, choice = nbv_poses(obj, views // len(elevations), args.nbv,
                                          elevations, size, markings=markings,
                                          progress=progress)
                chosen[obj + (" (stripes)" if markings else "")] = choice.to_json()
            render_run(obj, d, views=views // len(elevations), size=size, seed=0,
                       markings=markings, elevations=elevations, poses=poses)
        return render

    picked = args.objects or args.set != "development" or args.count_given
    objects = tuple((o, False) for o in _novel_objects(args)) if picked else BENCH_OBJECTS
    runs = {p: bench_perception(objects=objects, render=render_along(p), progress=progress)
            for p in paths}
    if len(paths) == 1:
        return dict(runs[paths[0]], elevations=list(elevations), path=paths[0],
                    frame=fill if paths[0] == "framed" else None,
                    nbv=args.nbv if paths[0] == "nbv" else None, chosen_views=chosen or None)
    return {"benchmark": "perception", "paths": runs, "side_by_side": side_by_side(runs),
            "elevations": list(elevations), "frame": fill, "nbv": args.nbv,
            "chosen_views": chosen or None}


def _novel_objects(args) -> tuple:
    """The objects ``bench novel`` studies: ``--objects``, or a sample of the set."""
    from graspsense.sim.object_sets import HELD_OUT, development_sample

    if args.objects:  # as sweep reads its --objects
        from graspsense.planning.cli.loop import _object_list

        return tuple(_object_list(args.objects))
    if args.set == "held-out":
        return HELD_OUT
    return development_sample(args.count, seed=0)


def _touch_rules(args) -> tuple:
    """``--touch-rules`` as a tuple of known rules, each once."""
    from graspsense.modeling.spatial.touch import TOUCH_RULES

    bad = [x for x in args.touch_rules.split(",") if x.strip() not in TOUCH_RULES]
    if bad:
        raise ValueError(f"unknown touch rules '{bad[0].strip()}' in --touch-rules; "
                         f"expected a comma list of {', '.join(TOUCH_RULES)}")
    return tuple(dict.fromkeys(x.strip() for x in args.touch_rules.split(",")))


def cmd_bench_touch(args, progress):
    """bench touch: the policies as touch-only work reports them, and in the loop, on the
    development objects (or --objects), once per touch rule into RUNS/RULE."""
    from graspsense.planning.loop.bench import bench_touch

    objects = _novel_objects(args)
    root = Path(args.runs if args.runs != RUNS_DEFAULT else "runs/bench_touch")
    return {"rules": {rule: bench_touch(objects, args.seeds, args.workers, root / rule,
                                        settings={"touch_rules": rule}, progress=progress)
                      for rule in _touch_rules(args)}}


def cmd_bench_novel(args, progress):
    from graspsense.planning.loop.novel import bench_novel
    from graspsense.planning.spatial.bench import GRASP_OBJECTS

    objects = _novel_objects(args)
    loop = None
    if args.loop:
        loop = {"out": args.runs if args.runs != RUNS_DEFAULT else "runs/bench_novel",
                "seeds": 1, "policies": ("task",), "workers": args.workers,
                "rules": _touch_rules(args)}
    return bench_novel(objects, args.seeds, novel_surface,
                       None if args.no_trial else novel_trial,
                       catalogue=() if args.no_catalogue else GRASP_OBJECTS, loop=loop,
                       workers=args.workers, progress=progress)


def cmd_bench_sim(args):
    from graspsense.sim.bench import bench_sim

    def progress(msg):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    return bench_sim(progress=progress)


def add_parsers(sub) -> None:
    """Add the subcommand bench to the subparsers ``sub``."""
    b = sub.add_parser("bench", help="benchmarks (JSON out)")
    b.add_argument("what", help="which benchmark: " + ", ".join(BENCHES))
    b.add_argument("--no-trial", action="store_true",
                   help="bench grasp: planning only, no physics trials")
    b.add_argument("--starts", choices=["uniform", "clustered"], default="uniform",
                   help="bench grasp: starting contacts")
    b.add_argument("--seeds", type=Bounded("seeds"), default=None,
                   help="starting grasps per configuration (default 10; bench novel: 2; "
                        "bench touch: seeds per object and policy, 1)")
    b.add_argument("--bins", type=Bounded("bins"), default=64,
                   help="bench planar: A*'s bins over the contour")
    b.add_argument("--time-limit", type=Bounded("time-limit", True), default=60.0,
                   help="A* seconds per run")
    b.add_argument("--repeats", type=Bounded("repeats"), default=3,
                   help="bench planar: timed repeats per start (the fastest counts)")
    b.add_argument("--polygons", type=Bounded("polygons"), default=30,
                   help="bench planar: seeded random polygons beside the named shapes, one "
                        "start each with 3 contacts with friction and 4 frictionless")
    b.add_argument("--first-polygon", type=Bounded("first-polygon"), default=0,
                   help="bench planar: the first random polygon's seed (randpoly:N, default 0)")
    b.add_argument("--workers", type=Bounded("workers"), default=2,
                   help="bench loop: worker processes")
    b.add_argument("--runs", default=RUNS_DEFAULT,
                   help="bench loop (and bench novel --loop, default runs/bench_novel; bench "
                        "touch, default runs/bench_touch): the sweep directory (resumable); "
                        "bench refold: the recorded runs it reads")
    b.add_argument("--elevation", default="25",
                   help="bench perception: the camera circles' elevations, DEG,... (24 "
                        "views shared among them)")
    b.add_argument("--frame", type=float, default=None, metavar="FILL",
                   help="bench perception: frame each object first (the orbit placed so "
                        "that it spans FILL of the frame), in (0, 1]")
    b.add_argument("--paths", default=None,
                   help="bench perception: camera paths side by side at the same 24 views, "
                        "a comma list of fixed, framed (--frame, default fill 0.5) and nbv "
                        "(--nbv of them next-best views); default fixed, or framed with "
                        "--frame")
    b.add_argument("--nbv", type=Bounded("nbv"), default=8,
                   help="bench perception --paths ...nbv: how many of the 24 views are "
                        "next-best views")
    b.add_argument("--set", choices=["development", "held-out"], default="development",
                   help="bench novel, touch and perception: the object set (held-out: "
                        "for judging only, never for tuning)")
    b.add_argument("--count", type=Bounded("count"), default=None,
                   help="bench novel, touch and perception: development objects drawn by a "
                        "fixed seed (default 40; bench touch: 10; bench perception: the "
                        "catalogue's renders unless a set is asked for)")
    b.add_argument("--objects", help="bench novel, touch and perception: a comma list of "
                        "object specs instead (as sweep's: a spec's numbers stay with it; "
                        "or ';' between specs)")
    b.add_argument("--loop", action="store_true",
                   help="bench novel: run the closed loop too (explore, seed 0, task)")
    b.add_argument("--touch-rules", default="local,literal",
                   help="bench novel --loop and bench touch: the touch rules compared, "
                        "comma-separated (local, literal)")
    b.add_argument("--variants", default="local;literal",
                   help="bench refold: what folds the recorded touches again, ';' between "
                        "variants, each RULES[:NAME=VALUE,...] (rules local or literal; "
                        "for local, settings of the local estimate, e.g. "
                        "'local;local:length=0.0075,window=3')")
    b.add_argument("--no-catalogue", action="store_true",
                   help="bench novel: leave out the catalogue's table")
    b.add_argument("--out", help="also write the JSON here")
    b.add_argument("--quiet", action="store_true", help="no progress on stderr")
    b.add_argument("--json", action="store_true",
                   help="JSON on stdout (a benchmark's only output, so the default)")
    b.add_argument("--plot", metavar="PATH", help="write a PNG of the per-run times")
    b.set_defaults(func=cmd_bench)
