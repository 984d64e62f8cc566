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

__all__ = ["SampledGrasp", "ranked_samples", "sample_grasp"]

#: What :func:`ranked_samples` keeps: goals (task covered and sufficient), or every
#: force-closure set (sufficient, the task perhaps not covered).
KEEP = ("goal", "sufficient")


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


def ranked_samples(problem: SpatialProblem, n_contacts: int, samples: int,
                   rng: np.random.Generator, keep: str = "goal") -> tuple[list, float | None]:
    """Draw ``samples`` random accessible contact sets; keep the ``keep`` ones (:data:`KEEP`).

    Returns
    -------
    ranked : list of (float, ndarray (n_contacts, 2))
        The kept sets' Ferrari-Canny epsilon (scaled generators, moment scale 1) and
        surface coordinates, the largest epsilon first.
    time_to_first_s : float or None
        Until the first kept set (s).
    """
    from graspsense.planning.wrench import ferrari_canny, sufficiency

    if keep not in KEEP:
        raise ValueError(f"keep must be one of {', '.join(KEEP)}, got '{str(keep)[:40]}'")
    t0 = time.perf_counter()
    first = None
    cands = []
    for _ in range(samples):
        uv = np.array([problem.sample(rng, j) for j in range(n_contacts)])
        g = problem.generators(uv)
        if not (problem.goal_of(g) if keep == "goal"
                else len(g) > 0 and sufficiency(g, problem.task).sufficient):
            continue
        if first is None:
            first = time.perf_counter() - t0
        cands.append((ferrari_canny(g, 1.0), uv))
    cands.sort(key=lambda c: -c[0])
    return cands, first


def sample_grasp(problem: SpatialProblem, n_contacts: int = 3, samples: int = 200,
                 seed: int = 0, hand=None, reach_checks: int = 10) -> SampledGrasp:
    """Draw ``samples`` random accessible contact sets and keep the best goal by epsilon."""
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    t0 = time.perf_counter()
    cands, first = ranked_samples(problem, n_contacts, samples, np.random.default_rng(seed))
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
