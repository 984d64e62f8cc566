"""The ``graspsense`` command line.

Every command takes ``--json`` (machine-readable output on stdout) and ``--plot PATH``
(a PNG). Usage errors (unknown shape, bad numbers, unreadable file) print one line
``graspsense: error: ...`` on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["main", "build_parser"]

SHAPE_HELP = "square, lshape, triangle, circle, ngon:N, ellipse:A,B, or polygon with --vertices"


class UsageError(ValueError):
    """Bad input from the command line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(2, f"graspsense: error: {message}\n")


# -- shared vocabulary -------------------------------------------------------------------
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


def _emit(args, payload: dict, text: str):
    if args.json:
        print(json.dumps(payload, indent=None, default=_jsonable))
    else:
        print(text)


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.floating | np.integer):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    raise TypeError(f"not JSON serialisable: {type(x)}")


def _clean(v):
    """Floats with inf/nan as None, for strict JSON."""
    if isinstance(v, float | np.floating):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, list | tuple | np.ndarray):
        return [_clean(x) for x in v]
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    return v


# -- commands -----------------------------------------------------------------------------
def cmd_force_model(args):
    from graspsense.modeling.planar.force_model import (
        ExactForceModel,
        build_force_model,
        channel_names,
        max_harmonics,
    )

    contour = _contour(args)
    exact = ExactForceModel(contour, _contact(args))
    if args.samples < 3:
        raise UsageError(f"--samples must be >= 3, got {args.samples}")
    k = args.harmonics if args.harmonics is not None else min(8, max_harmonics(args.samples))
    series = build_force_model(exact, args.samples, k)
    names = channel_names(exact.n_generators)
    payload = {"shape": contour.name, "length": contour.length, "samples": args.samples,
               "harmonics": k, "contact": args.contact, "channels": names,
               "A": series.A.tolist(), "B": series.B.tolist()}
    head = "   m " + " ".join(f"{'A.' + c:>10} {'B.' + c:>10}" for c in names)
    rows = [f"{m:4d} " + " ".join(f"{series.A[m, c]:10.5f} {series.B[m, c]:10.5f}"
                                  for c in range(len(names))) for m in range(k + 1)]
    text = (f"{contour.name}: L = {contour.length:.6g}, N = {args.samples}, K = {k}, "
            f"{args.contact}\n" + head + "\n" + "\n".join(rows))
    if args.plot:
        from graspsense.planning.planar.figures import force_model_figure

        force_model_figure(exact, series, args.samples, args.plot,
                           f"{contour.name}, {args.contact}: N = {args.samples}, K = {k}")
        text += f"\nfigure: {args.plot}"
    _emit(args, payload, text)


def cmd_policy(args):
    from graspsense.planning.planar.policy import migration_policy

    prob = _problem(args, args.task)
    pol = migration_policy(prob, args.fixed, points=args.points)
    payload = {"shape": prob.contour.name, "fixed": float(np.mod(args.fixed, prob.length)),
               "harmonics": prob.harmonics, "task": prob.task.name, "u": pol.u.tolist(),
               "du": pol.du.tolist(), "zeros": pol.zeros}
    lines = [f"{prob.contour.name}, fixed contact at u = {args.fixed:g}, harmonics "
             f"{prob.harmonics}, task {prob.task.name}: {len(pol.zeros)} zeros"]
    for z in pol.zeros:
        tag = "attractor" if z["kind"] == "stable" else "repeller"
        lines.append(f"  u = {z['u']:.4f}  {tag}{' (jump)' if z['jump'] else ''}")
    if args.plot:
        from graspsense.planning.planar.figures import policy_figure

        policy_figure(pol.u, pol.du, pol.zeros, args.plot,
                      f"{prob.contour.name}: migration, harmonics {prob.harmonics}", args.fixed)
        lines.append(f"figure: {args.plot}")
    _emit(args, payload, "\n".join(lines))


def _ranges(args, n):
    if not getattr(args, "ranges", None):
        return None
    parts = [p for p in args.ranges.split(",") if p.strip()]
    if len(parts) != n:
        raise UsageError(f"--ranges needs one LO:HI per contact ({n}), got {len(parts)}")
    out = []
    for p in parts:
        bits = p.split(":")
        if len(bits) != 2:
            raise UsageError(f"--ranges entry '{p}' must be LO:HI")
        lo, hi = _floats(bits[0], "--ranges")[0], _floats(bits[1], "--ranges")[0]
        out.append((lo, hi))
    return out


def _plan_payload(prob, us, quality, extra):
    pts, nrm = prob.points(us)
    out = {"shape": prob.contour.name, "task": prob.task.name, "contacts": list(map(float, us)),
           "points": pts.tolist(), "normals": nrm.tolist(), "covered": quality.covered,
           "sufficient": quality.sufficient, "error2": quality.error2,
           "residual2": quality.residual2, "epsilon": quality.epsilon,
           "efficiency": _clean(quality.efficiency.tolist()), "rank": quality.rank}
    out.update(extra)
    return out


