"""Sensor-stream records: touches, and their ``touches.jsonl`` file (docs/design.md section 10).

Perception owns what a sensor stream is. This module holds the touch record that the
tactile probe writes and every later stage reads; the camera frames and the run
directory join it with the workcell issue.

One JSON object per line of ``touches.jsonl``::

    {"t": 0.0, "origin": [x, y, z], "direction": [dx, dy, dz], "hit": true,
     "point": [x, y, z], "normal": [nx, ny, nz], "force": 1.2, "reason": "task"}

``point`` (m) and ``normal`` (outward unit normal) are in the object frame; ``origin`` and
``direction`` describe the approach ray; a miss has ``"hit": false``, no point, and
``travel``: the free distance (m) the probe went along the ray.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Touch", "read_touches", "write_touches"]


@dataclass(frozen=True)
class Touch:
    """One probe or grasp contact.

    Attributes
    ----------
    t : float
        Time (s).
    origin, direction : ndarray, shape (3,)
        Approach ray (m; direction unit).
    hit : bool
    point : ndarray, shape (3,) or None
        Contact point (m).
    normal : ndarray, shape (3,) or None
        Outward unit surface normal.
    force : float
        Normal force (N).
    reason : str
        Why it was asked for (``task``, ``uncertainty``, ``random``, ``even``,
        ``opportunistic``, ...).
    travel : float or None
        For a miss: how far (m) along the ray the probe went through free space before it
        stopped (its whole reach, or where something other than the object stopped it;
        0 when it is not known). None for a hit.
    """

    t: float
    origin: np.ndarray
    direction: np.ndarray
    hit: bool
    point: np.ndarray | None
    normal: np.ndarray | None
    force: float = 0.0
    reason: str = ""
    travel: float | None = None

    def to_json(self) -> dict:
        d = {"t": float(self.t), "origin": self.origin.tolist(),
             "direction": self.direction.tolist(), "hit": bool(self.hit),
             "force": float(self.force), "reason": self.reason}
        if self.hit:
            d["point"] = self.point.tolist()
            d["normal"] = self.normal.tolist()
        elif self.travel is not None:
            d["travel"] = float(self.travel)
        return d


def _vec(d: dict, key: str, where: str, unit: bool = False) -> np.ndarray:
    if key not in d:
        raise ValueError(f"{where}: missing field '{key}'")
    from graspsense.modeling.base.checks import check_array

    v = check_array(d[key], f"{where}: field '{key}' (3 finite numbers)", (3,))
    if unit:
        n = np.linalg.norm(v)
        if abs(n - 1.0) > 1e-3:
            raise ValueError(f"{where}: field '{key}' must be a unit vector (norm {n:.4g})")
        v = v / n
    return v


def read_touches(path) -> list[Touch]:
    """Read ``touches.jsonl``; errors name the file, the line and the field.

    Blank lines are skipped.
    """
    from graspsense.modeling.base.checks import (
        check_bool,
        check_number,
        check_size,
        check_str,
        parse_json,
    )
    from graspsense.modeling.base.limits import JSONL_BYTES

    path = Path(path)
    try:
        if path.is_file():
            check_size(path, JSONL_BYTES, f"touches file {path}")
        lines = path.read_bytes().splitlines()
    except OSError as exc:
        raise ValueError(f"cannot read touches file {path}: {exc.strerror}") from exc
    out = []
    for k, line in enumerate(lines, 1):
        if not line.strip():
            continue
        where = f"{path}:{k}"
        d = parse_json(line, where)
        if not isinstance(d, dict):
            raise ValueError(f"{where}: each line must be a JSON object")
        hit = check_bool(d.get("hit", True), f"{where}: field 'hit'")
        origin = _vec(d, "origin", where) if "origin" in d else np.zeros(3)
        direction = _vec(d, "direction", where, unit=True) if "direction" in d else np.zeros(3)
        point = _vec(d, "point", where) if hit else None
        normal = _vec(d, "normal", where, unit=True) if hit else None
        t = check_number(d.get("t", 0.0), f"{where}: field 't'", -1e9, 1e9)
        force = check_number(d.get("force", 0.0), f"{where}: field 'force' (N)", 0.0, 1e4)
        travel = None
        if not hit and d.get("travel") is not None:
            travel = check_number(d["travel"], f"{where}: field 'travel'", 0.0, 100.0)
        reason = check_str(d.get("reason", ""), f"{where}: field 'reason'", 200)
        out.append(Touch(t, origin, direction, hit, point, normal, force, reason, travel))
    return out


def write_touches(path, touches) -> Path:
    """Write touches as JSON lines, atomically (temporary name, then rename)."""
    from graspsense.modeling.base.files import write_text

    return write_text(path, "".join(json.dumps(t.to_json()) + "\n" for t in touches))
