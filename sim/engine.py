"""The pybullet boundary: a quiet import and a DIRECT-mode session with contact settings.

Settings (chosen for stable contact, docs/design.md section 9): time step 1/480 s, 150 solver
iterations, split impulse on, contact ERP 0.2, gravity -9.81 m/s^2 along z. Everything
pybullet returns (tuples) is converted to float64 numpy arrays here and in the modules
that call it; the rest of the project never sees a pybullet tuple.
"""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

__all__ = ["import_pybullet", "quiet_stdout", "Session", "SETTINGS"]

SETTINGS = {
    "time_step": 1.0 / 480.0,
    "solver_iterations": 150,
    "gravity": -9.81,
    "contact_erp": 0.2,
}

_PB = None


@contextlib.contextmanager
def quiet_stdout():
    """Send C-level stdout and stderr to /dev/null for the duration (pybullet prints its
    build banner on stderr when imported, and V-HACD its progress on stdout)."""
    streams = []
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
            streams.append(stream.fileno())
        except (AttributeError, OSError, ValueError):
            pass
    saved = [os.dup(fd) for fd in streams]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in streams:
            os.dup2(devnull, fd)
        yield
        _flush_c_stdio()
    finally:
        for fd, keep in zip(streams, saved, strict=True):
            os.dup2(keep, fd)
            os.close(keep)
        os.close(devnull)


def import_pybullet():
    """Import pybullet without its build banner (it would add a line to every error)."""
    global _PB
    if _PB is None:
        with quiet_stdout():
            import pybullet as pb
        _PB = pb
    return _PB


def _flush_c_stdio() -> None:
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


class Session:
    """A pybullet DIRECT physics client.

    Use as a context manager, or call :meth:`close`. ``self.p`` is the pybullet module and
    ``self.cid`` the client id; :meth:`call` forwards a call with the client id.
    """

    def __init__(self, gravity: bool = True):
        self.p = import_pybullet()
        with quiet_stdout():
            self.cid = self.p.connect(self.p.DIRECT)
        self.call("setPhysicsEngineParameter", fixedTimeStep=SETTINGS["time_step"],
                  numSolverIterations=SETTINGS["solver_iterations"], useSplitImpulse=1,
                  contactERP=SETTINGS["contact_erp"], deterministicOverlappingPairs=1)
        self.call("setGravity", 0, 0, SETTINGS["gravity"] if gravity else 0.0)

    def call(self, name: str, *args, **kwargs):
        return getattr(self.p, name)(*args, physicsClientId=self.cid, **kwargs)

    def step(self, n: int = 1) -> None:
        for _ in range(int(n)):
            self.p.stepSimulation(physicsClientId=self.cid)

    def pose(self, body: int) -> np.ndarray:
        """4 x 4 pose of a body's base in the world, float64."""
        pos, quat = self.call("getBasePositionAndOrientation", body)
        X = np.eye(4)
        X[:3, :3] = np.asarray(self.p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        X[:3, 3] = pos
        return X

    def close(self) -> None:
        if self.cid is not None and self.p.isConnected(self.cid):
            self.p.disconnect(self.cid)
        self.cid = None

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc):
        self.close()
        return False
