"""The simulated workcell (pybullet, DIRECT mode): object catalogue, camera path and
renderer, tactile probe, recording into run directories, and its benchmark.

The multifingered hand, grasp execution and the physics trial are still to come.
sim may import perception (for the stream records it writes) and modeling (for shapes),
never planning.
"""

from .camera import look_at, orbit, poses_from_file, render
from .engine import SETTINGS, Session, import_pybullet
from .objects import CATALOGUE, ObjectSpec, catalogue, make_object, spawn
from .probe import ProbeNoise, probe
from .record import render_run

__all__ = ["look_at", "orbit", "poses_from_file", "render", "SETTINGS", "Session",
           "import_pybullet", "CATALOGUE", "ObjectSpec", "catalogue", "make_object", "spawn",
           "ProbeNoise", "probe", "render_run"]
