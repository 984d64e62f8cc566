"""Perception: sensor-stream types and their on-disk format, line extraction, epipolar
matching, 3-D lines, contour reconstruction (Giblin-Weiss) and triangle-patch building.

So far it holds the touch record and ``touches.jsonl`` (:mod:`perception.streams`); the
workcell and perception issues add frames, runs and the vision pipeline. perception never
imports sim (DESIGN.md section 2).
"""

from .streams import Touch, read_touches, write_touches

__all__ = ["Touch", "read_touches", "write_touches"]
