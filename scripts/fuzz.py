"""Fuzz the command line as an adversarial user would, and print the table by group.

Usage: python scripts/fuzz.py [--out DIR] [--workers N] [--json]

Valid inputs of every format are made first by the commands themselves (a fixture, a
render, a closed-loop run); then each case mutates one (truncated, retyped, deepened,
NaN/Inf, huge, paths that climb out) or gives an option out of its range, and runs
``graspsense`` on it in a process of its own with a 10 s limit, recording its exit code,
stderr, peak memory, time, and whether anything was written where it should not be.

An outcome is one of:

- ``clean``: exit 2 and one line ``graspsense: error: ...`` on stderr, nothing written;
- ``exit 0``: the command ran. Right when the mutation left the input valid (a coordinate
  of -1, an optional field dropped, int64 ids), wrong when it did not (a bad input
  accepted): each is listed on stderr to be read;
- ``diverges``: exit 1 from ``replay``, naming the first step where a tampered record
  differs from what the replay computes (the replay's purpose, not a failure);
- ``unexpected``: exit 1, one line naming an unexpected error;
- ``traceback``: a Python traceback on stderr;
- ``crash``: the interpreter died of a signal;
- ``slow``: over 10 s; ``memory``: over 2 GB peak;
- ``wrote``: the refused command still left files behind.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

EXE = str(Path(sys.executable).with_name("graspsense"))
LIMIT_S = 10.0
LIMIT_BYTES = 2 << 30
NESTED = "[" * 5000 + "]" * 5000


def sh(*argv, cwd=None):
    r = subprocess.run([EXE, *map(str, argv)], capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        raise SystemExit(f"set-up failed: {' '.join(map(str, argv))}\n{r.stderr}")


def base_inputs(d: Path) -> dict:
    """Valid inputs of every format."""
    sh("fixture", "--object", "cube", "--touches", "3", "--out", d / "fx")
    sh("sim", "render", "--object", "cube", "--views", "3", "--size", "96x72", "--out",
       d / "run")
    sh("explore", "--views", "3", "--size", "96x72", "--touches", "1", "--out", d / "loop")
    (d / "task.json").write_text(json.dumps({"directions": [
        {"basis": [1, 0, 0], "alpha_plus": 1, "alpha_minus": -1},
        {"basis": [0, 1, 0]}]}))
    (d / "vertices.json").write_text(json.dumps({"vertices": [[0, 0], [2, 0], [2, 1], [0, 1]]}))
    (d / "grasp.json").write_text(json.dumps({"contacts": [
        {"p_O": [0.03, 0, 0.03], "n_O": [-1, 0, 0]},
        {"p_O": [-0.03, 0.012, 0.03], "n_O": [1, 0, 0]},
        {"p_O": [-0.03, -0.012, 0.03], "n_O": [1, 0, 0]}]}))
    (d / "poses.json").write_text(json.dumps({"poses": [
        {"eye": [0.3, 0, 0.2], "target": [0, 0, 0.03]}]}))
    return {"fx": d / "fx", "run": d / "run", "loop": d / "loop"}


# -- mutations of a JSON value ----------------------------------------------------------------
RETYPES = [None, "x", -1, 1e308, float("nan"), float("inf"), True, [], {}, [[1, 2]], 10**30]


def _paths(v, prefix=()):
    """Every (path, value) in a JSON value, lists cut to their first two items."""
    yield prefix, v
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _paths(x, prefix + (k,))
    elif isinstance(v, list):
        for i, x in enumerate(v[:2]):
            yield from _paths(x, prefix + (i,))


def _set(v, path, new):
    if not path:
        return new
    v = json.loads(json.dumps(v))
    cur = v
    for p in path[:-1]:
        cur = cur[p]
    cur[path[-1]] = new
    return v


def json_mutations(text: str, max_cases: int, rng, skip=()) -> list:
    """(label, new text) mutations of the JSON ``text``: truncations, retyped fields
    (except under the top-level keys ``skip``), deepened, and a huge list."""
    v = json.loads(text)
    out = [("empty", ""), ("truncated", text[: len(text) // 2]), ("binary", "\x00\xff" * 8),
           ("deepened", NESTED), ("wrapped deep", "[" * 40 + text + "]" * 40)]
    paths = [p for p, _ in _paths(v) if p and p[0] not in skip]
    rng.shuffle(paths)
    for p in paths:
        for i in rng.choice(len(RETYPES), size=2, replace=False):
            new = RETYPES[i]
            out.append((f"{'.'.join(map(str, p))}={json.dumps(new)[:12]}",
                        json.dumps(_set(v, p, new), allow_nan=True)))
    return out[:max_cases]


# -- cases ----------------------------------------------------------------------------------
def cases(b: dict, d: Path, rng) -> list:
    """(group, label, argv, out-path-that-must-not-appear, files to write) per case."""
    C = []
    fx, runp, loop = b["fx"], b["run"], b["loop"]

    def add(group, label, argv, out=None, files=None):
        C.append({"group": group, "label": label, "argv": [str(a) for a in argv],
                  "out": None if out is None else str(out), "files": files or {}})

    # user-written JSON files
    users = {
        "polygon": (d / "vertices.json", lambda f: ["plan", "--shape", "polygon",
                                                   "--vertices", f, "--contacts", "3",
                                                   "--task", "hypercube"]),
        "task": (d / "task.json", lambda f: ["plan", "--shape", "square", "--contacts", "3",
                                            "--task", f]),
        "grasp": (d / "grasp.json", lambda f: ["sim", "trial", "--object", "cube",
                                              "--grasp", f]),
        "poses": (d / "poses.json", lambda f: ["sim", "render", "--object", "cube",
                                              "--poses", f, "--size", "64x48", "--out",
                                              "OUT"]),
    }
    for name, (src, argv) in users.items():
        for label, text in json_mutations(src.read_text(), 30, rng):
            f = f"CASE/{name}.json"
            a = [x if x != "OUT" else "CASE/out" for x in argv(f)]
            add(f"json: {name}", label, a, "CASE/out" if "OUT" in argv(f) else None,
                {f: text})
    # touches.jsonl
    lines = (fx / "touches.jsonl").read_text().splitlines()
    for label, text in json_mutations(lines[0], 40, rng):
        add("jsonl: touches", label, ["model", "--patches", fx / "patches.npz", "--touches",
                                      "CASE/t.jsonl", "--out", "CASE/out"], "CASE/out",
            {"CASE/t.jsonl": text + "\n" + "\n".join(lines[1:]) + "\n"})
    # run files: frames.json, transforms.json (NeRF), run.json, steps.jsonl, trial.json
    for name, target, argv in (
            ("frames.json", runp, lambda r: ["perceive", r, "--out", "CASE/out"]),
            ("transforms.json", runp, lambda r: ["replay", r, "--out", "CASE/out"]),
            ("run.json", loop, lambda r: ["replay", r, "--out", "CASE/out"]),
            ("trial.json", loop, lambda r: ["replay", r, "--out", "CASE/out"])):
        # run.json's metrics are the run's outputs: replay recomputes them and reads none
        muts = json_mutations((target / name).read_text(), 40, rng,
                              skip=("metrics",) if name == "run.json" else ())
        if name in ("frames.json", "transforms.json"):
            key = "file" if name == "frames.json" else "file_path"
            d0 = json.loads((target / name).read_text())
            for bad in ("../../outside/x.png", "/etc/hostname", "frames/../../../x"):
                d1 = json.loads(json.dumps(d0))
                d1["frames"][0][key] = bad
                muts.append((f"frames[0].{key}={bad}", json.dumps(d1)))
        if name == "run.json":
            d0 = json.loads((target / name).read_text())
            for k, bad in (("task", "/etc/passwd"), ("task", "../../x.json"),
                           ("fingers", 100), ("touches", 10**9), ("views", 10**6)):
                d1 = json.loads(json.dumps(d0))
                d1["config"]["agent"][k] = bad
                muts.append((f"agent.{k}={bad}", json.dumps(d1)))
        for label, text in muts:
            files = {"COPY": str(target), f"CASE/run/{name}": text}
            if name == "transforms.json":  # a NeRF folder: no frames.json beside it
                files["CASE/run/frames.json"] = None
            add(f"run: {name}", label, argv("CASE/run"), "CASE/out", files)
    steps = (loop / "steps.jsonl").read_text().splitlines()
    for label, text in json_mutations(steps[1], 30, rng):
        add("run: steps.jsonl", label, ["replay", "CASE/run", "--out", "CASE/out"],
            "CASE/out", {"COPY": str(loop), "CASE/run/steps.jsonl":
                         "\n".join([steps[0], text] + steps[2:]) + "\n"})
    # npz patch files
    good = (fx / "patches.npz").read_bytes()
    npz = {"empty": b"", "truncated": good[: len(good) // 2], "garbage": os.urandom(400)}
    for label, raw in npz.items():
        add("npz", label, ["model", "--patches", "CASE/p.npz", "--out", "CASE/out"],
            "CASE/out", {"CASE/p.npz": raw})
    mods = {"complex": lambda a: a.astype(complex), "str": lambda a: a.astype(str),
            "int": lambda a: np.round(a * 1000).astype(int),
            "float16": lambda a: a.astype(np.float16), "nan": lambda a: a * np.nan,
            "object": lambda a: np.array([a], dtype=object), "2-D": lambda a: a[..., 0],
            "missing": None}
    for field in ("triangles", "uncertainty", "normals", "provenance", "ids", "tilt"):
        for label in mods:
            add("npz", f"{field} {label}", ["model", "--patches", "CASE/p.npz", "--out",
                                           "CASE/out"], "CASE/out",
                {"CASE/p.npz": ("NPZ", field, label)})
    for label in ("huge header", "bomb"):
        add("npz", label, ["model", "--patches", "CASE/p.npz", "--out", "CASE/out"],
            "CASE/out", {"CASE/p.npz": ("NPZ", None, label)})
    # meshes
    tet = "v 0 0 0\nv S 0 0\nv 0 S 0\nv 0 0 S\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    meshes = {"empty": "", "garbage": "\x00\x01garbage\n" * 5,
              "one triangle": "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nf 1 2 3\n",
              "tiny": tet.replace("S", "0.0001"), "huge extent": tet.replace("S", "1000"),
              "flat": "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0.05 0.05 0\n"
                      "f 1 2 3\nf 2 4 3\nf 1 3 2\nf 2 3 4\n",
              "nan": tet.replace("S", "0.05").replace("v 0 0 0", "v nan 0 0"),
              "inf": tet.replace("S", "inf"), "bad index": tet.replace("S", "0.05") +
              "f 1 2 99\n", "many faces": ("MANY",)}
    for label, text in meshes.items():
        for cmd in (["sim", "probe", "--object", "CASE/m.obj", "--origin", "0.2,0,0.03",
                     "--toward", "0,0,0.03"],
                    ["sim", "render", "--object", "CASE/m.obj", "--views", "1", "--size",
                     "64x48", "--out", "CASE/out"],
                    ["grasp", "--object", "CASE/m.obj", "--no-trial", "--out", "CASE/out"]):
            add("mesh", f"{label} ({cmd[0]} {cmd[1]})", cmd,
                "CASE/out" if "--out" in cmd else None, {"CASE/m.obj": text})
    # options past their bounds, and nonsense values
    opts = [
        (["force-model", "--shape", "square"], "--samples", ["2", "100000000", "x", "nan"]),
        (["force-model"], "--shape", ["ngon:100000", "ngon:inf", "ngon:2", "ellipse:inf,1",
                                      "ellipse:0,1", "ngon:", "blob"]),
        (["policy", "--shape", "square", "--fixed", "0"], "--points",
         ["1", "100000000", "-5"]),
        (["policy", "--shape", "square"], "--fixed", ["nan", "inf", "1e300", "x"]),
        (["plan", "--shape", "square", "--task", "hypercube"], "--contacts",
         ["0", "-1", "1000", "x"]),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube"], "--bins",
         ["0", "100000000"]),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube"],
         "--harmonics", ["-1", "100000", "many"]),
        (["plan", "--shape", "square", "--contacts", "3"], "--task",
         ["", "+qq", "fx,fx", "/dev/zero", "/etc/passwd"]),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube"], "--mu",
         ["-1", "nan", "inf", "1e300"]),
        (["explore", "--out", "CASE/out"], "--views", ["2", "100000", "x"]),
        (["explore", "--out", "CASE/out"], "--touches", ["-1", "100000"]),
        (["explore", "--out", "CASE/out"], "--fingers", ["1", "100"]),
        (["explore", "--out", "CASE/out"], "--size", ["100000x100000", "0x0", "64", "axb"]),
        (["explore", "--out", "CASE/out"], "--trust-mm", ["0", "nan", "-1"]),
        (["explore", "--out", "CASE/out"], "--seed", ["-1", "1e3", "99999999999"]),
        (["explore", "--out", "CASE/out"], "--trials", ["0", "1000"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--size",
         ["100000x100000", "5x5"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--views",
         ["0", "100000"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--touches",
         ["100000", "-1"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--elevation",
         ["1e300", "nan", "91", "x"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--radius",
         ["0", "-1", "1e9"]),
        (["sim", "render", "--object", "cube", "--out", "CASE/out"], "--fov",
         ["0", "180", "nan"]),
        (["sim", "probe", "--object", "cube", "--origin", "0.2,0,0.03", "--toward",
          "0,0,0.03"], "--sigma-p", ["nan", "-1", "inf"]),
        (["sim", "probe", "--object", "cube", "--toward", "0,0,0.03"], "--origin",
         ["1,2", "nan,0,0", "x", "1e400,0,0"]),
        (["sim", "probe", "--object", "cube", "--origin", "0.2,0,0.03", "--toward",
          "0,0,0.03"], "--reach", ["0", "nan", "1e9"]),
        (["fixture", "--out", "CASE/out"], "--touches", ["10000000", "-1"]),
        (["fixture", "--out", "CASE/out"], "--perturb", ["nan", "-1", "1e9"]),
        (["model", "--patches", str(fx / "patches.npz"), "--out", "CASE/out"], "--grid",
         ["100000x100000", "0x0", "axb", "8"]),
        (["model", "--patches", str(fx / "patches.npz"), "--out", "CASE/out"], "--edges",
         ["1000000", "0"]),
        (["model", "--patches", str(fx / "patches.npz"), "--out", "CASE/out"],
         "--harmonics", ["100000x100000", "-1x2"]),
        (["sweep", "--objects", "cube", "--out", "CASE/out"], "--seeds", ["0", "100000"]),
        (["sweep", "--objects", "cube", "--seeds", "1", "--out", "CASE/out"], "--workers",
         ["0", "1000"]),
        (["bench", "planar"], "--seeds", ["-1", "100000000"]),
        (["perceive", str(runp), "--out", "CASE/out"], "--neighbours", ["0", "1000"]),
        (["grasp", "--object", "cube", "--out", "CASE/out"], "--fingers", ["100", "1"]),
        (["grasp", "--object", "cube", "--out", "CASE/out"], "--time-limit",
         ["0", "nan", "1e30"]),
    ]
    for base, flag, values in opts:
        for v in values:
            add("options", f"{base[0]} {flag} {v}", base + [flag, v],
                "CASE/out" if "CASE/out" in base else None)
    return C


def _npz_file(path: Path, fx: Path, field, label):
    with np.load(fx / "patches.npz") as z:
        a = dict(z)
    if label == "huge header":
        import io

        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                                   "shape": (10**11, 3, 3)})
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("triangles.npy", buf.getvalue() + b"\0" * 72)
            z.writestr("uncertainty.npy", buf.getvalue())
        return
    if label == "bomb":  # 5 GB of zeros, a few MB compressed
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            with z.open("triangles.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order":
                                                          False, "shape": (70_000_000, 3, 3)})
                zero = b"\0" * (1 << 24)
                for _ in range(5 * 1024 // 16):
                    fh.write(zero)
        return
    if field not in a:
        np.savez(path, **a)
        return
    mods = {"complex": lambda x: x.astype(complex), "str": lambda x: x.astype(str),
            "int": lambda x: np.round(x * 1000).astype(int),
            "float16": lambda x: x.astype(np.float16), "nan": lambda x: x * np.nan,
            "object": lambda x: np.array([x], dtype=object), "2-D": lambda x: x[..., 0]}
    if label == "missing":
        a.pop(field)
    else:
        try:
            a[field] = mods[label](a[field].astype(np.float64))
        except (TypeError, ValueError, IndexError, OverflowError):
            a[field] = np.array(["x"])
    np.savez(path, **a)


def _spawn(argv, cwd: Path):
    """Run ``graspsense ARGV`` in ``cwd``: (exit code or None after the time limit, or
    minus the signal; stderr; seconds; peak resident memory in bytes, from wait4)."""
    errf = cwd / ".stderr"
    t0 = time.perf_counter()
    with open(errf, "w") as fh:
        proc = subprocess.Popen([EXE, *argv], stdout=subprocess.DEVNULL, stderr=fh, cwd=cwd,
                                env={**os.environ, "MPLBACKEND": "Agg"})
        code, rss = None, 0
        while time.perf_counter() - t0 < LIMIT_S:
            pid, status, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                code = os.waitstatus_to_exitcode(status)
                rss = ru.ru_maxrss * 1024
                break
            time.sleep(0.02)
        else:
            proc.kill()
            os.wait4(proc.pid, 0)
        proc.returncode = code if code is not None else -9  # reaped: Popen must not wait
    err = errf.read_text(errors="replace")
    errf.unlink()
    return code, err, time.perf_counter() - t0, rss


def run_case(c, root: Path, fx: Path, k: int) -> dict:
    try:
        return _run_case(c, root, fx, k)
    except Exception as exc:  # the harness's own failure, reported, not fatal
        return {"group": c["group"], "label": c["label"], "outcome": "harness error",
                "code": None, "seconds": 0.0, "rss_mb": 0,
                "message": f"{type(exc).__name__}: {exc}"[:200], "wrote": []}


def _run_case(c, root: Path, fx: Path, k: int) -> dict:
    case = root / f"c{k:04d}"
    case.mkdir()
    argv = [a.replace("CASE", str(case)) for a in c["argv"]]
    for name, content in c["files"].items():
        if name == "COPY":
            shutil.copytree(content, case / "run")
            continue
        p = Path(name.replace("CASE", str(case)))
        p.parent.mkdir(parents=True, exist_ok=True)
        if content is None:
            p.unlink()
        elif isinstance(content, tuple) and content and content[0] == "NPZ":
            _npz_file(p, fx, content[1], content[2])
        elif content == ("MANY",):
            n = 210_000
            v = np.random.default_rng(0).uniform(0, 0.05, (n + 2, 3))
            p.write_text("".join(f"v {a:.4f} {b:.4f} {c_:.4f}\n" for a, b, c_ in v)
                         + "".join(f"f {i + 1} {i + 2} {i + 3}\n" for i in range(n)))
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, errors="surrogateescape")
    before = sorted(str(p) for p in case.rglob("*"))
    code, err, dt, rss = _spawn(argv, case)
    lines = [x for x in err.splitlines() if x.strip()]
    # what graspsense itself says (progress lines before an error are fine; a warning from
    # a library is not)
    said = [x for x in lines if x.startswith("graspsense:") or "Warning" in x]
    after = sorted(str(p) for p in case.rglob("*"))
    wrote = [p for p in after if p not in before]
    if code is None:
        outcome = "slow"
    elif code < 0 or code > 128:
        outcome = "crash"
    elif "Traceback" in err:
        outcome = "traceback"
    elif rss > LIMIT_BYTES:
        outcome = "memory"
    elif code == 0:
        outcome = "exit 0"
    elif code == 2 and len(said) == 1 and said[0].startswith("graspsense: error:"):
        outcome = "wrote" if wrote else "clean"
    elif code == 1 and len(said) == 1 and said[0].startswith("graspsense: replay diverges"):
        outcome = "diverges"
    elif code == 1 and len(said) == 1 and "unexpected error" in said[0]:
        outcome = "unexpected"
    else:
        outcome = f"exit {code}"
    shutil.rmtree(case, ignore_errors=True)
    return {"group": c["group"], "label": c["label"], "outcome": outcome, "code": code,
            "seconds": round(dt, 2), "rss_mb": round(rss / 1e6), "message": lines[-1][:200]
            if lines else "", "wrote": wrote[:3]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write every case's outcome here (JSON)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory() as tmpd:
        d = Path(tmpd)
        b = base_inputs(d / "base")
        C = cases(b, d / "base", rng)
        print(f"fuzz: {len(C)} cases", file=sys.stderr)
        (d / "cases").mkdir()
        with ThreadPoolExecutor(args.workers) as ex:
            res = list(ex.map(lambda kc: run_case(kc[1], d / "cases", b["fx"], kc[0]),
                              enumerate(C)))
    groups = {}
    for r in res:
        g = groups.setdefault(r["group"], {})
        g[r["outcome"]] = g.get(r["outcome"], 0) + 1
    print("| group | cases | clean exit 2 | other outcomes | slowest s | peak MB |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, g in groups.items():
        rs = [r for r in res if r["group"] == name]
        other = ", ".join(f"{v} {k}" for k, v in g.items() if k != "clean") or "-"
        print(f"| {name} | {len(rs)} | {g.get('clean', 0)} | {other} | "
              f"{max(r['seconds'] for r in rs):.1f} | {max(r['rss_mb'] for r in rs)} |")
    tot = {k: sum(g.get(k, 0) for g in groups.values()) for k in
           {o for g in groups.values() for o in g}}
    print(f"| all | {len(res)} | {tot.get('clean', 0)} | "
          f"{', '.join(f'{v} {k}' for k, v in tot.items() if k != 'clean') or '-'} | "
          f"{max(r['seconds'] for r in res):.1f} | {max(r['rss_mb'] for r in res)} |")
    for r in res:
        if r["outcome"] != "clean":
            print(f"  {r['outcome']}: {r['group']}: {r['label']}: {r['message']}",
                  file=sys.stderr)
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
