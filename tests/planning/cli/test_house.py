"""graspsense clean, and what a killed run leaves: SIGTERM leaves nothing, SIGKILL leaves
a partial folder that the next run beside it, or graspsense clean, removes."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import run

from graspsense.modeling.base.outdirs import PARTIAL_MARKER


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_clean_lists_then_removes_only_stale_leftovers(capsys, tmp_path):
    dead = _dead_pid()
    part = tmp_path / "runs" / f".cube-0.partial-{dead}"
    (part / "frames").mkdir(parents=True)
    (part / PARTIAL_MARKER).write_text(json.dumps({"pid": dead}))
    (part / "frames" / "0000.png").write_bytes(b"x" * 2_000_000)
    live = tmp_path / "runs" / f".cube-1.partial-{os.getpid()}"
    live.mkdir()
    (tmp_path / "runs" / "mine.txt").write_text("keep")
    code, out, _ = run(capsys, "clean", str(tmp_path / "runs"), "--dry-run")
    assert code == 0 and "would remove 1 leftover(s), 2.0 MB" in out and part.exists()
    code, out, _ = run(capsys, "clean", str(tmp_path / "runs"), "--json")
    assert code == 0 and json.loads(out)["removed"] == [str(part)]
    assert sorted(os.listdir(tmp_path / "runs")) == [live.name, "mine.txt"]
    code, _, err = run(capsys, "clean", str(tmp_path / "nothing"))
    assert code == 2 and "is not a folder" in err


def _start(out: Path):
    exe = Path(sys.executable).with_name("graspsense")
    return subprocess.Popen([str(exe), "explore", "--out", str(out), "--views", "6",
                             "--size", "320x240", "--touches", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
@pytest.mark.parametrize("delay", [2, 4, 6])
def test_sigterm_leaves_nothing_behind(tmp_path, delay):
    runs = tmp_path / "runs"
    proc = _start(runs / "cube-0")
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode in (0, -signal.SIGTERM):
        # it finished first: a whole run, nothing else (-15: the signal came after the
        # command had returned, in the interpreter's teardown, with the default handler
        # back; seen once in the suite)
        assert os.listdir(runs) == ["cube-0"] and (runs / "cube-0" / "run.json").exists()
        return
    assert proc.returncode == 143 and "terminated" in err, err
    assert not runs.exists() or os.listdir(runs) == []


@pytest.mark.slow
def test_sigkill_leftovers_go_with_the_next_run_or_clean(capsys, tmp_path):
    runs = tmp_path / "runs"
    for delay in (2, 4, 6):
        proc = _start(runs / f"cube-{delay}")
        time.sleep(delay)
        proc.kill()
        proc.wait(timeout=30)
    left = sorted(p.name for p in runs.iterdir()) if runs.exists() else []
    assert all(n.startswith(".cube-") and ".partial-" in n or n.startswith("cube-")
               for n in left), left
    code, out, _ = run(capsys, "clean", str(runs))
    assert code == 0
    assert [n for n in os.listdir(runs) if n.startswith(".")] == []
    # and the next run beside a leftover removes it itself
    dead = _dead_pid()
    (runs / f".cube-9.partial-{dead}").mkdir()
    (runs / f".cube-9.partial-{dead}" / PARTIAL_MARKER).write_text(json.dumps({"pid": dead}))
    code, _, err = run(capsys, "sim", "render", "--object", "cube", "--views", "1", "--size",
                       "64x48", "--out", str(runs / "r"))
    assert code == 0 and f".cube-9.partial-{dead}" in err and "left by a graspsense" in err
    assert [n for n in os.listdir(runs) if n.startswith(".")] == []
