"""The simulated workcell (pybullet, DIRECT mode): object catalogue, camera path and
renderer, tactile probe, a multifingered hand generated as URDF with its own kinematics,
grasp execution and the physics trial, recording into run directories, and its benchmark.

sim may import perception (for the stream records it writes) and modeling (for shapes),
never planning.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "look_at": "graspsense.sim.camera",
    "orbit": "graspsense.sim.camera",
    "poses_from_file": "graspsense.sim.camera",
    "render": "graspsense.sim.camera",
    "SETTINGS": "graspsense.sim.engine",
    "Session": "graspsense.sim.engine",
    "import_pybullet": "graspsense.sim.engine",
    "HandSpec": "graspsense.sim.hand",
    "fk": "graspsense.sim.hand",
    "ik_finger": "graspsense.sim.hand",
    "jacobian": "graspsense.sim.hand",
    "load_hand": "graspsense.sim.hand",
    "palm_pose_for": "graspsense.sim.hand",
    "CATALOGUE": "graspsense.sim.objects",
    "ObjectSpec": "graspsense.sim.objects",
    "catalogue": "graspsense.sim.objects",
    "make_object": "graspsense.sim.objects",
    "spawn": "graspsense.sim.objects",
    "ProbeNoise": "graspsense.sim.probe",
    "probe": "graspsense.sim.probe",
    "render_run": "graspsense.sim.record",
    "TrialConfig": "graspsense.sim.trial",
    "TrialResult": "graspsense.sim.trial",
    "UnreachableGrasp": "graspsense.sim.trial",
    "read_grasp": "graspsense.sim.trial",
    "run_trial": "graspsense.sim.trial",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
