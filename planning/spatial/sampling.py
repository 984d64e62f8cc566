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

__all__ = ["SampledGrasp", "ranked_samples", "sample_grasp", "uniform_sets", "hand_shaped_sets",
           "rank_sufficient"]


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
                   rng: np.random.Generator) -> tuple[list, float | None]:
    """Draw ``samples`` random accessible contact sets, one contact at a time; keep the
    goals (the task covered and the set sufficient).

    Returns
    -------
    ranked : list of (float, ndarray (n_contacts, 2))
        The kept sets' Ferrari-Canny epsilon (scaled generators, moment scale 1) and
        surface coordinates, the largest epsilon first.
    time_to_first_s : float or None
        Until the first kept set (s).
    """
    from graspsense.planning.wrench import ferrari_canny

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


def _draw(problem: SpatialProblem, rng: np.random.Generator, j: int, k: int) -> np.ndarray:
    """``k`` coordinate pairs (k, 2) drawn as :meth:`SpatialProblem.sample` draws one for
    contact ``j`` (uniform over the periods, ``v_range`` and the contact's range), not yet
    tested for access."""
    pu, pv = problem.periods
    if problem.ranges is not None:
        (u0, u1), (v0, v1) = problem.ranges[j]
        span = (u1 - u0) % pu or pu
        return np.c_[(u0 + rng.uniform(0, span, k)) % pu, rng.uniform(v0, v1, k)]
    v0, v1 = problem.v_range if problem.v_range is not None else (0.0, pv)
    return np.c_[rng.uniform(0, pu, k), rng.uniform(v0, v1, k)]


def uniform_sets(problem: SpatialProblem, n_contacts: int, count: int,
                 rng: np.random.Generator, rounds: int = 8) -> np.ndarray:
    """Up to ``count`` contact sets (m, n_contacts, 2), each contact drawn uniformly over
    its own accessible surface, independently (:func:`ranked_samples`' draws, rejected in
    batches of ``4 count`` rays cast together, at most ``rounds`` batches a contact);
    fewer when a contact's accessible surface is that rare, none when it has none."""
    if count < 1 or n_contacts < 1:
        raise ValueError(f"count and n_contacts must be >= 1, got {count} and {n_contacts}")
    per = []
    for j in range(n_contacts):
        got, have = [], 0
        for _ in range(rounds):
            uv = _draw(problem, rng, j, 4 * count)
            ok = problem.accessible(uv, [j] * len(uv))
            got.append(uv[ok])
            have += int(ok.sum())
            if have >= count:
                break
        per.append(np.concatenate(got)[:count])
    m = min(len(x) for x in per)
    return np.stack([x[:m] for x in per], axis=1)


def hand_shaped_sets(problem: SpatialProblem, n_contacts: int, fingers: int, count: int,
                     rng: np.random.Generator, jitter: float = 0.1) -> np.ndarray:
    """Of ``count`` contact sets shaped like a hand of ``fingers`` closing at one height
    (contact ``i`` at azimuth ``u0 + 2 pi i / fingers``, each jittered by up to ``jitter``
    rad and 2% of the height's period; ``u0`` and the height uniform), the accessible ones
    (m, n_contacts, 2), in the order drawn."""
    if count < 1 or n_contacts < 1 or fingers < 1:
        raise ValueError(f"count, n_contacts and fingers must be >= 1, got {count}, "
                         f"{n_contacts} and {fingers}")
    pu, pv = problem.periods
    v0, v1 = problem.v_range if problem.v_range is not None else (0.0, pv)
    u0, v = rng.uniform(0, pu, count), rng.uniform(v0, v1, count)
    uv = np.stack([u0[:, None] + 2 * np.pi * np.arange(n_contacts) / fingers
                   + rng.uniform(-jitter, jitter, (count, n_contacts)),
                   v[:, None] + rng.uniform(-0.02, 0.02, (count, n_contacts)) * pv], axis=2)
    uv = problem.wrap(uv.reshape(-1, 2)).reshape(count, n_contacts, 2)
    ok = problem.accessible(uv.reshape(-1, 2), list(range(n_contacts)) * count)
    return uv[ok.reshape(count, n_contacts).all(axis=1)]


def rank_sufficient(problem: SpatialProblem, sets) -> list:
    """The sufficient sets (force closure for the task) among ``sets`` (m, n, 2), as
    ``(epsilon, uv (n, 2))`` (Ferrari-Canny, moment scale 1), the largest epsilon first."""
    from graspsense.planning.wrench import ferrari_canny, sufficiency

    out = []
    for uv in sets:
        g = problem.generators(uv)
        if len(g) and sufficiency(g, problem.task).sufficient:
            out.append((ferrari_canny(g, 1.0), uv))
    out.sort(key=lambda c: -c[0])
    return out