def cmd_plan(args):
    from graspsense.planning.planar.astar import astar_plan
    from graspsense.planning.planar.state_machine import PlannerConfig, plan_grasp

    if args.contacts < 1:
        raise UsageError(f"--contacts must be >= 1, got {args.contacts}")
    contour = _contour(args)
    prob = _problem(args, args.task, contour, _ranges(args, args.contacts))
    init = _floats(args.init, "--init") if args.init else None
    if init is not None and len(init) != args.contacts:
        raise UsageError(f"--init gives {len(init)} contacts, --contacts is {args.contacts}")
    cfg = PlannerConfig(n_contacts=args.contacts, rule=args.rule, seed=args.seed)
    paths = None
    if args.method == "behaviours":
        res = plan_grasp(prob, cfg, init=init)
        us, steps, t, trace, paths = res.us, res.steps, res.time_s, res.trace, res.paths
        extra = {"method": "behaviours", "steps": steps, "time_s": t,
                 "time_to_goal_s": res.time_to_goal_s, "restarts": res.restarts,
                 "trace": trace}
    else:
        if init is None:
            rng = np.random.default_rng(args.seed)
            init = [prob.constraints.sample(rng, j) for j in range(args.contacts)]
        a = astar_plan(prob, init, bins=args.bins, time_limit=args.time_limit)
        us = a.us
        paths = [[float(s[j]) * prob.length / args.bins for s in a.path]
                 for j in range(args.contacts)]
        extra = {"method": "astar", "steps": len(a.path) - 1, "time_s": a.time_s,
                 "found": a.found, "reason": a.reason, "expansions": a.expansions,
                 "trace": [{"step": i, "contacts": [float(b) * prob.length / args.bins
                                                    for b in s]}
                           for i, s in enumerate(a.path)]}
    q = prob.evaluate(us)
    payload = _plan_payload(prob, us, q, extra)
    text = (f"{prob.contour.name}, {args.contacts} {args.contact} contacts, task "
            f"{prob.task.name}, {args.method}:\n"
            f"  contacts u = {', '.join(f'{u:.4f}' for u in us)}\n"
            f"  covered {q.covered}, sufficient {q.sufficient} (rank {q.rank}/"
            f"{q.required_rank}), E^2 = {q.error2:.4g}, uncovered {q.residual2:.3g}, "
            f"epsilon = {q.epsilon:.4f}\n"
            f"  {extra['steps']} steps in {extra['time_s'] * 1e3:.1f} ms")
    if args.plot:
        from graspsense.planning.planar.figures import plan_figure

        plan_figure(prob, us, q, args.plot, paths,
                    f"{prob.contour.name}: {args.method}, task {prob.task.name}")
        text += f"\nfigure: {args.plot}"
    _emit(args, payload, text)


def _regrasp_run(args, specs, contour=None):
    from graspsense.planning.planar.regrasp import regrasp
    from graspsense.planning.planar.state_machine import PlannerConfig
    from graspsense.planning.tasks import parse_task

    contour = contour or _contour(args)
    tasks = [parse_task(s) for s in specs]
    base = _problem(args, tasks[0], contour)

    def make(task):
        from graspsense.planning.planar.problem import PlanarProblem

        return PlanarProblem(contour, base.contact, task, base.samples, base.harmonics,
                             base.constraints)

    init = _floats(args.init, "--init") if getattr(args, "init", None) else None
    cfg = PlannerConfig(n_contacts=args.contacts, rule=args.rule, seed=args.seed)
    return make, regrasp(make, tasks, cfg, init=init)


def _regrasp_payload(make, stages):
    out = []
    for st in stages:
        prob = make(st.task)
        d = _plan_payload(prob, st.final, st.quality, {
            "start": st.start.tolist(), "target": st.target.tolist(),
            "moves": [{"contact": m.contact, "from": m.u_from, "to": m.u_to} for m in st.moves],
            "blocked": st.blocked, "steps": st.plan.steps, "time_s": st.plan.time_s,
            "trace": st.plan.trace})
        out.append(d)
    return out


def _regrasp_text(stages):
    lines = []
    for k, st in enumerate(stages):
        q = st.quality
        lines.append(
            f"  {k + 1}. {st.task.name:<16} moves {len(st.moves)}"
            f"{' blocked ' + str(st.blocked) if st.blocked else ''}; covered {q.covered}, "
            f"sufficient {q.sufficient}, E^2 {q.error2:.3g}, epsilon {q.epsilon:.3f}; "
            f"u = {', '.join(f'{u:.3f}' for u in st.final)}")
    return "\n".join(lines)


