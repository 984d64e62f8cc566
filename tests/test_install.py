"""The package installs beside others: in a fresh virtual environment that already has the
package index's ``perception`` project (a perceptual-hashing library), ``pip install .``
and then ``graspsense explore`` work, and ``import perception`` is still that project.

graspsense installs its four packages under one namespace (``graspsense.perception`` and
so on), so nothing of it lands on the top-level name ``perception``. This test builds
the environment for real (pip reuses the wheels the suite's own set-up downloaded).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]


def _run(args, cwd, timeout=600):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    r = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                       timeout=timeout, env={**env, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, f"{args[:3]} failed:\n{r.stderr[-2000:]}"
    return r.stdout


def test_installs_beside_the_index_perception_project(tmp_path):
    base = getattr(sys, "_base_executable", sys.executable)
    venv = tmp_path / "venv"
    _run([base, "-m", "venv", venv], tmp_path)
    py, pip = venv / "bin" / "python", [venv / "bin" / "python", "-m", "pip"]
    _run([*pip, "install", "-q", "perception"], tmp_path)
    # from a copy of the sources: pip builds in the source tree, and the clone stays clean
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", ".venv", "runs", "build", "*.egg-info", "__pycache__", ".*_cache",
        ".hypothesis"))
    _run([*pip, "install", "-q", src], tmp_path)
    out = json.loads(_run([venv / "bin" / "graspsense", "explore", "--object", "cube",
                           "--views", "4", "--size", "160x120", "--touches", "1",
                           "--out", tmp_path / "run", "--json"], tmp_path))
    assert out["out"] == str(tmp_path / "run")
    assert (tmp_path / "run" / "run.json").exists() and out["held"] in (True, False)
    # the other project keeps its name: its own submodule imports, ours is namespaced
    where = _run([py, "-c", "import perception, perception.hashers, graspsense.perception "
                  "as g; print(perception.__file__); print(g.__file__)"], tmp_path)
    theirs, ours = where.split()
    assert "site-packages/perception/" in theirs
    assert "site-packages/graspsense/perception/" in ours
