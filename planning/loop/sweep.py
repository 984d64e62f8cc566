"""Many exploration runs in parallel: a local process pool, or a Ray cluster.

:func:`sweep` runs :func:`planning.loop.explore.explore` for every (object, seed, policy) into
``OUT/runs/<object>-<seed>-<policy>-<key>/``, where ``key`` is a hash of everything the run
depends on (the object spec and, for a mesh file, its bytes; the seed, the policy, the
settings, and the package's own source,
:func:`graspsense.modeling.base.files.source_fingerprint`), so a changed setting, another
file of the same name or changed code is a new run (a sweep of other code in the same
folder once counted the first code's runs as its own). It is
resumable: a finished run (its directory exists; runs are written atomically) is kept
and read, not run again; a run that fails, a finished run whose ``run.json`` is damaged,
and a run whose process dies (pybullet can crash the interpreter on a bad mesh) are
recorded with their error in ``OUT/failed/<name>.json`` and the sweep goes on (a later
sweep tries them again). The summary is one row per run in ``OUT/summary.csv`` and
``OUT/summary.json``, with ``OUT/figures/success_vs_touches.png`` and
``OUT/figures/error_vs_touches.png`` (per policy: the share of its runs that held within
so many probes, and each run's Chamfer error near the contacts against its probes).

Workers: each run in a process of its own (spawned, so each has its own pybullet and
Open3D; at most ``workers`` at once), which dies with the sweep (Linux: the parent's death
signals it; and on Ctrl-C or an error the sweep ends the ones running); with
``ray`` set, Ray tasks on the cluster at that address, or on a local Ray instance started
for the sweep when it is ``"local"`` (Ray is the optional extra ``graspsense[ray]``).
Runs are deterministic given (object, seed, policy, settings), so the pool, Ray and one
by one give the same rows (timings aside).
"""

from __future__ import annotations

import csv
import functools
import io
import json
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import write_text
from graspsense.modeling.base.metrics import finite_median

__all__ = ["sweep", "run_one", "run_key", "ROW_KEYS"]

ROW_KEYS = ("name", "object", "seed", "policy", "status", "held", "trusted", "touches_used",
            "touches_to_hold", "grasp_contacts", "epsilon", "chamfer_before_m",
            "chamfer_after_m", "near_chamfer_before_m", "near_chamfer_after_m",
            "near_in_prisms_before", "near_in_prisms_after", "chamfer_by_probe_m", "wall_s",
            "error")


def run_key(obj, seed, policy, settings) -> str:
    """Ten hex digits of a hash of what the run depends on: the object spec (and a mesh
    file's bytes), the seed, the policy, the settings and the code
    (:func:`_code`)."""
    import hashlib

    h = hashlib.sha256()
    h.update(json.dumps({"object": obj, "seed": int(seed), "policy": policy,
                         "settings": settings, "code": _code()}, sort_keys=True,
                        default=str).encode())
    path = Path(obj)
    if path.suffix.lower() in (".obj", ".stl") and path.is_file():
        h.update(path.read_bytes())
    return h.hexdigest()[:10]


@functools.lru_cache(maxsize=1)
def _code() -> str:
    """The package's source fingerprint, once per process."""
    from graspsense.modeling.base.files import source_fingerprint

    return source_fingerprint()


def _name(obj, seed, policy, settings=None) -> str:
    from graspsense.planning.loop.explore import run_name

    return f"{run_name(obj, seed)}-{policy}-{run_key(obj, seed, policy, settings or {})}"


def _finished(run_dir: Path) -> dict:
    """The summary metrics of a finished run's ``run.json``; ValueError when damaged."""
    from graspsense.modeling.base.files import read_json

    d = read_json(run_dir / "run.json", "run manifest")
    m = d.get("metrics") if isinstance(d, dict) else None
    if not isinstance(m, dict) or not isinstance(m.get("timings_s", {}), dict):
        raise ValueError(f"{run_dir}/run.json: no summary metrics ('metrics')")
    return m


def _fail(root: Path, name, obj, seed, policy, msg: str) -> dict:
    write_text(root / "failed" / f"{name}.json", json.dumps(
        {"name": name, "object": obj, "seed": seed, "policy": policy, "error": msg}) + "\n")
    return _row(name, obj, seed, policy, error=msg)


def _row(name, obj, seed, policy, summary=None, error=None) -> dict:
    s = summary or {}
    r = {"name": name, "object": obj, "seed": seed, "policy": policy,
         "status": "failed" if error else "done", "error": error}
    for k in ROW_KEYS:
        if k not in r:
            r[k] = s.get(k)
    r["wall_s"] = s.get("timings_s", {}).get("wall_s")
    return r


