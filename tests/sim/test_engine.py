"""sim.engine: the quiet pybullet import and the session."""

import subprocess
import sys

import numpy as np

from graspsense.sim.engine import SETTINGS, Session


def test_session_settings_and_pose():
    with Session() as s:
        assert s.p.isConnected(s.cid)
        params = s.call("getPhysicsEngineParameters")
        assert params["fixedTimeStep"] == SETTINGS["time_step"]
        assert params["numSolverIterations"] == SETTINGS["solver_iterations"]
        col = s.call("createCollisionShape", s.p.GEOM_SPHERE, radius=0.01)
        b = s.call("createMultiBody", baseMass=1.0, baseCollisionShapeIndex=col,
                   basePosition=[0, 0, 1])
        s.step(48)  # 0.1 s of free fall
        z = s.pose(b)[2, 3]
        assert z < 1.0 and abs(z - (1 - 0.5 * 9.81 * 0.1**2)) < 5e-3
    assert s.cid is None


def test_import_prints_nothing():
    code = "from sim.engine import Session\nSession().close()\nprint('ok')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "ok\n" and r.stderr == ""
    assert np.isfinite(SETTINGS["gravity"])
