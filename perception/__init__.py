"""Perception: sensor-stream types and their on-disk format, line extraction, epipolar
matching, 3-D lines, contour reconstruction (Giblin-Weiss) and triangle-patch building.

Nothing lives here yet; the workcell and perception issues fill it. perception never
imports sim (DESIGN.md section 2).
"""