def run_one(obj: str, seed: int, policy: str, out: str, settings: dict) -> dict:
    """One sweep run (in a worker): explore into ``out/runs/<name>``; a failure becomes
    a row with its error (and ``out/failed/<name>.json``), not an exception."""
    from graspsense.planning.loop.agent import AgentConfig
    from graspsense.planning.loop.explore import explore

    name = _name(obj, seed, policy, settings)
    root = Path(out)
    run_dir = root / "runs" / name
    failed = root / "failed" / f"{name}.json"
    if run_dir.exists():
        try:
            return _row(name, obj, seed, policy, _finished(run_dir))
        except ValueError as exc:
            return _fail(root, name, obj, seed, policy,
                         f"the finished run is damaged: {str(exc).splitlines()[0]}")
    try:
        cfg = AgentConfig(policy=policy, seed=seed, touches=settings.get("touches", 8),
                          task=settings.get("task", "hypercube"),
                          trust=settings.get("trust", AgentConfig.trust),
                          touch_floor=settings.get("touch_floor", AgentConfig.touch_floor),
                          touch_rules=settings.get("touch_rules", "local"),
                          touch_all=settings.get("touch_all", False),
                          contours=settings.get("contours", True),
                          known_surface=settings.get("known_surface",
                                                     AgentConfig.known_surface),
                          fallback=settings.get("fallback", True),
                          trusted_first=settings.get("trusted_first", True))
        summary = explore(obj, out=run_dir, views=settings.get("views", 12), seed=seed,
                          config=cfg, size=tuple(settings.get("size", (640, 480))),
                          report=settings.get("report", True))
        if failed.exists():
            failed.unlink()
        return _row(name, obj, seed, policy, summary)
    except Exception as exc:  # recorded, and the sweep goes on
        return _fail(root, name, obj, seed, policy,
                     f"{type(exc).__name__}: {exc}".splitlines()[0])


def sweep(objects, seeds: int, policies=("task",), out="runs/sweep", workers: int = 2,
          ray: str | None = None, settings: dict | None = None, progress=None) -> dict:
    """Run the sweep (module doc); returns ``{"rows": [...], "by_policy": {...}}``.

    Raises
    ------
    ValueError
        Empty object list, seeds or workers below 1, an unknown policy, or ``ray`` given
        without Ray installed.
    """
    from graspsense.planning.loop.agent import POLICIES

    objects = [o for o in objects if o]
    if not objects:
        raise ValueError("sweep needs at least one object")
    if int(seeds) != seeds or seeds < 1:
        raise ValueError(f"seeds must be a whole number >= 1, got {seeds}")
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers must be a whole number >= 1, got {workers}")
    for p in policies:
        if p not in POLICIES:
            raise ValueError(f"unknown policy '{p}'; expected one of {', '.join(POLICIES)}")
    settings = dict(settings or {})
    root = _sweep_root(Path(out))
    jobs = [(o, s, p) for o in objects for s in range(int(seeds)) for p in policies]
    say = progress or (lambda m: None)
    done = sum((root / "runs" / _name(*j, settings)).exists() for j in jobs)
    say(f"sweep: {len(jobs)} runs, {done} already finished, "
        f"{'Ray at ' + ray if ray else f'{workers} worker processes'}")
    if ray:
        rows = _run_ray(jobs, root, settings, ray, workers, say)
    else:
        rows = _run_pool(jobs, root, settings, workers, say)
    order = {j: k for k, j in enumerate(jobs)}
    rows.sort(key=lambda r: order[(r["object"], r["seed"], r["policy"])])
    result = {"rows": rows, "by_policy": _by_policy(rows), "settings": settings,
              "backend": f"ray:{ray}" if ray else f"pool:{workers}"}
    _write_summary(root, result)
    _figures(root, rows)
    return result


def _sweep_root(root: Path) -> Path:
    """The sweep folder: new, empty, or an earlier sweep's (resumed); anything else is
    refused (module :mod:`graspsense.modeling.base.outdirs`)."""
    from graspsense.modeling.base.outdirs import OUTPUT_FORMAT, OUTPUT_MARKER, check_out

    check_out(root, "sweep", force=True)
    root.mkdir(parents=True, exist_ok=True)
    if not (root / OUTPUT_MARKER).exists():
        write_text(root / OUTPUT_MARKER, json.dumps({"format": OUTPUT_FORMAT,
                                                     "kind": "sweep"}) + "\n")
    return root


def _child(job, root: str, settings: dict, conn) -> None:  # pragma: no cover - a child
    """One run in a process of its own: it dies with its parent (Linux), unwinds on
    SIGTERM like Ctrl-C (its partial run folder removed), and sends its row back."""
    import signal

    from graspsense.modeling.base.outdirs import Terminated

    def stop(signum, frame):
        raise Terminated

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides on Ctrl-C
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    conn.send(run_one(*job, root, settings))
    conn.close()


def _died(proc) -> str:
    import signal

    code = proc.exitcode
    if code is not None and code < 0:
        try:
            what = signal.Signals(-code).name
        except ValueError:
            what = f"signal {-code}"
        return f"the run's process died ({what}; pybullet or a native library crashed)"
    return f"the run's process ended with exit code {code} before giving its result"


