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


def cmd_bench(args):
    if args.what not in ("planar", "model", "sim", "perception", "grasp", "loop"):
        raise UsageError(f"unknown benchmark '{args.what}'; available: planar, model, sim, "
                         "perception, grasp, loop")

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    if args.what == "planar":
        from graspsense.planning.planar.bench import bench_planar

        result = bench_planar(seeds=args.seeds, bins=args.bins, time_limit=args.time_limit,
                              repeats=args.repeats,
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
    elif args.what == "loop":
        from graspsense.planning.loop.bench import bench_loop

        result = bench_loop(seeds=args.seeds, workers=args.workers, out=args.runs,
                            progress=None if args.quiet else progress)
    elif args.what == "perception":
        from graspsense.perception.bench import bench_perception
        from graspsense.sim.record import render_run

        def render(obj, d, views, size, markings):
            render_run(obj, d, views=views, size=size, seed=0, markings=markings)

        result = bench_perception(render=render, progress=None if args.quiet else progress)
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


def cmd_bench_sim(args):
    from graspsense.sim.bench import bench_sim

    def progress(msg):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    return bench_sim(progress=progress)


def add_parsers(sub) -> None:
    """Add the subcommand bench to the subparsers ``sub``."""
    b = sub.add_parser("bench", help="benchmarks (JSON out)")
    b.add_argument("what", help="which benchmark: planar, model, sim, perception or grasp")
    b.add_argument("--no-trial", action="store_true",
                   help="bench grasp: planning only, no physics trials")
    b.add_argument("--starts", choices=["uniform", "clustered"], default="uniform",
                   help="bench grasp: starting contacts")
    b.add_argument("--seeds", type=Bounded("seeds"), default=10,
                   help="starting grasps per configuration")
    b.add_argument("--bins", type=Bounded("bins"), default=64)
    b.add_argument("--time-limit", type=Bounded("time-limit", True), default=60.0,
                   help="A* seconds per run")
    b.add_argument("--repeats", type=Bounded("repeats"), default=3,
                   help="bench planar: timed repeats per start (the fastest counts)")
    b.add_argument("--workers", type=Bounded("workers"), default=2,
                   help="bench loop: worker processes")
    b.add_argument("--runs", default="runs/bench_loop",
                   help="bench loop: the sweep directory (resumable)")
    b.add_argument("--out", help="also write the JSON here")
    b.add_argument("--quiet", action="store_true", help="no progress on stderr")
    b.add_argument("--json", action="store_true",
                   help="JSON on stdout (a benchmark's only output, so the default)")
    b.add_argument("--plot", metavar="PATH", help="write a PNG of the per-run times")
    b.set_defaults(func=cmd_bench)
