"""Limits: every bound on what graspsense reads or is asked to do, in one place.

A count or size past its bound is refused up front, naming the limit and where it is set
(this module), instead of running out of memory or time. The bounds are generous for the
work the project does (objects of 2-30 cm, a few dozen views, hundreds of touches) and
keep any one command within about 2 GB.

Files (checked before they are parsed or decompressed):

- :data:`JSON_BYTES`, :data:`JSON_DEPTH`: a JSON file's size and nesting;
- :data:`JSONL_BYTES`: a JSON-lines log (touches, steps, plans);
- :data:`NPZ_BYTES`: an ``.npz`` member's declared size, uncompressed;
- :data:`MESH_BYTES`, :data:`MESH_FACES`, :data:`MESH_EXTENT_M`: a mesh file's size, its
  triangle count and its largest extent;
- :data:`POLYGON_VERTICES`, :data:`TASK_DIRECTIONS`, :data:`FRAMES`: a polygon's
  vertices, a task's rows, a run's frames.

Options (:data:`OPTIONS` for counts and sizes, :data:`REALS` for real-valued options: the
``(low, high)`` range of each option of the command line, both ends allowed; each
command's ``--help`` shows them).
"""

from __future__ import annotations

__all__ = ["JSON_BYTES", "JSON_DEPTH", "JSONL_BYTES", "NPZ_BYTES", "MESH_BYTES",
           "MESH_FACES", "MESH_EXTENT_M", "POLYGON_VERTICES", "FRAMES", "TASK_DIRECTIONS",
           "IMAGE_PIXELS", "OPTIONS", "REALS", "option_range"]

JSON_BYTES = 64 << 20
JSON_DEPTH = 32
JSONL_BYTES = 256 << 20
NPZ_BYTES = 512 << 20
MESH_BYTES = 256 << 20
MESH_FACES = 200_000
#: a mesh's largest extent, m: from a 5 mm bead to a 1 m crate
MESH_EXTENT_M = (0.005, 1.0)
POLYGON_VERTICES = 5_000
#: frames of a run or a NeRF dataset (several orbits of the 360 views an orbit may have)
FRAMES = 2_000
TASK_DIRECTIONS = 4_096
#: one rendered image's pixels (4096 x 4096)
IMAGE_PIXELS = 4096 * 4096

#: (low, high) of each count option; ``graspsense --help`` of each command shows them
OPTIONS = {
    "views": (1, 360),
    "orbit_views": (3, 360),
    "touches": (0, 1_000),
    "view_step": (0, 100_000),
    "fixture_touches": (0, 100_000),
    "samples": (3, 100_000),
    "points": (2, 1_000_000),
    "harmonics": (0, 64),
    "grid": (2, 512),
    "edges": (3, 64),
    "fingers": (2, 5),
    "contacts": (1, 12),
    "seeds": (1, 10_000),
    "seed": (0, 2**32 - 1),
    "bins": (4, 4096),
    "trials": (1, 20),
    "workers": (1, 64),
    "repeats": (1, 100),
    "neighbours": (1, 16),
    "width": (8, 4096),
    "height": (8, 4096),
    "ngon": (3, 1_000),
    "count": (1, 900),
    "nbv": (1, 23),
    "polygons": (0, 1_000),
    "first-polygon": (0, 1_000_000),
}


#: (low, high) of each real-valued option, in the option's own unit
REALS = {
    "mu": (0.0, 10.0),
    "gamma": (1e-6, 10.0),
    "time-limit": (1e-3, 86_400.0),
    "trust-mm": (1e-3, 1_000.0),
    "known-surface-mm": (0.0, 1_000.0),
    "touch-floor-mm": (0.0, 1_000.0),
    "perturb": (0.0, 100.0),
    "fixed": (-1e6, 1e6),
    "radius": (0.02, 10.0),
    "fov": (1.0, 170.0),
    "elevation": (-89.0, 89.0),
    "reach": (1e-3, 10.0),
    "force": (0.0, 1_000.0),
    "sigma-p": (0.0, 0.1),
    "sigma-n-deg": (0.0, 90.0),
    "sigma-f": (0.0, 1.0),
}


def option_range(name: str) -> tuple[int, int]:
    """The ``(low, high)`` range of the option ``name`` (:data:`OPTIONS`)."""
    return OPTIONS[name]
