"""docs/examples/: every example script runs as a user would run it (a fresh process,
the installed package), and says what it promises."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def _run(script, *args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=600,
                       env={**env, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_every_example_is_tested_here():
    names = {p.name for p in EXAMPLES.glob("*.py")}
    assert names == {"explore_and_look.py", "plan_a_grasp.py"}


def test_plan_a_grasp(tmp_path):
    out = _run("plan_a_grasp.py", "cube", cwd=tmp_path)
    assert out.startswith("cube: covered True, sufficient True, epsilon ")
    assert out.count("  contact ") == 3


def test_explore_and_look(tmp_path):
    run = tmp_path / "run"
    out = _run("explore_and_look.py", run, cwd=tmp_path)
    assert out.startswith("graspsense looked at cube from 8 camera views")
    assert "why touching stopped: " in out and "ViewScene(cube seed 0, step " in out
    for f in ("report.html", "view.html", "model/patches_final.obj"):
        assert (run / f).is_file(), f