def cmd_regrasp(args):
    specs = [s for s in args.tasks.split(";") if s.strip()]
    if not specs:
        raise UsageError("--tasks needs at least one task, separated by ';'")
    make, stages = _regrasp_run(args, specs)
    payload = {"shape": stages[0].plan and make(stages[0].task).contour.name,
               "stages": _regrasp_payload(make, stages)}
    text = "regrasp sequence:\n" + _regrasp_text(stages)
    if args.plot:
        from graspsense.planning.planar.figures import regrasp_figure

        regrasp_figure(make, stages, args.plot)
        text += f"\nfigure: {args.plot}"
    _emit(args, payload, text)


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

        result = bench_grasp(seeds=args.seeds, triangles=lambda o: make_object(o).triangles,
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
    text = json.dumps(_clean(result), indent=2)
    if args.out:
        _write_text(Path(args.out), text + "\n")
    if args.plot and args.what == "planar":
        from graspsense.planning.planar.figures import bench_figure

        bench_figure(result, args.plot)
        progress(f"figure: {args.plot}")
    print(text)


def _write_text(path: Path, text: str):
    from graspsense.modeling.base.files import write_text

    write_text(path, text)


def cmd_demo(args):
    """The planar demo: a regrasp sequence on the square, with its figures."""
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.modeling.planar.force_model import ExactForceModel, build_force_model
    from graspsense.planning.planar.figures import force_model_figure, policy_figure, regrasp_figure
    from graspsense.planning.planar.policy import migration_policy

    t0 = time.perf_counter()
    out = Path(args.out)
    figs = out / "figures"
    contour = make_contour("square")
    args.shape, args.vertices, args.inaccessible = "square", None, None
    specs = ["hypercube", "deemphasise_fx", "+mz"]
    from graspsense.planning.tasks import deemphasise, parse_task

    tasks = [parse_task("hypercube"), deemphasise("fx", 0.2), parse_task("+mz")]
    make, stages = _regrasp_run(args, tasks, contour)
    exact = ExactForceModel(contour, _contact(args))
    series = build_force_model(exact, args.samples, 8)
    written = [force_model_figure(exact, series, args.samples, figs / "force_model.png",
                                  f"square, {args.contact}: N = {args.samples}, K = 8")]
    hyper = make(tasks[0])
    for k in (1, "exact"):
        pol = migration_policy(hyper, 0.0, model=hyper.model(k))
        written.append(policy_figure(pol.u, pol.du, pol.zeros, figs / f"policy_{k}.png",
                                     f"square: migration with a contact fixed at u = 0, "
                                     f"harmonics {k}", 0.0))
    written.append(regrasp_figure(make, stages, figs / "regrasp.png"))
    summary = {"shape": "square", "contact": args.contact, "contacts": args.contacts,
               "tasks": specs, "stages": _regrasp_payload(make, stages),
               "figures": [str(p) for p in written], "time_s": time.perf_counter() - t0}
    _write_text(out / "demo.json", json.dumps(_clean(summary), default=_jsonable) + "\n")
    text = (f"planar demo: square, {args.contacts} {args.contact} contacts, regrasp "
            f"hypercube -> de-emphasised fx -> +Mz\n" + _regrasp_text(stages) +
            f"\nfigures in {figs}/ ({', '.join(p.name for p in written)}); summary "
            f"{out / 'demo.json'}; {summary['time_s']:.2f} s")
    _emit(args, _clean(summary), text)


def cmd_fixture(args):
    """A vision-like patch model and synthetic touches from a ground-truth object."""
    from graspsense.modeling.fixtures import (
        in_notch,
        object_mesh,
        synthetic_touches,
        vision_like_model,
    )
    from graspsense.modeling.meshes import write_obj
    from graspsense.perception.dataset.touches import Touch, write_touches

    truth = object_mesh(args.object)
    model = vision_like_model(truth, perturb=args.perturb * 1e-3, seed=args.seed)
    region = in_notch if args.region == "inner-corner" else None
    if region is not None and args.object != "lshape":
        raise UsageError("--region inner-corner goes with --object lshape")
    out = Path(args.out)
    pts, nrm = synthetic_touches(truth, args.touches, seed=args.seed + 1, region=region)
    touches = [Touch(float(k), p + 0.05 * n, -n, True, p, n, 1.0, "synthetic")
               for k, (p, n) in enumerate(zip(pts, nrm, strict=True))]
    model.save(out / "patches.npz")
    write_touches(out / "touches.jsonl", touches)
    write_obj(out / "ground_truth.obj", truth)
    payload = {"object": args.object, "patches": len(model), "touches": len(touches),
               "files": [str(out / f) for f in ("patches.npz", "touches.jsonl",
                                                "ground_truth.obj")]}
    _emit(args, payload, f"fixture {args.object}: {len(model)} vision-like patches, "
                         f"{len(touches)} touches, in {out}/")


def _load_obj(path):
    import trimesh

    try:
        m = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on a broken file
        raise UsageError(f"cannot read mesh {path}: {exc}") from exc
    if not hasattr(m, "faces") or len(m.faces) == 0:
        raise UsageError(f"mesh {path} has no triangles")
    return np.asarray(m.vertices)[np.asarray(m.faces)].astype(np.float64)


def cmd_model(args):
    """Integrate touches one by one with the 3-D force model kept current."""
    from graspsense.modeling.figures import diagram_figure, patches_figure, spectrum_figure
    from graspsense.modeling.meshes import chamfer, fscore, sample_surface
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.refine import build_force_model3d, parse_pair, refine
    from graspsense.perception.dataset.touches import read_touches

    harm = parse_pair(args.harmonics, "--harmonics")
    grid = parse_pair(args.grid, "--grid")
    patches = PatchModel.load(args.patches)
    if len(patches) == 0:
        raise UsageError(f"patch file {args.patches} holds no patches")
    touches = read_touches(args.touches) if args.touches else []
    hits = [t for t in touches if t.hit]
    truth = _load_obj(args.truth) if args.truth else None
    out = Path(args.out)
    contact = ContactModel3D(args.contact, args.mu, args.edges)
    t0 = time.perf_counter()
    force = build_force_model3d(patches, args.param, grid, harm, contact)
    build_s = time.perf_counter() - t0
    start = patches.copy()
    pts = np.array([t.point for t in hits]).reshape(-1, 3)
    nrm = np.array([t.normal for t in hits]).reshape(-1, 3)
    res = refine(patches, pts, nrm, force)
    model_dir = out / "model"
    patches.save(model_dir / "patches_refined.npz")
    patches.export_obj(model_dir / "patches_refined.obj")
    _save_npz(model_dir / "coefficients.npz", F=np.array(res.coefficients),
              grid=np.array(grid), harmonics=np.array(harm))
    steps = [{"index": s.index, "kind": s.kind, "consistent": s.consistent,
              "removed": s.removed, "added": s.added, "modified": s.modified,
              "cells": s.cells, "update_s": s.update_s} for s in res.steps]
    _write_text(model_dir / "steps.jsonl", "".join(json.dumps(s) + "\n" for s in steps))
    metrics = {}
    if truth is not None:
        diag = float(np.linalg.norm(np.ptp(truth.reshape(-1, 3), axis=0)))
        tp = sample_surface(truth, 20000, np.random.default_rng(0))
        for name, m in (("before", start), ("after", patches)):
            mp = sample_surface(m.triangles, 20000, np.random.default_rng(1))
            metrics[name] = {"chamfer_m": chamfer(mp, tp),
                             "fscore_1pct": fscore(mp, tp, 0.01 * diag),
                             "fscore_2pct": fscore(mp, tp, 0.02 * diag)}
    figs = out / "figures"
    written = [diagram_figure(force, figs / "diagram.png"),
               spectrum_figure(force, figs / "spectrum.png"),
               patches_figure(start, figs / "patches_before.png", None, truth,
                              f"before touch: {len(start)} patches"),
               patches_figure(patches, figs / "patches_after.png", pts, truth,
                              f"after {len(hits)} touches: {len(patches)} patches")]
    kinds = {k: sum(s.kind == k for s in res.steps) for k in ("reposition", "subdivide", "new")}
    payload = {"patches_before": len(start), "patches_after": len(patches),
               "touches": len(hits), "misses": len(touches) - len(hits), "kinds": kinds,
               "param": args.param, "grid": list(grid), "harmonics": list(harm),
               "build_s": build_s,
               "update_median_s": float(np.median([s.update_s for s in res.steps]))
               if res.steps else None,
               "metrics": metrics, "out": str(out), "figures": [str(p) for p in written]}
    _write_text(out / "model.json", json.dumps(_clean(payload)) + "\n")
    lines = [f"model: {len(start)} -> {len(patches)} patches after {len(hits)} touches "
             f"({kinds['reposition']} repositioned, {kinds['subdivide']} subdivided, "
             f"{kinds['new']} new); force model {grid[0]}x{grid[1]} grid, "
             f"{harm[0]}x{harm[1]} harmonics"]
    if metrics:
        lines.append(f"  Chamfer {metrics['before']['chamfer_m'] * 1e3:.2f} mm -> "
                     f"{metrics['after']['chamfer_m'] * 1e3:.2f} mm")
    lines.append(f"  written to {out}/ (model/, figures/)")
    _emit(args, _clean(payload), "\n".join(lines))


def _save_npz(path: Path, **arrays):
    from graspsense.modeling.base.files import save_npz

    save_npz(path, **arrays)


def cmd_objects(args):
    from graspsense.sim.objects import catalogue

    cat = catalogue()
    _emit(args, {"objects": cat}, "\n".join(f"  {k:<20} {v}" for k, v in cat.items()))


def _triple(text, what):
    vals = _floats(text, what)
    if len(vals) != 3:
        raise UsageError(f"{what} must be three numbers X,Y,Z, got '{text}'")
    return vals


def cmd_sim_render(args):
    from graspsense.sim.camera import poses_from_file
    from graspsense.sim.record import render_run

    size = parse_size(args.size)
    elev = _floats(args.elevation, "--elevation")
    poses = poses_from_file(args.poses) if args.poses else None
    if args.views < 1:
        raise UsageError(f"--views must be >= 1, got {args.views}")

    def progress(msg):
        if not args.json:
            print(msg, file=sys.stderr, flush=True)

    summary = render_run(args.object, args.out, views=args.views, radius=args.radius,
                         elevations=elev, size=size, fov=args.fov, markings=args.markings,
                         seed=args.seed, poses=poses, progress=progress,
                         touches=args.touches)
    _emit(args, summary, f"rendered {summary['frames']} frames of {args.object} "
                         f"({size[0]}x{size[1]}, {summary['render_s_per_frame'] * 1e3:.0f} "
                         f"ms/frame) into {args.out}/; contact sheet "
                         f"{Path(args.out) / 'figures' / 'contact_sheet.png'}")


def parse_size(text):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError as exc:
        raise UsageError(f"--size must be WxH, got '{text}'") from exc
    if w < 8 or h < 8:
        raise UsageError(f"--size must be at least 8x8, got '{text}'")
    return w, h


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
    print(json.dumps(t.to_json()))


def cmd_sim_trial(args):
    from graspsense.sim.trial import read_grasp, run_trial, trial_figure

    pts, nrm = read_grasp(args.grasp)
    res = run_trial(args.object, pts, nrm)
    payload = res.to_json()
    if args.out:
        out = Path(args.out)
        _write_text(out / "trial.json", json.dumps(payload) + "\n")
        trial_figure(res, out / "figures" / "trial.png",
                     f"{args.object}: {'held' if res.held else 'not held'}")
    print(json.dumps({k: v for k, v in payload.items() if k != "trace"}))


def _perception_outputs(run, res, out: Path) -> dict:
    """Write what perceive produced; returns the metrics (when ground truth exists)."""
    from graspsense.perception.dataset.runs import read_ground_truth
    from graspsense.perception.evaluation import (
        edge_metrics,
        line_metrics,
        object_diagonal,
        recovered_edges,
        surface_metrics,
        true_creases,
    )
    from graspsense.perception.figures import (
        lines3d_figure,
        lines_figure,
        matches_figure,
        patches_figure,
    )
    from graspsense.perception.lines.matching import fundamental

    def line_json(L):
        d = {"endpoints": L.endpoints.tolist(), "label": L.label, "views": L.views,
             "plane_residual_m": L.plane_residual, "spread_m": L.spread,
             "evidence": L.evidence}
        if L.generators is not None:
            d.update(radius_m=L.radius, radius_sigma_m=L.radius_sigma,
                     generators=L.generators.tolist())
        return d

    _write_text(out / "model" / "lines3d.json",
                json.dumps(_clean({"lines": [line_json(L) for L in res.lines]})) + "\n")
    if res.hull_points is not None:
        _save_npz(out / "model" / "visual_hull.npz", surface_points=res.hull_points,
                  origin=res.hull.origin, voxel=np.array(res.hull.voxel))
    P = res.patches
    if P is not None:
        P.save(out / "model" / "patches_vision.npz")
        P.save_obj(out / "model" / "patches_vision.obj")
    f0 = res.frames[0]
    lines_figure(f0.image, res.segments[0], out / "figures" / "lines.png")
    if len(res.frames) > 1:
        F = fundamental(res.camera.K, res.frames[0].X_WC, res.frames[1].X_WC)
        matches_figure(res.frames[0].image, res.frames[1].image, res.segments[0],
                       res.segments[1], res.matches[(0, 1)], F, out / "figures" / "matches.png")
    metrics = {}
    truth_edges = tris = None
    if (Path(run) / "ground_truth" / "pose.json").exists():
        gt = read_ground_truth(run)
        tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
        diag = object_diagonal(gt["triangles"])
        truth_edges = true_creases(tris)
        metrics["lines"] = line_metrics(res.lines, tris, diagonal=diag)
        if P is not None and len(P):
            metrics["patches"] = surface_metrics(P.triangles, tris, diagonal=diag)
            metrics["edges"] = edge_metrics(tris, recovered_edges(res.lines, P.faces),
                                            diagonal=diag)
        if res.hull_points is not None:
            metrics["visual_hull"] = surface_metrics(res.hull_points, tris, diagonal=diag)
        _write_text(out / "metrics.json", json.dumps(_clean(metrics)) + "\n")
    lines3d_figure(res.lines, res.hull_points, out / "figures" / "lines3d.png", truth_edges)
    if P is not None:
        patches_figure(P, out / "figures" / "patches.png", tris)
    return metrics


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
    _write_text(out / "plan.jsonl", "".join(json.dumps(_clean(e)) + "\n" for e in trace))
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
        _write_text(out / "trial.json", json.dumps(_clean(trial)) + "\n")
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
    _emit(args, _clean(payload), text + f"\n  written to {out}/")


def _agent_config(args):
    from graspsense.planning.loop.agent import AgentConfig

    return AgentConfig(touches=args.touches, policy=args.policy, trust=args.trust_mm * 1e-3,
                       trials=args.trials, fingers=args.fingers, task=args.task,
                       seed=args.seed)


def _stderr_progress(args):
    import time as _time

    t0 = _time.perf_counter()

    def progress(msg):
        if not getattr(args, "json", False) or getattr(args, "verbose", False):
            print(f"[{_time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    return progress


def cmd_explore(args):
    from graspsense.planning.loop.explore import DEFAULT_OBJECT, explore

    obj = args.object or DEFAULT_OBJECT
    s = explore(obj, out=args.out, views=args.views, seed=args.seed,
                config=_agent_config(args), size=parse_size(args.size),
                progress=_stderr_progress(args))
    tm = s["timings_s"]

    def mm(x):
        return "-" if x is None else f"{x * 1e3:.2f} mm"

    shares = ", ".join(f"{k} {v * 100:.0f}%" for k, v in s["time_share"].items())
    text = (f"explore {obj} (seed {args.seed}, policy {args.policy}):\n"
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
    _emit(args, _clean(s), text)


def cmd_replay(args):
    from graspsense.planning.loop.agent import Divergence
    from graspsense.planning.loop.explore import replay

    try:
        s = replay(args.run, out=args.out, progress=_stderr_progress(args))
    except Divergence as exc:
        print(f"graspsense: replay diverges: {str(exc).splitlines()[0]}", file=sys.stderr)
        raise SystemExit(1) from exc
    if "steps" in s:
        text = (f"replay of {args.run}: reproduced {s['steps']} steps, {s['touches']} "
                f"touches, the plan and the trial record ({'held' if s['held'] else 'not held'})"
                f"\n  written to {s['out']}/")
    else:
        text = (f"replay of the dataset {args.run}: {s['frames']} frames, {s['patches']} "
                f"patches ({s['hull_patches']} from the hull)\n  written to {s['out']}/")
    _emit(args, _clean(s), text)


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
                "trust": args.trust_mm * 1e-3, "task": args.task}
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
    _emit(args, _clean(r), "\n".join(lines))


def cmd_perceive(args):
    from graspsense.perception.pipeline import perceive

    out = Path(args.out or args.run)

    def progress(msg):
        if not args.json:
            print(msg, file=sys.stderr, flush=True)

    res = perceive(args.run, neighbours=args.neighbours, progress=progress)
    for w in res.warnings:
        print(f"graspsense: warning: {w}", file=sys.stderr)
    metrics = _perception_outputs(args.run, res, out)
    labels = [L.label for L in res.lines]
    P = res.patches
    payload = {"frames": len(res.frames), "segments": int(sum(len(s) for s in res.segments)),
               "lines3d": len(res.lines),
               "labels": {k: labels.count(k) for k in sorted(set(labels))},
               "radii_m": [L.radius for L in res.lines if L.generators is not None],
               "faces": len(P.faces) if P is not None else 0,
               "patches": len(P) if P is not None else 0,
               "unseen_patches": int((~P.seen).sum()) if P is not None else 0,
               "timings": res.timings, "metrics": metrics, "out": str(out)}
    by_label = ", ".join(f"{v} {k}" for k, v in payload["labels"].items())
    text = (f"perceive: {payload['frames']} frames, {payload['segments']} segments, "
            f"{payload['lines3d']} 3-D lines"
            + (f" ({by_label})" if by_label else "")
            + f", {payload['faces']} faces, {payload['patches']} patches "
            f"({payload['unseen_patches']} unseen), {res.timings['total_s']:.2f} s")
    if payload["radii_m"]:
        text += "\n  envelope radii: " + ", ".join(f"{r * 1e3:.1f} mm"
                                                 for r in payload["radii_m"])
    if metrics.get("lines", {}).get("lines"):
        m = metrics["lines"]
        text += (f"\n  lines: precision {m['precision']:.2f}, recall {m['recall']:.2f}, "
                 f"classification {m['classification_accuracy']:.2f}")
    for key, name in (("patches", "patches"), ("visual_hull", "visual hull")):
        if metrics.get(key):
            v = metrics[key]
            text += (f"\n  {name}: Chamfer {v['chamfer_m'] * 1e3:.2f} mm "
                     f"({v['chamfer_m'] / v['diagonal_m'] * 100:.2f}% of the diagonal), "
                     f"F@1% {v['fscore_1pct']:.2f}, F@2% {v['fscore_2pct']:.2f}")
    if metrics.get("edges"):
        e = metrics["edges"]
        text += f"\n  true edges recovered: {e['edges_recovered']}/{e['edges']}"
    _emit(args, _clean(payload), text + f"\n  written to {out}/")


def cmd_bench_sim(args):
    from graspsense.sim.bench import bench_sim

    def progress(msg):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    return bench_sim(progress=progress)


# -- parser ---------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="graspsense", description="Active-sensing grasp planning: the planar core.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    f = sub.add_parser("force-model", help="Fourier coefficients of a force diagram")
    _add_shape(f)
    _add_contact(f)
    f.add_argument("--samples", type=int, default=64, help="N samples (default 64)")
    f.add_argument("--harmonics", type=int, help="K harmonics (default min(8, (N-1)//2))")
    _add_out(f)
    f.set_defaults(func=cmd_force_model)

    q = sub.add_parser("policy", help="the Contact Geometry migration rule du(u)")
    _add_shape(q)
    _add_contact(q)
    q.add_argument("--fixed", type=float, required=True,
                   help="surface coordinate U of the fixed contact")
    q.add_argument("--harmonics", default="exact", help="K or 'exact' (default exact)")
    q.add_argument("--task", default="hypercube")
    q.add_argument("--samples", type=int, default=64)
    q.add_argument("--points", type=int, default=512, help="grid size for du(u)")
    q.add_argument("--inaccessible", help=argparse.SUPPRESS)
    _add_out(q)
    q.set_defaults(func=cmd_policy)

    pl = sub.add_parser("plan", help="synthesise a grasp")
    _add_shape(pl)
    _add_contact(pl)
    pl.add_argument("--contacts", type=int, required=True)
    pl.add_argument("--task", required=True)
    pl.add_argument("--method", default="behaviours", choices=["behaviours", "astar"])
    pl.add_argument("--init", help="starting surface coordinates U1,U2,...")
    pl.add_argument("--inaccessible", help="arcs A:B,... no contact may enter")
    pl.add_argument("--ranges", help="per-contact ranges LO:HI,... (contact reach)")
    pl.add_argument("--harmonics", default="exact", help="final model: K or 'exact' (default)")
    pl.add_argument("--samples", type=int, default=64)
    pl.add_argument("--rule", default="steepest", choices=["steepest", "least"],
                    help="nested optimality: which contact moves next")
    pl.add_argument("--bins", type=int, default=64, help="A*: bins over the contour")
    pl.add_argument("--time-limit", type=float, default=120.0, help="A*: seconds")
    pl.add_argument("--seed", type=int, default=0)
    _add_out(pl)
    pl.set_defaults(func=cmd_plan)

    r = sub.add_parser("regrasp", help="run a task sequence from one grasp to the next")
    _add_shape(r)
    _add_contact(r)
    r.add_argument("--tasks", required=True, help="T1;T2;... (quote the ';')")
    r.add_argument("--contacts", type=int, default=4)
    r.add_argument("--init")
    r.add_argument("--inaccessible")
    r.add_argument("--harmonics", default="exact")
    r.add_argument("--samples", type=int, default=64)
    r.add_argument("--rule", default="steepest", choices=["steepest", "least"])
    r.add_argument("--seed", type=int, default=0)
    _add_out(r)
    r.set_defaults(func=cmd_regrasp)

    fx = sub.add_parser("fixture", help="vision-like patches and synthetic touches from a "
                                        "ground-truth object")
    fx.add_argument("--object", default="lshape",
                    choices=["lshape", "square", "hexprism", "box", "cube", "sphere"])
    fx.add_argument("--touches", type=int, default=20)
    fx.add_argument("--perturb", type=float, default=3.0, help="patch offsets up to this (mm)")
    fx.add_argument("--region", choices=["all", "inner-corner"], default="all",
                    help="where the synthetic touches land")
    fx.add_argument("--seed", type=int, default=0)
    fx.add_argument("--out", required=True)
    fx.add_argument("--json", action="store_true")
    fx.set_defaults(func=cmd_fixture)

    mo = sub.add_parser("model", help="integrate touches into a patch model, force model "
                                      "kept current")
    mo.add_argument("--patches", required=True, help="patches .npz")
    mo.add_argument("--touches", help="touches.jsonl")
    mo.add_argument("--harmonics", default="8x8", help="MxN (default 8x8)")
    mo.add_argument("--grid", default="64x32", help="UxV cells (default 64x32)")
    mo.add_argument("--param", default="spherical", choices=["spherical", "prism"])
    mo.add_argument("--contact", default="frictionless",
                    choices=["frictionless", "friction", "soft"])
    mo.add_argument("--mu", type=float, default=0.5)
    mo.add_argument("--edges", type=int, default=8, help="friction cone edges")
    mo.add_argument("--truth", help="ground-truth mesh (OBJ/STL) for Chamfer and F-score")
    mo.add_argument("--out", required=True)
    mo.add_argument("--json", action="store_true")
    mo.set_defaults(func=cmd_model)

    ob = sub.add_parser("objects", help="the workcell's object catalogue")
    ob.add_argument("--json", action="store_true")
    ob.set_defaults(func=cmd_objects)

    si = sub.add_parser("sim", help="the simulated workcell")
    ssub = si.add_subparsers(dest="sim_command", required=True, parser_class=_Parser)
    sr = ssub.add_parser("render", help="render an object from a camera path into a run")
    sr.add_argument("--object", required=True, help="catalogue name or mesh file")
    sr.add_argument("--views", type=int, default=12, help="views per elevation")
    sr.add_argument("--radius", type=float, default=0.35, help="orbit radius (m)")
    sr.add_argument("--elevation", default="25", help="elevations in degrees, DEG,...")
    sr.add_argument("--poses", help="camera poses JSON instead of an orbit")
    sr.add_argument("--size", default="640x480", help="WxH pixels")
    sr.add_argument("--fov", type=float, default=45.0, help="vertical field of view (deg)")
    sr.add_argument("--markings", action="store_true", help="paint stripes on the object")
    sr.add_argument("--seed", type=int, default=0)
    sr.add_argument("--touches", type=int, default=0,
                    help="also record this many seeded probe touches")
    sr.add_argument("--out", required=True)
    sr.add_argument("--json", action="store_true")
    sr.set_defaults(func=cmd_sim_render)
    sp = ssub.add_parser("probe", help="touch the object along a ray (JSON out)")
    sp.add_argument("--object", required=True)
    sp.add_argument("--origin", required=True, help="X,Y,Z (m)")
    sp.add_argument("--toward", required=True, help="X,Y,Z (m), a point on the ray")
    sp.add_argument("--mode", choices=["contact", "ray"], default="contact")
    sp.add_argument("--reach", type=float, default=0.5)
    sp.add_argument("--force", type=float, default=2.0, help="probe push (N)")
    sp.add_argument("--sigma-p", type=float, default=0.0, help="position noise (m)")
    sp.add_argument("--sigma-n-deg", type=float, default=0.0, help="normal noise (deg)")
    sp.add_argument("--sigma-f", type=float, default=0.0, help="relative force noise")
    sp.add_argument("--seed", type=int, default=0)
    sp.set_defaults(func=cmd_sim_probe)
    st = ssub.add_parser("trial", help="execute a grasp with the hand and test that it holds")
    st.add_argument("--object", required=True)
    st.add_argument("--grasp", required=True,
                    help='JSON {"contacts": [{"p_O": [x,y,z], "n_O": [nx,ny,nz]}, ...]}')
    st.add_argument("--out", help="folder for trial.json and figures/trial.png")
    st.set_defaults(func=cmd_sim_trial)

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
    pc = sub.add_parser("perceive", help="lines, matches, labelled 3-D lines, the visual "
                                         "hull and triangle patches of a run")
    pc.add_argument("run", help="run directory (frames, poses, background plates)")
    pc.add_argument("--out", help="where to write (default: the run directory)")
    pc.add_argument("--neighbours", type=int, default=1,
                    help="match each frame with the next N frames (default 1)")
    pc.add_argument("--json", action="store_true")
    pc.set_defaults(func=cmd_perceive)

    b = sub.add_parser("bench", help="benchmarks (JSON out)")
    b.add_argument("what", help="which benchmark: planar, model, sim, perception or grasp")
    b.add_argument("--no-trial", action="store_true",
                   help="bench grasp: planning only, no physics trials")
    b.add_argument("--starts", choices=["uniform", "clustered"], default="uniform",
                   help="bench grasp: starting contacts")
    b.add_argument("--seeds", type=int, default=10, help="starting grasps per configuration")
    b.add_argument("--bins", type=int, default=64)
    b.add_argument("--time-limit", type=float, default=60.0, help="A* seconds per run")
    b.add_argument("--repeats", type=int, default=3,
                   help="bench planar: timed repeats per start (the fastest counts)")
    b.add_argument("--workers", type=int, default=2, help="bench loop: worker processes")
    b.add_argument("--runs", default="runs/bench_loop",
                   help="bench loop: the sweep directory (resumable)")
    b.add_argument("--out", help="also write the JSON here")
    b.add_argument("--quiet", action="store_true", help="no progress on stderr")
    b.add_argument("--plot", metavar="PATH", help="write a PNG of the per-run times")
    b.set_defaults(func=cmd_bench)

    def loop_options(x, touches=8):
        x.add_argument("--task", default="hypercube", help="6-D task")
        x.add_argument("--views", type=int, default=12, help="camera views (one orbit)")
        x.add_argument("--touches", type=int, default=touches, help="probe budget")
        x.add_argument("--size", default="640x480", help="image WxH")
        x.add_argument("--trust-mm", type=float, default=1.0,
                       help="model uncertainty at the contacts under which a plan is "
                            "trusted (mm)")

    ex = sub.add_parser("explore", help="the main job: sense, model, plan and touch until a "
                                        "grasp holds, into a run directory")
    ex.add_argument("--object", help="catalogue name or mesh file (default: cube)")
    loop_options(ex)
    ex.add_argument("--policy", choices=["task", "uncertainty", "random", "even"],
                    default="task", help="where to touch")
    ex.add_argument("--trials", type=int, default=2,
                    help="physics trials (a failed one is re-planned with the grasp's "
                         "contacts integrated)")
    ex.add_argument("--fingers", type=int, default=3)
    ex.add_argument("--seed", type=int, default=0)
    ex.add_argument("--out", help="run directory (default runs/<object>-<seed>)")
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(func=cmd_explore)
    rp = sub.add_parser("replay", help="re-run a recorded run without pybullet and check it "
                                       "(or perceive a NeRF-style dataset)")
    rp.add_argument("run", help="run directory, or a folder with transforms.json and images")
    rp.add_argument("--out", help="where to write (default RUN-replay)")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(func=cmd_replay)
    sw = sub.add_parser("sweep", help="many exploration runs in parallel (process pool or Ray)")
    sw.add_argument("--objects", required=True,
                    help="comma list of objects (use ';' between objects whose names have "
                         "commas, e.g. 'box:0.1,0.06,0.04;cube')")
    sw.add_argument("--seeds", type=int, required=True, help="seeds 0..N-1 per object")
    sw.add_argument("--policy", default="task", help="comma list of touch policies")
    loop_options(sw)
    sw.add_argument("--workers", type=int, default=2, help="local worker processes")
    sw.add_argument("--ray", metavar="ADDRESS",
                    help="run on Ray: a cluster address, or 'local' to start one")
    sw.add_argument("--out", required=True, help="sweep directory (resumable)")
    sw.add_argument("--json", action="store_true")
    sw.set_defaults(func=cmd_sweep)

    d = sub.add_parser("demo", help="the planar regrasp demo (the first main job)")
    d.add_argument("--out", default="runs/demo", help="folder for figures and summary")
    d.add_argument("--contact", default="friction", choices=["frictionless", "friction", "soft"])
    d.add_argument("--mu", type=float, default=0.5)
    d.add_argument("--gamma", type=float, default=0.1)
    d.add_argument("--contacts", type=int, default=4)
    d.add_argument("--samples", type=int, default=64)
    d.add_argument("--harmonics", default="exact")
    d.add_argument("--rule", default="steepest", choices=["steepest", "least"])
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_demo)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "plot", None) is not None and not args.plot.lower().endswith(".png"):
        parser.error(f"--plot must name a .png file, got '{args.plot}'")
    try:
        args.func(args)
    except (UsageError, ValueError, OSError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"graspsense: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("graspsense: interrupted", file=sys.stderr)
        return 130
    return 0


def run() -> None:  # pragma: no cover - the console script
    """The ``graspsense`` command: :func:`main`, its return value the exit status. After
    Ctrl-C (130, the run directory already cleaned up) the process leaves at once:
    something in the interpreter's teardown (not pinned down; native libraries are
    loaded by then) turned that status into 1 about one time in three when the
    interrupt landed in the model build."""
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