def _run_pool(jobs, root, settings, workers, say):
    """Each run in its own spawned process, at most ``workers`` at once; a process that
    dies is a failed run, not a failed sweep."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")
    todo, running, rows = list(jobs), {}, []
    try:
        while todo or running:
            while todo and len(running) < workers:
                job = todo.pop(0)
                recv, send = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(job, str(root), settings, send),
                                   daemon=True)
                proc.start()
                send.close()
                running[recv] = (proc, job)
            for recv in wait(list(running)):
                proc, job = running.pop(recv)
                try:
                    row = recv.recv()
                except (EOFError, OSError):
                    proc.join()
                    name = _name(*job, settings)
                    row = _fail(root, name, *job, f"{_died(proc)} on {job[0]}")
                proc.join()
                recv.close()
                rows.append(row)
                say(f"sweep: {len(rows)}/{len(jobs)} {row['name']}: {row['status']}")
    except BaseException:
        for proc, _ in running.values():
            proc.terminate()  # SIGTERM: each removes its partial run folder
        for proc, _ in running.values():
            proc.join(timeout=30)
            if proc.is_alive():
                proc.kill()
        raise
    return rows


def _run_ray(jobs, root, settings, address, workers, say):
    try:
        import ray
    except ImportError as exc:
        raise ValueError("--ray needs Ray: pip install 'graspsense[ray]'") from exc
    started = False
    if not ray.is_initialized():
        if address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                     configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        started = True
    try:
        task = ray.remote(num_cpus=1)(run_one)
        refs = {task.remote(*j, str(root.resolve()), settings): j for j in jobs}
        rows = []
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                rows.append(ray.get(ready[0]))
            except ray.exceptions.RayError as exc:  # a worker that died: a failed run
                job = refs[ready[0]]
                rows.append(_fail(root, _name(*job, settings), *job,
                                  f"the run's Ray worker failed ({type(exc).__name__})"))
            say(f"sweep: {len(rows)}/{len(jobs)} {rows[-1]['name']}: {rows[-1]['status']}")
        return rows
    finally:
        if started:
            ray.shutdown()


def _by_policy(rows) -> dict:
    out = {}
    for p in sorted({r["policy"] for r in rows}):
        rs = [r for r in rows if r["policy"] == p and r["status"] == "done"]
        if not rs:
            continue
        # touches to a holding grasp: a run that never held counts as more than any budget
        tth = [r["touches_to_hold"] if r["held"] else np.inf for r in rs]
        out[p] = {"runs": len(rs), "held": int(sum(bool(r["held"]) for r in rs)),
                  "success_rate": float(np.mean([bool(r["held"]) for r in rs])),
                  "median_touches_to_hold": float(np.median(tth)),
                  "median_touches_used": finite_median([r["touches_used"] for r in rs]),
                  "median_near_chamfer_after_m": finite_median([r["near_chamfer_after_m"]
                                                          for r in rs]),
                  "median_chamfer_after_m": finite_median([r["chamfer_after_m"] for r in rs])}
    return out


def _write_summary(root: Path, result) -> None:
    from graspsense.modeling.base.files import write_json

    write_json(root / "summary.json", result)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(ROW_KEYS))
    w.writeheader()
    for r in result["rows"]:
        w.writerow({k: r.get(k) for k in ROW_KEYS})
    write_text(root / "summary.csv", buf.getvalue())


def _figures(root: Path, rows) -> None:
    from graspsense.modeling.base.plots import pyplot, save_png

    plt = pyplot()
    done = [r for r in rows if r["status"] == "done"]
    pols = sorted({r["policy"] for r in done})
    fig, ax = plt.subplots(figsize=(6, 4))
    fig2, ax2 = plt.subplots(figsize=(6, 4))
    for k, p in enumerate(pols):
        rs = [r for r in done if r["policy"] == p]
        t = np.array([r["touches_used"] for r in rs], dtype=float)
        # the share of all this policy's runs that held within x probes
        tth = np.array([r["touches_to_hold"] if r["held"] and r["touches_to_hold"] is not None
                        else np.inf for r in rs], dtype=float)
        xs = np.arange(0, int(np.nanmax(t)) + 1 if len(t) else 1)
        ax.step(xs, [(tth <= x).mean() for x in xs], where="post", label=p, color=f"C{k}")
        err = np.array([np.nan if r["near_chamfer_after_m"] is None else
                        r["near_chamfer_after_m"] for r in rs], dtype=float)
        ax2.scatter(t, err * 1e3, label=p, color=f"C{k}", s=20)
    ax.set_xlabel("probes")
    ax.set_ylabel("share of runs holding within that many probes")
    ax.set_ylim(-0.05, 1.05)
    if pols:
        ax.legend(fontsize=8)
        ax2.legend(fontsize=8)
    ax.set_title("success rate against touches", fontsize=9)
    save_png(fig, root / "figures" / "success_vs_touches.png", dpi=80)
    ax2.set_xlabel("touches used")
    ax2.set_ylabel("Chamfer near the contacts (mm)")
    ax2.set_title("reconstruction error near the contacts against touches", fontsize=9)
    save_png(fig2, root / "figures" / "error_vs_touches.png", dpi=80)
