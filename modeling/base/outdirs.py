"""Output directories: built under a temporary name, committed by one rename, and never
at the cost of anything the user had.

Every command that writes a folder (a run, a replay, a model, a grasp, a sweep) goes
through :func:`build_dir`:

- :func:`check_out` refuses, before any work, an ``--out`` that is an existing file, an
  existing non-empty folder that is not a graspsense output of the same kind, an earlier
  output of the same kind without ``force``, or a folder equal to, inside, or holding one
  of the command's inputs;
- the folder is built as ``.NAME.partial-PID`` beside the target, with a marker
  (:data:`PARTIAL_MARKER`) naming the process and its start time, so that a later run
  (or ``graspsense clean``, :func:`clean`) can tell a partial folder whose process is
  gone from one still being written;
- on a clean end it is renamed to ``NAME`` with an output marker (:data:`OUTPUT_MARKER`,
  ``{"format": "graspsense.output/1", "kind": ...}``); a replaced earlier output is kept
  as ``NAME.prev`` (or ``NAME.prev2``, ... when that is taken), never deleted; on any
  exception, Ctrl-C and SIGTERM included, the partial folder goes and the target is as it
  was.

A process killed outright (SIGKILL) leaves its partial folder; the next build beside it,
or :func:`clean`, removes it once its process is gone.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Terminated", "OUTPUT_MARKER", "PARTIAL_MARKER", "OUTPUT_FORMAT", "output_kind",
           "check_out", "build_dir", "BuiltDir", "stale_leftovers", "clean", "safe_name",
           "run_name", "signals_held"]

OUTPUT_FORMAT = "graspsense.output/1"
OUTPUT_MARKER = ".graspsense-output.json"
PARTIAL_MARKER = ".graspsense-partial.json"


def safe_name(text: str) -> str:
    """``text`` as a folder name: anything but letters, digits, ``.`` and ``_`` turned
    into ``-``, none at either end."""
    return re.sub(r"[^A-Za-z0-9._]+", "-", str(text)).strip("-")


def run_name(obj: str, seed: int) -> str:
    """``<object>-<seed>`` as a folder name (:func:`safe_name`), a mesh file by its stem
    (``box:0.1,0.06,0.04`` -> ``box-0.1-0.06-0.04-0``, ``/data/part.obj`` -> ``part-1``)."""
    stem = Path(obj).stem if obj.lower().endswith((".obj", ".stl")) else obj
    return f"{safe_name(stem)}-{int(seed)}"

#: names only graspsense's writers give: ``.NAME.partial-PID`` (a folder being built) and
#: ``.NAME.tmp-PID[.ext]`` (a file or run being written,
#: :func:`graspsense.modeling.base.files.atomic_path`). An older release's
#: ``.NAME.old-PID`` is a replaced output the user may want back, and is left alone.
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<what>partial|tmp)-(?P<pid>\d+)(?:\..*)?$")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is (as Ctrl-C raises KeyboardInterrupt) so that
    it unwinds the same way: the folder being built is removed on the way out."""


@contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM back while the block runs (on the main thread, where Python
    takes them); one that arrives meanwhile is raised again when the block ends, to the
    handler that was there. For clean-up that a second signal must not cut short: a
    sweep's run gets the group's Ctrl-C and then its parent's SIGTERM, and the second
    used to land inside the removal of the first's partial folder and leave half of it.
    (The handlers are swapped, not the signal mask: a process with native threads, as
    numpy's BLAS starts, has the kernel hand a blocked signal to one of those.)"""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not None:  # None: a handler Python did not install
            old[sig] = signal.signal(sig, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(got):
            signal.raise_signal(sig)


def _start_time(pid: int) -> str | None:
    """The kernel's start time of process ``pid`` (Linux ``/proc``), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[-1].split()[19]


def _alive(pid: int, start: str | None = None) -> bool:
    """Whether process ``pid`` runs (and, when ``start`` is given, is the same process
    that started then, not a later one given the same number)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return start is None or _start_time(pid) in (None, start)


def output_kind(path) -> str | None:
    """The kind of graspsense output at ``path`` (``"explore"``, ``"render"``,
    ``"model"``, ...), or None when it is not one.

    Read from its :data:`OUTPUT_MARKER`, or for runs written before the marker, from
    ``run.json``'s ``format`` and ``kind`` (``"render"`` when a run has no kind).
    """
    path = Path(path)
    for name, key in ((OUTPUT_MARKER, "kind"), ("run.json", "kind")):
        f = path / name
        if not f.is_file() or f.stat().st_size > 1 << 20:
            continue
        try:
            data = json.loads(f.read_text())
        except (OSError, ValueError, RecursionError):
            continue
        if isinstance(data, dict) and str(data.get("format", "")).startswith("graspsense"):
            kind = data.get(key, "render")
            return kind if isinstance(kind, str) else None
    return None


def _within(a: Path, b: Path) -> bool:
    """Whether ``a`` is ``b`` or lies inside it (both resolved)."""
    return a == b or b in a.parents


def check_out(final, kind: str, force: bool = False, inputs=(), what: str = "--out") -> Path:
    """Refuse an output folder that would cost the user something (module doc).

    Parameters
    ----------
    final : str or Path
        The output folder asked for.
    kind : str
        What the command writes (``"explore"``, ``"replay"``, ...).
    force : bool
        Replace an earlier output of the same kind (it is kept as ``NAME.prev``).
    inputs : iterable of str or Path
        Folders or files the command reads; the output may be none of them, lie in none
        of them, and hold none of them.
    what : str
        The option's name, for messages.

    Returns
    -------
    Path
        ``final``.

    Raises
    ------
    ValueError
        Naming the folder and why it was refused.
    """
    final = Path(final)
    if final.name in ("", ".", ".."):
        raise ValueError(f"{what} {final} must name a folder of its own, not "
                         f"'{final.name or final}'")
    where = final.resolve()
    for src in inputs:
        s = Path(src).resolve()
        if _within(where, s):
            how = "the input" if where == s else "inside the input"
            raise ValueError(f"{what} {final} is {how} {src}; give a folder outside it")
        if _within(s, where):
            raise ValueError(f"{what} {final} holds the input {src}; give a folder that "
                             "does not contain it")
    if final.is_symlink() or (final.exists() and not final.is_dir()):
        raise ValueError(f"{what} {final} exists and is not a folder; give a new folder")
    if final.is_dir() and any(final.iterdir()):
        have = output_kind(final)
        if have is None:
            raise ValueError(f"{what} {final} is a folder with other files in it (not a "
                             f"graspsense {kind} output); give a new or empty folder")
        if have != kind:
            raise ValueError(f"{what} {final} holds a graspsense {have} output, not a "
                             f"{kind} one; give another folder")
        if not force:
            raise ValueError(f"{what} {final} holds an earlier {kind} output; give --force "
                             f"to replace it (it is kept as {_prev_name(final).name})")
    return final


def _prev_name(final: Path) -> Path:
    """The first free ``NAME.prev``, ``NAME.prev2``, ... beside ``final``."""
    k = 1
    while True:
        p = final.with_name(f"{final.name}.prev{'' if k == 1 else k}")
        if not os.path.lexists(p):
            return p
        k += 1


def _write_marker(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data) + "\n")


@dataclass
class BuiltDir:
    """A folder being built: write into ``path``; after the ``with`` block the output is
    at ``final``, and ``previous`` names where an earlier output there was moved (None
    when there was none)."""

    path: Path
    final: Path
    kind: str
    previous: Path | None = None
    removed: list = field(default_factory=list)


@contextmanager
def build_dir(final, kind: str, force: bool = False, inputs=(), what: str = "--out"):
    """Build the output folder ``final`` atomically (module doc).

    Yields
    ------
    BuiltDir
        Its ``path`` is the partial folder (created, holding only the partial marker).

    Raises
    ------
    ValueError
        From :func:`check_out`, before anything is written.
    """
    final = check_out(final, kind, force, inputs, what)
    final.parent.mkdir(parents=True, exist_ok=True)
    built = BuiltDir(final.with_name(f".{final.name}.partial-{os.getpid()}"), final, kind)
    built.removed = clean(final.parent, depth=0)
    built.path.mkdir()
    _write_marker(built.path / PARTIAL_MARKER, {"format": OUTPUT_FORMAT, "kind": kind,
                                               "pid": os.getpid(),
                                               "start": _start_time(os.getpid())})
    try:
        yield built
        (built.path / PARTIAL_MARKER).unlink()
        _write_marker(built.path / OUTPUT_MARKER, {"format": OUTPUT_FORMAT, "kind": kind})
        if final.is_dir():
            if any(final.iterdir()):
                check_out(final, kind, force, (), what)  # still ours to replace
                built.previous = _prev_name(final)
                os.replace(final, built.previous)
            else:
                final.rmdir()
        os.replace(built.path, final)
    finally:
        if built.path.exists():
            with signals_held():
                shutil.rmtree(built.path, ignore_errors=True)


#: what an unmarked partial folder of an older release holds (it is a run being built)
_RUN_LIKE = ("frames", "frames.json", "run.json", "model", "steps.jsonl")


def _ours(e: Path, inside_output: bool) -> bool:
    """Whether the leftover-named entry ``e`` is graspsense's to remove: a folder with
    the partial marker, an unmarked folder holding a run being built (older releases),
    or a temporary file inside a graspsense output. Anything else of that name might be
    another program's, and stays."""
    if e.is_dir():
        return (e / PARTIAL_MARKER).is_file() or any((e / n).exists() for n in _RUN_LIKE)
    return inside_output


def stale_leftovers(folder, depth: int = 2) -> list:
    """The leftovers of graspsense processes that are gone, in ``folder`` and its
    sub-folders down to ``depth`` levels: partial folders ``.NAME.partial-PID`` (and an
    older release's ``.NAME.tmp-PID`` run folders), and temporary files
    ``.NAME.tmp-PID`` inside graspsense outputs, whose process no longer runs (for a
    folder with its marker: is not the process that started it).

    Returns
    -------
    list of Path
    """
    folder = Path(folder)
    out: list = []
    try:
        entries = sorted(folder.iterdir())
    except OSError:
        return out
    inside_output = output_kind(folder) is not None
    for e in entries:
        m = _LEFTOVER.match(e.name)
        if m is not None and not e.is_symlink():
            if not _ours(e, inside_output):
                continue
            start = None
            marker = e / PARTIAL_MARKER
            if marker.is_file():
                try:
                    start = json.loads(marker.read_text()).get("start")
                except (OSError, ValueError, AttributeError):
                    start = None
            if not _alive(int(m["pid"]), start):
                out.append(e)
            continue
        if depth > 0 and e.is_dir() and not e.is_symlink():
            out += stale_leftovers(e, depth - 1)
    return out


def clean(folder, depth: int = 2) -> list:
    """Remove :func:`stale_leftovers` under ``folder``; returns what was removed."""
    gone = []
    for p in stale_leftovers(folder, depth):
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        if not os.path.lexists(p):
            gone.append(p)
    return gone
