"""The planar commands: force-model, policy, plan, regrasp and the planar demo."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from graspsense.modeling.base.files import clean_json, write_text
from graspsense.planning.cli.common import (
    CONTACT_HELP,
    HARMONICS_HELP,
    METHOD_HELP,
    RULE_HELP,
    SEED_HELP,
    TASK_HELP,
    Bounded,
    UsageError,
    _add_contact,
    _add_out,
    _add_shape,
    _building,
    _check_out,
    _contact,
    _contour,
    _emit,
    _floats,
    _jsonable,
    _problem,
)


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
           "efficiency": clean_json(quality.efficiency.tolist()), "rank": quality.rank}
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
                 "relocations": res.relocations, "slides": res.slides,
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
            "moves": [{"contact": m.contact, "from": m.lifted_from, "to": m.placed_at}
                      for m in st.moves],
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


def cmd_demo(args):
    """The planar demo: a regrasp sequence on the square, with its figures."""
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.modeling.planar.force_model import ExactForceModel, build_force_model
    from graspsense.planning.planar.figures import force_model_figure, policy_figure, regrasp_figure
    from graspsense.planning.planar.policy import migration_policy

    t0 = time.perf_counter()
    out = _check_out(args, "demo")
    contour = make_contour("square")
    args.shape, args.vertices, args.inaccessible = "square", None, None
    specs = ["hypercube", "deemphasise_fx", "+mz"]
    from graspsense.planning.tasks import deemphasise, parse_task

    tasks = [parse_task("hypercube"), deemphasise("fx", 0.2), parse_task("+mz")]
    make, stages = _regrasp_run(args, tasks, contour)
    exact = ExactForceModel(contour, _contact(args))
    series = build_force_model(exact, args.samples, 8)
    with _building(args, "demo") as built:
        figs = built.path / "figures"
        written = [force_model_figure(exact, series, args.samples, figs / "force_model.png",
                                      f"square, {args.contact}: N = {args.samples}, K = 8")]
        hyper = make(tasks[0])
        for k in (1, "exact"):
            pol = migration_policy(hyper, 0.0, model=hyper.model(k))
            written.append(policy_figure(pol.u, pol.du, pol.zeros, figs / f"policy_{k}.png",
                                         f"square: migration with a contact fixed at u = 0, "
                                         f"harmonics {k}", 0.0))
        written.append(regrasp_figure(make, stages, figs / "regrasp.png"))
        written = [out / p.relative_to(built.path) for p in written]
        summary = {"shape": "square", "contact": args.contact, "contacts": args.contacts,
                   "tasks": specs, "stages": _regrasp_payload(make, stages),
                   "figures": [str(p) for p in written], "time_s": time.perf_counter() - t0}
        write_text(built.path / "demo.json",
                   json.dumps(clean_json(summary), default=_jsonable) + "\n")
    figs = out / "figures"
    text = (f"planar demo: square, {args.contacts} {args.contact} contacts, regrasp "
            f"hypercube -> de-emphasised fx -> +Mz\n" + _regrasp_text(stages) +
            f"\nfigures in {figs}/ ({', '.join(p.name for p in written)}); summary "
            f"{out / 'demo.json'}; {summary['time_s']:.2f} s")
    _emit(args, summary, text)


def add_parsers(sub) -> None:
    """Add the subcommands force-model, policy, plan and regrasp to the subparsers ``sub``."""
    f = sub.add_parser("force-model", help="Fourier coefficients of a force diagram")
    _add_shape(f)
    _add_contact(f)
    f.add_argument("--samples", type=Bounded("samples"), default=64, help="N samples")
    f.add_argument("--harmonics", type=Bounded("harmonics"),
                   help="K harmonics (default min(8, (N-1)//2))")
    _add_out(f)
    f.set_defaults(func=cmd_force_model)

    q = sub.add_parser("policy", help="the Contact Geometry migration rule du(u)")
    _add_shape(q)
    _add_contact(q)
    q.add_argument("--fixed", type=Bounded("fixed", True), required=True,
                   help="surface coordinate U of the fixed contact")
    q.add_argument("--harmonics", default="exact", help=HARMONICS_HELP)
    q.add_argument("--task", default="hypercube", help=TASK_HELP)
    q.add_argument("--samples", type=Bounded("samples"), default=64,
                   help="samples of the force diagram over the contour")
    q.add_argument("--points", type=Bounded("points"), default=512, help="grid size for du(u)")
    q.add_argument("--inaccessible", help=argparse.SUPPRESS)
    _add_out(q)
    q.set_defaults(func=cmd_policy)

    pl = sub.add_parser("plan", help="synthesise a grasp")
    _add_shape(pl)
    _add_contact(pl)
    pl.add_argument("--contacts", type=Bounded("contacts"), required=True,
                    help="number of contacts")
    pl.add_argument("--task", required=True, help=TASK_HELP)
    pl.add_argument("--method", default="behaviours", choices=["behaviours", "astar"],
                    help=METHOD_HELP)
    pl.add_argument("--init", help="starting surface coordinates U1,U2,...")
    pl.add_argument("--inaccessible", help="arcs A:B,... no contact may enter")
    pl.add_argument("--ranges", help="per-contact ranges LO:HI,... (contact reach)")
    pl.add_argument("--harmonics", default="exact", help=HARMONICS_HELP)
    pl.add_argument("--samples", type=Bounded("samples"), default=64,
                   help="samples of the force diagram over the contour")
    pl.add_argument("--rule", default="steepest", choices=["steepest", "least"],
                    help=RULE_HELP)
    pl.add_argument("--bins", type=Bounded("bins"), default=64, help="A*: bins over the contour")
    pl.add_argument("--time-limit", type=Bounded("time-limit", True), default=120.0,
                    help="A*: seconds")
    pl.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    _add_out(pl)
    pl.set_defaults(func=cmd_plan)

    r = sub.add_parser("regrasp", help="run a task sequence from one grasp to the next")
    _add_shape(r)
    _add_contact(r)
    r.add_argument("--tasks", required=True, help="the task sequence T1;T2;..., each as --task "
                   "takes it (quote the ';')")
    r.add_argument("--contacts", type=Bounded("contacts"), default=4, help="number of contacts")
    r.add_argument("--init", help="starting surface coordinates U1,U2,...")
    r.add_argument("--inaccessible", help="arcs A:B,... no contact may enter")
    r.add_argument("--harmonics", default="exact", help=HARMONICS_HELP)
    r.add_argument("--samples", type=Bounded("samples"), default=64,
                   help="samples of the force diagram over the contour")
    r.add_argument("--rule", default="steepest", choices=["steepest", "least"], help=RULE_HELP)
    r.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    _add_out(r)
    r.set_defaults(func=cmd_regrasp)



def add_demo(sub) -> None:
    """The subcommand demo-planar (the planar regrasp demo), on ``sub``."""
    d = sub.add_parser("demo-planar", help="the planar regrasp demo: a task sequence on the "
                                           "square, with its figures")
    d.add_argument("--out", default="runs/demo-planar", help="folder for figures and summary "
                   "(an earlier demo there is replaced only with --force)")
    d.add_argument("--force", action="store_true",
                   help="replace an earlier demo at --out (it is kept as NAME.prev)")
    d.add_argument("--contact", default="friction", choices=["frictionless", "friction", "soft"],
                   help=CONTACT_HELP)
    d.add_argument("--mu", type=Bounded("mu", True), default=0.5,
                   help="Coulomb friction coefficient")
    d.add_argument("--gamma", type=Bounded("gamma", True), default=0.1,
                   help="soft contact: the finger pad's half-width, in contour units")
    d.add_argument("--contacts", type=Bounded("contacts"), default=4, help="number of contacts")
    d.add_argument("--samples", type=Bounded("samples"), default=64,
                   help="samples of the force diagram over the contour")
    d.add_argument("--harmonics", default="exact", help=HARMONICS_HELP)
    d.add_argument("--rule", default="steepest", choices=["steepest", "least"], help=RULE_HELP)
    d.add_argument("--seed", type=Bounded("seed"), default=0, help=SEED_HELP)
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_demo)
