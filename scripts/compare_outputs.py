"""Compare two runs of the same command, leaving out what is a measurement of time.

Used to show that a change which is meant to move code (not change behaviour) leaves the
outputs as they were. Two kinds of output are understood:

- two ``graspsense bench planar --out F`` JSON files: every run's plans (start, steps,
  restarts, error, residual, A*'s expansions and displacement) must be equal;
- two ``graspsense explore --out D`` run directories: ``steps.jsonl``, ``touches.jsonl``,
  ``trial.json`` and every ``model/*.npz`` must be equal.

Timings (keys ending in ``_s``, ``timings``, ratios of times, the machine) are left out.
Exit 0 when equal, 1 with the first difference otherwise.

Usage::

    python scripts/compare_outputs.py BEFORE AFTER
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

TIME_KEYS = {"timings", "timings_s", "machine", "ratio", "series_throughput", "overall",
             "per_config", "wall_s"}


def _strip(x):
    """Drop timing entries, recursively, from a JSON value."""
    if isinstance(x, dict):
        return {k: _strip(v) for k, v in x.items()
                if k not in TIME_KEYS and not k.endswith("_s")}
    if isinstance(x, list):
        return [_strip(v) for v in x]
    return x


def _first_difference(a, b, where="") -> str | None:
    if type(a) is not type(b):
        return f"{where}: {type(a).__name__} against {type(b).__name__}"
    if isinstance(a, dict):
        if set(a) != set(b):
            return f"{where}: keys {sorted(set(a) ^ set(b))} differ"
        for k in a:
            d = _first_difference(a[k], b[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items against {len(b)}"
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(u, v, f"{where}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{where}: {a!r} against {b!r}"


def _jsonl(path: Path) -> list:
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


def compare_runs(a: Path, b: Path) -> str | None:
    for name in ("steps.jsonl", "touches.jsonl"):
        d = _first_difference(_strip(_jsonl(a / name)), _strip(_jsonl(b / name)), name)
        if d:
            return d
    ta, tb = (json.loads((p / "trial.json").read_text()) for p in (a, b))
    d = _first_difference(_strip(ta), _strip(tb), "trial.json")
    if d:
        return d
    names = sorted(p.name for p in (a / "model").glob("*.npz"))
    if names != sorted(p.name for p in (b / "model").glob("*.npz")):
        return "model/: different files"
    for name in names:
        with np.load(a / "model" / name) as za, np.load(b / "model" / name) as zb:
            if sorted(za.files) != sorted(zb.files):
                return f"model/{name}: members differ"
            for k in za.files:
                if not np.array_equal(za[k], zb[k]):
                    return f"model/{name}: {k} differs"
    return None


def compare_planar(a: Path, b: Path) -> str | None:
    ra, rb = (json.loads(p.read_text())["runs"] for p in (a, b))
    return _first_difference(_strip(ra), _strip(rb), "runs")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    a, b = (Path(p) for p in argv)
    diff = compare_runs(a, b) if a.is_dir() else compare_planar(a, b)
    if diff:
        print(f"different: {diff}")
        return 1
    print("same")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
