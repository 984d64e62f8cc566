"""Output folders: refused when they would cost the user something, built atomically,
and leftovers of dead processes found and removed."""

import json
import os
import subprocess
import sys

import pytest

from graspsense.modeling.base.outdirs import (
    OUTPUT_MARKER,
    PARTIAL_MARKER,
    build_dir,
    check_out,
    clean,
    output_kind,
    signals_held,
    stale_leftovers,
)


def _dead_pid() -> int:
    """The number of a process that has exited (and been reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _build(final, kind="explore", force=False, inputs=(), text="new"):
    with build_dir(final, kind, force=force, inputs=inputs) as b:
        (b.path / "result.txt").write_text(text)
    return b


def test_a_new_folder_is_built_with_its_marker_and_nothing_beside_it(tmp_path):
    b = _build(tmp_path / "run")
    assert (tmp_path / "run" / "result.txt").read_text() == "new"
    assert json.loads((tmp_path / "run" / OUTPUT_MARKER).read_text())["kind"] == "explore"
    assert output_kind(tmp_path / "run") == "explore"
    assert b.previous is None and sorted(os.listdir(tmp_path)) == ["run"]


def test_an_empty_existing_folder_is_used(tmp_path):
    (tmp_path / "run").mkdir()
    _build(tmp_path / "run")
    assert sorted(os.listdir(tmp_path)) == ["run"]


def test_user_files_are_never_touched(tmp_path):
    mine = tmp_path / "mine"
    (mine / "sub").mkdir(parents=True)
    (mine / "thesis.txt").write_text("years")
    (mine / "sub" / "data.csv").write_text("1,2")
    with pytest.raises(ValueError, match="folder with other files in it"):
        _build(mine)
    (tmp_path / "file.txt").write_text("keep")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        _build(tmp_path / "file.txt")
    assert (mine / "thesis.txt").read_text() == "years"
    assert (mine / "sub" / "data.csv").read_text() == "1,2"
    assert (tmp_path / "file.txt").read_text() == "keep"
    assert sorted(os.listdir(tmp_path)) == ["file.txt", "mine"]


def test_an_earlier_output_is_replaced_only_with_force_and_kept(tmp_path):
    _build(tmp_path / "run", text="first")
    with pytest.raises(ValueError, match="earlier explore output; give --force .* run.prev"):
        _build(tmp_path / "run", text="second")
    with pytest.raises(ValueError, match="holds a graspsense explore output, not a model"):
        _build(tmp_path / "run", kind="model", force=True)
    b = _build(tmp_path / "run", force=True, text="second")
    assert b.previous == tmp_path / "run.prev"
    assert (tmp_path / "run" / "result.txt").read_text() == "second"
    assert (tmp_path / "run.prev" / "result.txt").read_text() == "first"


def test_a_run_written_before_the_marker_is_known_by_its_manifest(tmp_path):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "run.json").write_text(json.dumps({"format": "graspsense.run/1"}))
    assert output_kind(tmp_path / "old") == "render"
    (tmp_path / "old" / "run.json").write_text(json.dumps(
        {"format": "graspsense.run/2", "kind": "explore"}))
    assert output_kind(tmp_path / "old") == "explore"
    (tmp_path / "old" / "run.json").write_text("[" * 100000)
    assert output_kind(tmp_path / "old") is None


@pytest.mark.parametrize("where", ["input", "inside", "parent"])
def test_the_output_may_not_be_in_or_around_an_input(tmp_path, where):
    run = tmp_path / "parent" / "A"
    run.mkdir(parents=True)
    (run / "frames.json").write_text("{}")
    (tmp_path / "parent" / "sibling.txt").write_text("keep")
    out = {"input": run, "inside": run / "replay", "parent": tmp_path / "parent"}[where]
    match = {"input": "is the input", "inside": "is inside the input",
             "parent": "holds the input"}[where]
    with pytest.raises(ValueError, match=match):
        _build(out, kind="replay", force=True, inputs=[run])
    assert (run / "frames.json").read_text() == "{}"
    assert (tmp_path / "parent" / "sibling.txt").read_text() == "keep"


@pytest.mark.parametrize("name", ["..", ".", "runs/..", ""])
def test_a_folder_without_a_name_of_its_own_is_refused(name):
    """'--out ..' would build '...partial' beside the parent and replace it."""
    with pytest.raises(ValueError, match="must name a folder of its own"):
        check_out(name, "explore")


def test_an_error_or_interrupt_inside_leaves_the_target_as_it_was(tmp_path):
    _build(tmp_path / "run", text="first")
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), build_dir(tmp_path / "run", "explore", force=True) as b:
            (b.path / "result.txt").write_text("half")
            raise exc
    assert (tmp_path / "run" / "result.txt").read_text() == "first"
    assert sorted(os.listdir(tmp_path)) == ["run"]


def test_a_signal_while_held_is_taken_when_the_block_ends():
    import signal

    seen = []
    old = signal.signal(signal.SIGTERM, lambda *_: seen.append("taken"))
    try:
        with signals_held():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # Python would run a pending handler between these
                pass
            seen.append("block ended")
        assert seen == ["block ended", "taken"]
    finally:
        signal.signal(signal.SIGTERM, old)


def test_a_second_signal_during_clean_up_does_not_leave_half_a_partial_folder(tmp_path,
                                                                             monkeypatch):
    """A sweep's run gets the group's Ctrl-C, and while it removes its partial folder its
    parent's SIGTERM: the removal finishes before the second signal is raised. (This
    suite has numpy's native threads, which is why the signal mask would not do.)"""
    import shutil
    import signal

    import graspsense.modeling.base.outdirs as outdirs

    class Second(Exception):
        pass

    def second(*_):
        raise Second

    real = shutil.rmtree

    def rmtree_hit_midway(path, *args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):  # where an unheld handler would raise
            pass
        real(path, *args, **kwargs)

    monkeypatch.setattr(outdirs.shutil, "rmtree", rmtree_hit_midway)
    old = signal.signal(signal.SIGTERM, second)
    try:
        with pytest.raises(Second), build_dir(tmp_path / "run", "explore") as b:
            (b.path / "frames").mkdir()
            raise KeyboardInterrupt
    finally:
        signal.signal(signal.SIGTERM, old)
    assert os.listdir(tmp_path) == []


