"""Files: every write goes through here, to a temporary name beside the target and then
renamed, so that an interrupted write never leaves a half-written file; JSON is strict.

- :func:`atomic_path`: the one temporary-name-then-rename writer (a context manager that
  yields the temporary path; the rename happens when the block ends cleanly, and on any
  error the temporary file goes and the target is untouched);
- :func:`write_text`, :func:`write_json`, :func:`save_npz`, :func:`write_obj`: text,
  strict JSON, ``.npz``, a Wavefront OBJ (a figure's PNG:
  :func:`graspsense.modeling.base.plots.save_png`);
- :func:`append_jsonl`, :func:`read_jsonl`: JSON lines;
- :func:`clean_json`: numbers and arrays as strict JSON (``inf``/``nan`` as ``null``);
- :func:`read_json`: a small user-written JSON file, with one-line errors naming the
  file (polygon vertices, tasks, camera poses, grasps); each caller checks its own
  structure after it;
- :func:`read_mesh`: a mesh file's triangles, checked before a simulator sees them;
- :func:`source_fingerprint`: a hash of the package's own source, so that results kept
  for reuse (a sweep's finished runs) are reused only by the code that made them.
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "read_json", "read_mesh", "write_text", "write_json", "save_npz",
           "write_obj", "append_jsonl", "read_jsonl", "clean_json", "source_fingerprint"]

#: The package's top-level folders (``graspsense.*``) whose source the fingerprint covers.
PACKAGE_PARTS = ("modeling", "perception", "planning", "sim")


@contextmanager
def atomic_path(path, suffix: str = ""):
    """A temporary path beside ``path`` (parents created) that becomes ``path`` when the
    block ends cleanly.

    Parameters
    ----------
    path : str or Path
        The target.
    suffix : str
        Ending the temporary name needs (``".npz"``: numpy adds it otherwise).

    Yields
    ------
    Path
        ``.NAME.tmp-PID`` (plus ``suffix``) in the target's folder.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stem = path.stem if suffix else path.name
    tmp = path.with_name(f".{stem}.tmp-{os.getpid()}{suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (parents created); returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def clean_json(v):
    """``v`` with numpy scalars and arrays as Python numbers and lists, and non-finite
    floats as ``None``: what strict JSON can hold."""
    import numpy as np

    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, float | np.floating):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, list | tuple | np.ndarray):
        return [clean_json(x) for x in v]
    if isinstance(v, dict):
        return {k: clean_json(x) for k, x in v.items()}
    return v


def write_json(path, data, indent: int | None = None) -> Path:
    """Write ``data`` as strict JSON (:func:`clean_json`) plus a newline, atomically."""
    return write_text(path, json.dumps(clean_json(data), indent=indent,
                                       allow_nan=False) + "\n")


