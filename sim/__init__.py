"""The simulated workcell (pybullet, DIRECT mode): object catalogue, camera path and
renderer, tactile probe, a multifingered hand generated as URDF with its own kinematics,
grasp execution and the physics trial, recording into run directories, and its benchmark.

sim may import perception (for the stream records it writes) and modeling (for shapes),
never planning.
"""

from .camera import look_at, orbit, poses_from_file, render
from .engine import SETTINGS, Session, import_pybullet
from .hand import HandSpec, fk, ik_finger, jacobian, load_hand, palm_pose_for
from .objects import CATALOGUE, ObjectSpec, catalogue, make_object, spawn
from .probe import ProbeNoise, probe
from .record import render_run
from .trial import TrialConfig, TrialResult, UnreachableGrasp, read_grasp, run_trial

__all__ = ["look_at", "orbit", "poses_from_file", "render", "SETTINGS", "Session",
           "import_pybullet", "CATALOGUE", "ObjectSpec", "catalogue", "make_object", "spawn",
           "ProbeNoise", "probe", "render_run", "HandSpec", "fk", "ik_finger", "jacobian",
           "load_hand", "palm_pose_for", "TrialConfig", "TrialResult", "UnreachableGrasp",
           "read_grasp", "run_trial"]