def test_partials_of_dead_processes_go_and_live_ones_stay(tmp_path):
    dead, live = _dead_pid(), os.getpid()
    _build(tmp_path / "out")
    for pid in (dead, live):
        p = tmp_path / f".run.partial-{pid}"
        p.mkdir()
        (p / PARTIAL_MARKER).write_text(json.dumps({"pid": pid}))
        (p / "frames").mkdir()
    (tmp_path / f".old.partial-{dead}" / "frames").mkdir(parents=True)  # an older release's
    (tmp_path / f".x.json.tmp-{dead}").write_text("another program's, perhaps: it stays")
    (tmp_path / f".stranger.partial-{dead}").mkdir()  # no marker, nothing of a run: stays
    (tmp_path / f".run.old-{dead}").mkdir()  # an older release's replaced run: the user's
    (tmp_path / "out" / f".metrics.json.tmp-{dead}").write_text("{")  # in an output: ours
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / f".deep.partial-{dead}").mkdir()
    (tmp_path / "sub" / f".deep.partial-{dead}" / PARTIAL_MARKER).write_text("{}")
    found = {p.name for p in stale_leftovers(tmp_path)}
    assert found == {f".run.partial-{dead}", f".old.partial-{dead}",
                     f".metrics.json.tmp-{dead}", f".deep.partial-{dead}"}
    b = _build(tmp_path / "other")  # a build clears its own folder's leftovers
    assert {p.name for p in b.removed} == {f".run.partial-{dead}", f".old.partial-{dead}"}
    assert {p.name for p in clean(tmp_path)} == {f".metrics.json.tmp-{dead}",
                                                 f".deep.partial-{dead}"}
    assert sorted(os.listdir(tmp_path)) == sorted(
        [f".run.partial-{live}", f".run.old-{dead}", f".x.json.tmp-{dead}",
         f".stranger.partial-{dead}", "other", "out", "sub"])


def test_a_partial_whose_number_was_given_to_a_later_process_is_stale(tmp_path):
    """The marker's start time tells the process that wrote it from a later one with the
    same number (here: this process, started at another time than the marker says)."""
    p = tmp_path / f".run.partial-{os.getpid()}"
    p.mkdir()
    (p / PARTIAL_MARKER).write_text(json.dumps({"pid": os.getpid(), "start": "1"}))
    assert stale_leftovers(tmp_path) == [p]


def test_folder_names_from_object_specs():
    from graspsense.modeling.base.outdirs import run_name, safe_name

    assert safe_name("box:0.1,0.06,0.04") == "box-0.1-0.06-0.04"
    assert safe_name("  random:150@0.05 ") == "random-150-0.05"
    assert run_name("/data/meshes/part.STL", 2) == "part-2"  # a mesh file by its stem
    assert run_name("toys:duck", 0) == "toys-duck-0"
