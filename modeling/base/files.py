"""Reading small JSON input files with one-line errors that name the file, and writing
files atomically.

:func:`read_json` is shared by every reader of a user-written JSON file (polygon
vertices, tasks, camera poses, grasps); each caller checks its own structure after it.
:func:`write_text` and :func:`save_npz` write to a temporary name beside the target and
rename, so that an interrupted write never leaves a half-written file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["read_json", "write_text", "save_npz"]


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (parents created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def save_npz(path, **arrays) -> Path:
    """``numpy.savez`` to ``path`` atomically (parents created); returns the path."""
    import numpy as np

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)
    return path


def read_json(path, what: str):
    """Parse the JSON file ``path``.

    Parameters
    ----------
    what : str
        What the file is, for messages (``"task"`` gives "cannot read task file ...").

    Raises
    ------
    ValueError
        ``cannot read {what} file {path}: {reason}`` or
        ``{what} file {path} is not valid JSON: {reason}``.
    """
    p = Path(path)
    try:
        return json.loads(p.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read {what} file {p}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise ValueError(f"{what} file {p} is not valid JSON: {exc.msg}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} file {p} is not valid JSON: not UTF-8 text") from exc
