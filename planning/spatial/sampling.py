"""The sampling baseline: random contact sets ranked by the Ferrari-Canny epsilon.

The usual analytic approach (as in GraspIt!-style samplers and Dex-Net's candidates):
draw contact sets uniformly over the accessible surface, keep the force-closure
(sufficient) ones, and rank them by epsilon. With a hand, candidates are tried in epsilon
order until the hand reaches one (:func:`planning.spatial.reach.reach`), at most ``reach_checks``
of them. Reported: the time to the first sufficient sample, the time to the end, and the
chosen set.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from graspsense.planning.spatial.problem import SpatialProblem

__all__ = ["SampledGrasp", "sample_grasp"]


@dataclass
class SampledGrasp:
    """The sampler's result.

    Attributes
    ----------
    uv : ndarray, shape (n, 2) or None
        The chosen contact set (None when no sample was sufficient, or none reachable).
    epsilon : float
    sufficient_samples : int
    samples : int
    time_to_first_s : float or None
        Until the first sufficient sample.
    time_s : float
    reach : Reach or None
    """

    uv: np.ndarray | None
    epsilon: float
    sufficient_samples: int
    samples: int
    time_to_first_s: float | None
    time_s: float
    reach: object = None


def sample_grasp(problem: SpatialProblem, n_contacts: int = 3, samples: int = 200,
                 seed: int = 0, hand=None, reach_checks: int = 10) -> SampledGrasp:
    """Draw ``samples`` random accessible contact sets and keep the best by epsilon."""
    from graspsense.planning.wrench import ferrari_canny

    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    first = None
    cands = []
    for _ in range(samples):
        uv = np.array([problem.sample(rng, j) for j in range(n_contacts)])
        g = problem.generators(uv)
        if not problem.goal_of(g):
            continue
        if first is None:
            first = time.perf_counter() - t0
        cands.append((ferrari_canny(g, 1.0), uv))
    cands.sort(key=lambda c: -c[0])
    chosen, r = (cands[0] if cands else (0.0, None)), None
    if hand is not None and cands:
        from graspsense.planning.spatial.reach import reach

        chosen = (0.0, None)
        for eps, uv in cands[:reach_checks]:
            h = problem.surface(uv)
            r = reach(h.points, h.normals, hand, triangles=problem.triangles)
            if r.reachable:
                chosen = (eps, uv)
                break
        else:
            r = None
    return SampledGrasp(chosen[1], float(chosen[0]), len(cands), samples, first,
                        time.perf_counter() - t0, r)
