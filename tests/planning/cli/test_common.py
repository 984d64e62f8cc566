"""planning.cli.common: one-line usage errors with exit code 2, and the console script."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from graspsense.planning.cli import main


@pytest.mark.parametrize(
    "argv, match",
    [
        (["plan", "--shape", "blob", "--contacts", "3", "--task", "hypercube"], "unknown shape"),
        (["policy", "--shape", "square", "--fixed", "abc"], "--fixed: expected a number from"),
        (["plan", "--shape", "polygon", "--vertices", "/nonexistent.json", "--contacts", "3",
          "--task", "hypercube"], "cannot read vertices file"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "+qq"], "unknown task axis"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube", "--init",
          "1,2"], "--init gives 2 contacts"),
        (["plan", "--shape", "square", "--contacts", "3", "--task", "hypercube", "--init",
          "1,x,2"], "comma list of numbers"),
        (["plan", "--shape", "square", "--contacts", "0", "--task", "hypercube"],
         "--contacts: expected a whole number from 1 to 12, got '0'"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--inaccessible", "1-2"], "must be written A:B"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--ranges", "0:1"], "one LO:HI per contact"),
        (["plan", "--shape", "square", "--contacts", "2", "--task", "hypercube",
          "--harmonics", "many"], "--harmonics must be"),
        (["force-model", "--shape", "square", "--samples", "8", "--harmonics", "6"],
         "need at least 13 samples"),
        (["force-model", "--shape", "square", "--plot", "out.jpg"], "must name a .png"),
        (["force-model", "--shape", "square", "--vertices", "x.json"], "goes with --shape polygon"),
        (["bench", "nothing"], "unknown benchmark"),
        (["regrasp", "--shape", "square", "--tasks", ";"], "at least one task"),
    ],
)
def test_usage_errors_are_one_line_with_exit_code_2(capsys, argv, match):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors leave through SystemExit
        code = exc.code
    _, err = capsys.readouterr()
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("graspsense: error:") and match in lines[0]


def test_console_script_exit_code(tmp_path):
    exe = Path(sys.executable).with_name("graspsense")
    if not exe.exists():
        pytest.skip("console script not installed in this environment")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    ok = subprocess.run([str(exe), "force-model", "--shape", "triangle", "--json"],
                        capture_output=True, text=True, env=env, cwd=tmp_path)
    assert ok.returncode == 0 and json.loads(ok.stdout)["shape"] == "triangle"
    bad = subprocess.run([str(exe), "force-model", "--shape", "blob"], capture_output=True,
                         text=True, env=env, cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_an_out_not_given_defaults_under_runs():
    from argparse import Namespace

    from graspsense.planning.cli.common import default_out

    a = Namespace(out=None)
    assert default_out(a, "grasp-box:0.1,0.06,0.04-3") == "runs/grasp-box-0.1-0.06-0.04-3"
    assert a.out == "runs/grasp-box-0.1-0.06-0.04-3"  # set on the arguments too
    assert default_out(Namespace(out="mine"), "grasp-cube-0") == "mine"  # given: kept


def test_commands_that_write_a_folder_default_it(capsys, tmp_path, monkeypatch):
    from support import run

    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "fixture", "--touches", "3", "--json")
    assert code == 0 and (tmp_path / "runs" / "fixture-lshape-0" / "patches.npz").is_file()
    code, _, err = run(capsys, "model", "--patches", "runs/fixture-lshape-0/patches.npz",
                       "--touches", "runs/fixture-lshape-0/touches.jsonl", "--json")
    assert code == 0, err
    assert (tmp_path / "runs" / "model-fixture-lshape-0" / "model.json").is_file()