def append_jsonl(path, entry) -> None:
    """Append one strict JSON line to ``path`` (parents created). A log grows a line at a
    time; the file it belongs to is itself built under a temporary name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fh.write(json.dumps(clean_json(entry), allow_nan=False) + "\n")


def read_jsonl(path) -> list:
    """The JSON values of a JSON-lines file (blank lines skipped); ``[]`` when the file
    does not exist. The file's size and each line's nesting are bounded
    (:mod:`graspsense.modeling.base.limits`).

    Raises
    ------
    ValueError
        ``{path}:{line}: not valid JSON (...)``, ``{path} is N bytes, over the limit``.
    """
    from graspsense.modeling.base.checks import check_size, parse_json
    from graspsense.modeling.base.limits import JSONL_BYTES

    path = Path(path)
    if not path.is_file():
        return []
    check_size(path, JSONL_BYTES, str(path))
    out = []
    for k, line in enumerate(path.read_bytes().splitlines(), 1):
        if line.strip():
            out.append(parse_json(line, f"{path}:{k}"))
    return out


def save_npz(path, **arrays) -> Path:
    """``numpy.savez`` to ``path`` atomically (parents created); returns the path."""
    import numpy as np

    with atomic_path(path, ".npz") as tmp:
        np.savez(tmp, **arrays)
    return Path(path)


def write_obj(path, tris, merge: bool = False, header: str | None = None) -> Path:
    """Write triangles (n, 3, 3) as a Wavefront OBJ, atomically.

    Parameters
    ----------
    merge : bool
        Merge corners equal to 1e-9 m into shared vertices (otherwise each triangle has
        its own three).
    header : str, optional
        A comment line at the top.
    """
    import numpy as np

    tris = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    if merge:
        v, idx = np.unique(np.round(tris.reshape(-1, 3), 9), axis=0, return_inverse=True)
        idx = idx.reshape(-1, 3) + 1
    else:
        v, idx = tris.reshape(-1, 3), np.arange(1, 3 * len(tris) + 1).reshape(-1, 3)
    lines = [f"# {header}"] if header else []
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in v]
    lines += [f"f {a} {b} {c}" for a, b, c in idx]
    return write_text(path, "\n".join(lines) + "\n")


def read_json(path, what: str):
    """Parse the JSON file ``path``, of bounded size and nesting
    (:func:`graspsense.modeling.base.checks.load_json`, limits in
    :mod:`graspsense.modeling.base.limits`).

    Parameters
    ----------
    what : str
        What the file is, for messages (``"task"`` gives "cannot read task file ...").

    Raises
    ------
    ValueError
        ``cannot read {what} file {path}: {reason}``, ``{what} file {path}: not valid
        JSON: {reason}``, or its size or nesting over the limit.
    """
    from graspsense.modeling.base.checks import load_json

    return load_json(path, what)


def read_mesh(path, metres: bool = True, allow_shell: bool = False):
    """The triangles (n, 3, 3) float64 of a mesh file (OBJ, STL, PLY, ...: what trimesh
    reads), as in the file's frame and units, checked by
    :func:`graspsense.modeling.base.checks.check_mesh` (size of the file before it is
    read; finite, a bounded count, a solid, in metres unless ``metres`` is False).

    Raises
    ------
    ValueError
        ``mesh file {path} does not exist`` / ``... is N bytes, over the limit`` /
        ``cannot read mesh file {path}: not a mesh file trimesh can read (KindOfError)``
        / what ``check_mesh`` raises.
    """
    import numpy as np

    from graspsense.modeling.base.checks import check_mesh, check_size
    from graspsense.modeling.base.limits import MESH_BYTES

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mesh file {path} does not exist")
    check_size(path, MESH_BYTES, f"mesh file {path}")
    import trimesh

    try:
        m = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on a broken file
        # its message may quote the file; say only what kind of failure it was
        raise ValueError(f"cannot read mesh file {path}: not a mesh file trimesh can read "
                         f"({type(exc).__name__})") from exc
    if not hasattr(m, "faces") or len(m.faces) < 4:
        raise ValueError(f"mesh file {path} has no usable triangles")
    return check_mesh(np.asarray(m.vertices)[np.asarray(m.faces)], f"mesh file {path}",
                      allow_shell=allow_shell, metres=metres)


def source_fingerprint(root=None) -> str:
    """Twelve hex digits of a SHA-256 over the package's Python source: every ``.py``
    file under ``root``'s :data:`PACKAGE_PARTS`, by relative path and bytes, in sorted
    order. ``root`` defaults to the installed package's folder. Any edit to the code
    changes it; nothing else (data, caches, docs) does.

    Raises
    ------
    ValueError
        ``root`` holds none of the package's folders.
    """
    import hashlib

    root = Path(__file__).resolve().parents[2] if root is None else Path(root)
    files = sorted(f for part in PACKAGE_PARTS if (root / part).is_dir()
                   for f in (root / part).rglob("*.py"))
    if not files:
        raise ValueError(f"{root}: none of the package's folders "
                         f"({', '.join(PACKAGE_PARTS)}) with Python source in it")
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()[:12]
