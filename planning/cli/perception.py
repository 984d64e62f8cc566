"""The perceive command: perception over a run, its outputs and metrics."""

from __future__ import annotations

import sys
from pathlib import Path

from graspsense.perception.outputs import write_outputs
from graspsense.planning.cli.common import (
    Bounded,
    _add_force,
    _building,
    _check_out,
    _emit,
    _relocate,
)


def cmd_perceive(args):
    from graspsense.perception.pipeline import perceive

    out = Path(args.out or args.run)
    into_run = out.resolve() == Path(args.run).resolve()
    if not into_run:
        _check_out(args, "perception", [args.run])

    def progress(msg):
        if not args.json:
            print(msg, file=sys.stderr, flush=True)

    res = perceive(args.run, neighbours=args.neighbours, progress=progress)
    for w in res.warnings:
        print(f"graspsense: warning: {w}", file=sys.stderr)
    if into_run:  # perception's files beside the run's own
        metrics = write_outputs(args.run, res, out)
    else:
        with _building(args, "perception", inputs=[args.run]) as built:
            metrics = _relocate(write_outputs(args.run, res, built.path), built.path, out)
    labels = [L.label for L in res.lines]
    P = res.patches
    payload = {"frames": len(res.frames), "segments": int(sum(len(s) for s in res.segments)),
               "lines3d": len(res.lines),
               "labels": {k: labels.count(k) for k in sorted(set(labels))},
               "radii_m": [L.radius for L in res.lines if L.generators is not None],
               "faces": len(P.faces) if P is not None else 0,
               "patches": len(P) if P is not None else 0,
               "unseen_patches": int((~P.seen).sum()) if P is not None else 0,
               "model_patches": len(res.model) if res.model is not None else 0,
               "model_from_hull": int(res.model.from_hull.sum()) if res.model is not None
               else 0,
               "timings": res.timings, "metrics": metrics, "out": str(out)}
    by_label = ", ".join(f"{v} {k}" for k, v in payload["labels"].items())
    text = (f"perceive: {payload['frames']} frames, {payload['segments']} segments, "
            f"{payload['lines3d']} 3-D lines"
            + (f" ({by_label})" if by_label else "")
            + f", {payload['faces']} faces, {payload['patches']} patches "
            f"({payload['unseen_patches']} unseen), {res.timings['total_s']:.2f} s"
            + (f"\n  model: {payload['model_patches']} patches, "
               f"{payload['model_from_hull']} of them the visual hull's"
               if res.model is not None else ""))
    if payload["radii_m"]:
        text += "\n  envelope radii: " + ", ".join(f"{r * 1e3:.1f} mm"
                                                 for r in payload["radii_m"])
    if metrics.get("lines", {}).get("lines"):
        m = metrics["lines"]
        text += (f"\n  lines: precision {m['precision']:.2f}, recall {m['recall']:.2f}, "
                 f"classification {m['classification_accuracy']:.2f}")
    for key, name in (("patches", "patches"), ("model", "model (vision and hull)"),
                      ("visual_hull", "visual hull")):
        if metrics.get(key):
            v = metrics[key]
            text += (f"\n  {name}: Chamfer {v['chamfer_m'] * 1e3:.2f} mm "
                     f"({v['chamfer_m'] / v['diagonal_m'] * 100:.2f}% of the diagonal), "
                     f"F@1% {v['fscore_1pct']:.2f}, F@2% {v['fscore_2pct']:.2f}")
    if metrics.get("edges"):
        e = metrics["edges"]
        text += f"\n  true edges recovered: {e['edges_recovered']}/{e['edges']}"
    _emit(args, payload, text, out)


def add_parsers(sub) -> None:
    """Add the subcommand perceive to the subparsers ``sub``."""
    pc = sub.add_parser("perceive", help="lines, matches, labelled 3-D lines, the visual "
                                         "hull and triangle patches of a run")
    pc.add_argument("run", help="run directory (frames, poses, background plates)")
    pc.add_argument("--out", help="where to write (default: the run directory, beside its "
                    "frames; another folder must be new, or an earlier perception output "
                    "with --force)")
    _add_force(pc, "perception output")
    pc.add_argument("--neighbours", type=Bounded("neighbours"), default=1,
                    help="match each frame with the next N frames (default 1)")
    pc.add_argument("--json", action="store_true")
    pc.set_defaults(func=cmd_perceive)
