"""planning.loop.policies: where each touch policy asks to touch, on the 10 x 6 x 4 cm box
(the loop that runs them is in test_agent.py)."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.modeling.spatial.patches import PatchModel
from graspsense.planning.loop.agent import AgentConfig
from graspsense.planning.loop.policies import (
    TriedTargets,
    contact_uncertainty,
    patch_rows,
    select_touch,
    uncertainty_at,
)
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.tasks import parse_task

BOX = box_mesh((0.1, 0.06, 0.04))  # base at z = 0


def test_contact_uncertainty_is_prism_plus_tilt_times_distance():
    # a touch-born triangle: h = 0.5 mm, tilt 10 degrees; 3 mm from its centroid the
    # plane may be off by 0.5 + 3 tan(10 deg) = 1.029 mm
    tri = np.array([[[0, 0, 0], [0.01, 0, 0], [0, 0.01, 0]]], float)
    m = PatchModel(tri, 5e-4, tilt=np.radians(10), provenance="touch")
    c = tri[0].mean(0)
    u = contact_uncertainty(m, np.array([0, -1]), np.array([c + [0.003, 0, 0], c]))
    assert u[0] == pytest.approx(5e-4 + 0.003 * np.tan(np.radians(10)))
    assert u[1] == np.inf  # no patch under the contact


def test_uncertainty_at_one_hit_is_contact_uncertainty():
    # the one-point form the loop's surface judge asks at every ray hit must give what
    # the vectorised one gives, on tilted patches of different heights (hand reference:
    # the test above), and inf on a triangle that has no patch
    rng = np.random.default_rng(3)
    m = PatchModel(BOX, rng.uniform(1e-4, 2e-2, 12), tilt=rng.uniform(0, 1.6, 12))
    P = SpatialProblem(m.triangles, ContactModel3D("friction"), parse_task("hypercube", 6),
                       ids=m.ids)
    tri = rng.integers(0, 12, 20)
    pts = BOX[tri].mean(axis=1) + rng.normal(0, 0.01, (20, 3))
    at = uncertainty_at(m, P)
    ref = contact_uncertainty(m, patch_rows(m, P, tri), pts)
    np.testing.assert_allclose([at(p, t) for p, t in zip(pts, tri.tolist(), strict=True)],
                               ref, rtol=1e-12)
    P.ids = P.ids + 100  # no triangle of the problem is a patch now
    assert uncertainty_at(m, P)(pts[0], 0) == np.inf


def _setup(unc):
    m = PatchModel(BOX, unc)
    P = SpatialProblem(m.triangles, ContactModel3D("friction"), parse_task("hypercube", 6),
                       ids=m.ids)
    plan = type("Plan", (), {"uv": np.array([[0.0, 0.5], [np.pi, 0.5]])})()
    return m, P, plan


def test_uncertainty_policy_takes_the_largest_prism_it_can_reach():
    unc = np.full(12, 1e-3)
    n = np.cross(BOX[:, 1] - BOX[:, 0], BOX[:, 2] - BOX[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    bottom = np.flatnonzero(n[:, 2] < 0)
    unc[bottom] = 0.02  # the base: a probe cannot come at it from below the table
    want = int(np.flatnonzero(n[:, 0] > 0.9)[0])
    unc[want] = 0.009  # the largest a probe can reach: a triangle of the +x side
    m, P, plan = _setup(unc)
    req = select_touch("uncertainty", m, P, plan, AgentConfig(), TriedTargets(),
                       np.random.default_rng(0))
    np.testing.assert_allclose(req.target, m.centroids[want])
    assert req.reason.startswith("uncertainty")
    # the approach starts `standoff` outside along the outward normal
    np.testing.assert_allclose(req.origin - req.target, 0.05 * m.normals[want], atol=1e-15)


def test_task_policy_touches_a_contact_only_above_its_floor():
    # every patch 2 mm uncertain, so every planned contact is (a patch's centroid is 0
    # tilt away): above the default 1 mm floor the task policy asks for contact 0 or 1;
    # with the floor at 3 mm no contact or patch near them is worth a probe, and it
    # falls to the largest prism anywhere (the uncertainty policy)
    m, P, plan = _setup(2e-3)
    rng = np.random.default_rng(0)
    req = select_touch("task", m, P, plan, AgentConfig(), TriedTargets(), rng)
    assert req.reason == "task: contact 0 uncertain (2.0 mm)" and req.contact == 0
    req = select_touch("task", m, P, plan, AgentConfig(touch_floor=3e-3), TriedTargets(), rng)
    assert req.reason.startswith("uncertainty: largest prism") and req.contact is None


def test_random_and_even_policies():
    m, P, plan = _setup(5e-3)
    cfg = AgentConfig()
    tried = TriedTargets()
    rng = np.random.default_rng(3)
    a = select_touch("random", m, P, plan, cfg, tried, rng)
    b = select_touch("random", m, P, plan, cfg, tried, rng)
    assert a.reason == "random" and np.linalg.norm(a.target - b.target) > 0
    # even: each next target is the sample farthest from every earlier one, so the
    # second is farther from the first than any other sample of the same draw would be
    tried = TriedTargets()
    e1 = select_touch("even", m, P, plan, cfg, tried, np.random.default_rng(5))
    tried.add(e1.target)
    e2 = select_touch("even", m, P, plan, cfg, tried, np.random.default_rng(5))
    assert e2.reason.startswith("even")
    assert np.linalg.norm(e2.target - e1.target) > 0.06  # across a 10 x 6 x 4 cm box
    with pytest.raises(ValueError, match="unknown policy"):
        select_touch("nearest", m, P, plan, cfg, TriedTargets(), np.random.default_rng(0))


def test_a_tried_target_is_not_asked_again():
    m, P, plan = _setup(5e-3)
    tried = TriedTargets()
    cfg = AgentConfig()
    seen = []
    for _ in range(3):
        req = select_touch("uncertainty", m, P, plan, cfg, tried, np.random.default_rng(0))
        tried.add(req.target)
        seen.append(req.target)
    assert min(np.linalg.norm(seen[i] - seen[j]) for i in range(3) for j in range(i)) > 2e-3
