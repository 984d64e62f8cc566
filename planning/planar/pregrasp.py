"""Planar Pregrasp (docs/design.md section 7): the hand frame ``(x, y, phi)`` moves one
DOF at a time, the fingers closing along fixed approach directions in the hand frame so
that the contacts ride with it, and the DOF with the largest predicted reduction
``<P dW/dx, S>^2 / |P dW/dx|^2`` is taken (the first-order model of
:mod:`graspsense.planning.planar.behaviours`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.planning.planar.behaviours import summed_errors
from graspsense.planning.planar.problem import PlanarProblem
from graspsense.planning.tasks import Task

__all__ = ["PlanarHand", "PregraspResult", "pregrasp"]


@dataclass(frozen=True)
class PlanarHand:
    """A planar hand: fingers close along fixed approach directions in the hand frame.

    Finger k starts at ``R (cos psi_k, sin psi_k)`` in the hand frame, ``psi_k = 2 pi k / n``,
    and closes toward the hand origin; its contact is where that ray first meets the object.

    Attributes
    ----------
    n_fingers : int
    reach : float
        Radius R of the finger bases, in contour units (must clear the object).
    """

    n_fingers: int
    reach: float

    def rays(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """Ray origins and directions in the object frame for hand pose ``(x, y, phi)``.

        Returns
        -------
        origins, directions : ndarray, shape (n_fingers, 2)
        """
        x, y, phi = pose
        psi = 2 * np.pi * np.arange(self.n_fingers) / self.n_fingers + phi
        radial = np.stack([np.cos(psi), np.sin(psi)], 1)
        return np.array([x, y]) + self.reach * radial, -radial

    def contacts(self, problem: PlanarProblem, pose) -> np.ndarray | None:
        """Surface coordinates where the fingers land, or None when a finger misses."""
        o, d = self.rays(pose)
        us = problem.contour.ray_hits(o, d)
        return None if np.any(np.isnan(us)) else us

    def contacts_at(self, problem: PlanarProblem, poses) -> np.ndarray:
        """:meth:`contacts` of many hand poses (m, 3) with one ray cast: (m, n_fingers),
        NaN where a finger misses."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        psi = (2 * np.pi * np.arange(self.n_fingers) / self.n_fingers)[None, :] + poses[:, 2:3]
        radial = np.stack([np.cos(psi), np.sin(psi)], axis=-1)  # (m, n, 2)
        o = poses[:, None, :2] + self.reach * radial
        us = problem.contour.ray_hits(o.reshape(-1, 2), -radial.reshape(-1, 2))
        return us.reshape(len(poses), self.n_fingers)


@dataclass
class PregraspResult:
    """Outcome of Pregrasp: hand pose ``(x, y, phi)``, contacts, steps, the pose trace."""

    __repr__ = short_repr

    pose: np.ndarray
    us: np.ndarray
    steps: int
    converged: bool
    poses: list = field(default_factory=list)


def pregrasp(problem: PlanarProblem, hand: PlanarHand, pose, model=None,
             task: Task | None = None, max_steps: int = 300) -> PregraspResult:
    """Move the hand frame one DOF at a time to lower ``|S|^2``.

    Parameters
    ----------
    pose : array_like, shape (3,)
        Starting hand pose ``(x, y, phi)`` in the object frame (contour units, radians).

    Raises
    ------
    ValueError
        If a finger misses the object at the starting pose.
    """
    model = problem.model() if model is None else model
    task = problem.task if task is None else task
    pose = np.array(pose, dtype=np.float64)
    us = hand.contacts(problem, pose)
    if us is None:
        raise ValueError("a finger misses the object at the starting hand pose")
    size = problem.moment_scale
    max_move = np.array([0.1 * size, 0.1 * size, 0.1])
    trust = max_move.copy()
    fd = np.array([1e-5 * size, 1e-5 * size, 1e-5])
    length = problem.length
    poses = [pose.copy()]
    steps = 0
    for _ in range(max_steps):
        gens = model.wrench(us)
        s = summed_errors(task, gens, None)[0]
        dwu = task.project(model.dwrench(us).sum(axis=1))  # (n, D) per unit du
        best = None
        # the contacts at pose +- fd along each DOF, all six hand poses in one ray cast
        probes = np.repeat(pose[None, :], 6, axis=0)
        probes[0::2] += np.diag(fd)
        probes[1::2] -= np.diag(fd)
        hits = hand.contacts_at(problem, probes)  # (6, n)
        for d in range(3):
            if trust[d] < 1e-4 * max_move[d]:
                continue
            up, um = hits[2 * d], hits[2 * d + 1]
            if np.isnan(up).any() or np.isnan(um).any():
                continue
            dudx = (np.mod(up - um + length / 2, length) - length / 2) / (2 * fd[d])
            dwdx = dudx @ dwu  # (D,)
            den = float(dwdx @ dwdx)
            if den < 1e-18:
                continue
            gain = float(dwdx @ s) ** 2 / den
            if best is None or gain > best[0]:
                best = (gain, d, float(dwdx @ s) / den)
        if best is None or best[0] < 1e-10:
            return PregraspResult(pose, us, steps, True, poses)
        _, d, dx = best
        trial = pose.copy()
        trial[d] += float(np.clip(dx, -trust[d], trust[d]))
        ut = hand.contacts(problem, trial)
        if ut is not None:
            st = summed_errors(task, model.wrench(ut), None)[0]
            if float(st @ st) < float(s @ s):
                pose, us = trial, ut
                steps += 1
                trust[d] = min(max_move[d], trust[d] * 1.5)
                poses.append(pose.copy())
                continue
        trust[d] *= 0.5
    return PregraspResult(pose, us, steps, False, poses)
