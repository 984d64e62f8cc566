"""The simulated workcell (pybullet, DIRECT mode): object catalogue, camera path and
renderer, tactile probe, a multifingered hand generated as URDF with its own kinematics,
grasp execution and the physics trial, recording into run directories, and its benchmark.

sim may import perception (for the stream records it writes) and modeling (for shapes),
never planning.
"""

from __future__ import annotations

import importlib

#: Public names and the module that defines each; imported on first use, so that
#: importing one sub-package (the floor, say) does not import the whole package.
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

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
