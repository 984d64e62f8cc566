"""Reading small JSON input files with one-line errors that name the file.

Shared by every reader of a user-written JSON file (polygon vertices, tasks, camera
poses, grasps); each caller checks its own structure after :func:`read_json`.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["read_json"]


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
