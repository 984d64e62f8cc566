"""planning.spatial.behaviours: Contact Geometry over (u, v)."""

import numpy as np
import pytest

from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.contacts import ContactModel3D
from graspsense.planning.spatial.behaviours import contact_geometry_3d
from graspsense.planning.spatial.problem import SpatialProblem
from graspsense.planning.tasks import hypercube
from graspsense.planning.wrench import error_sum


def _summed_error(gens, task):
    """S = sum of the 2N error vectors, from scratch (the loop keeps it incrementally)."""
    return error_sum(gens.reshape(-1, gens.shape[-1]), task)


@pytest.fixture(scope="module")
def cube():
    return SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.8),
                          hypercube(6))


@pytest.mark.parametrize("rule", ["steepest", "least"])
@pytest.mark.parametrize("k", [(1, 1), (4, 4), (8, 8)])
def test_never_raises_the_model_objective_and_stays_accessible(cube, rule, k):
    rng = np.random.default_rng(3)
    series = cube.model(k)
    for _ in range(3):
        uv = np.array([cube.sample(rng, j) for j in range(3)])
        before = _summed_error(cube.model_wrench(series, uv), cube.task)
        res = contact_geometry_3d(cube, uv, series, rule=rule, max_steps=200)
        after = _summed_error(cube.model_wrench(series, res.uv), cube.task)
        assert after @ after <= before @ before + 1e-12
        # every accepted step, judged from scratch, kept |S|^2 from growing: the loop's
        # incremental S (changed by -M dW_j per step) follows the true one
        cur, last = uv.copy(), before @ before
        for j, u, v in res.path:
            cur[j] = (u, v)
            s = _summed_error(cube.model_wrench(series, cur), cube.task)
            assert s @ s <= last + 1e-12
            last = s @ s
        assert last == pytest.approx(after @ after, abs=1e-12)
        assert cube.accessible(res.uv).all()
        assert all(cube.accessible([[u, v]], [j])[0] for j, u, v in res.path)
        assert res.steps == len(res.path)


def test_a_stop_callback_ends_the_run(cube):
    rng = np.random.default_rng(5)
    uv = np.array([cube.sample(rng, j) for j in range(3)])
    calls = []
    res = contact_geometry_3d(cube, uv, stop=lambda x: calls.append(x) or True)
    assert res.stopped and res.steps == 1 and len(calls) == 1


def test_inaccessible_surface_is_refused(cube):
    cube_v = SpatialProblem(cube.triangles, cube.contact, cube.task, v_range=(0.45, 0.55))
    rng = np.random.default_rng(0)
    uv = np.array([cube_v.sample(rng, j) for j in range(3)])
    res = contact_geometry_3d(cube_v, uv, max_steps=200)
    assert np.all((res.uv[:, 1] >= 0.45) & (res.uv[:, 1] <= 0.55))
    # the band is a v bound: steps are cut to it, or slide along u from on it, so no
    # trial is cast outside and refused; some contact ends on the bound and still moved
    assert res.rejected_inaccessible == 0 and res.steps > 0
    assert np.isclose(res.uv[:, 1], 0.45).any() or np.isclose(res.uv[:, 1], 0.55).any()
    # a contact range's v interval bounds it the same way
    cube_r = SpatialProblem(cube.triangles, cube.contact, cube.task,
                            ranges=[((0.0, 6.3), (0.3, 0.5))] * 3)
    lo, hi = cube_r.v_bounds(0)  # (0.32, 0.5): 12 mm of minimum height is 0.12 of v
    start = np.c_[uv[:, 0], np.clip(uv[:, 1], lo, hi)]
    res = contact_geometry_3d(cube_r, start, max_steps=200)
    assert res.rejected_inaccessible == 0 and np.all(
        (res.uv[:, 1] >= lo) & (res.uv[:, 1] <= hi))


def test_the_halvings_of_a_refused_trial_are_cast_together(cube):
    # near the cube's vertical creases (an 8 mm edge margin) trials are refused; one at a
    # time each refusal of a new trial would cast a ray (steps + refusals casts at
    # least), cast together a refused trial's halvings cost one cast between them
    margin = SpatialProblem(cube.triangles, cube.contact, cube.task, edge_margin=0.008)
    rows = []
    cast = margin.cast_rays
    margin.cast_rays = lambda r: rows.append(len(np.reshape(r, (-1, 6)))) or cast(r)
    rng = np.random.default_rng(3)
    uv = np.array([margin.sample(rng, j) for j in range(3)])
    margin.clear_caches()
    rows.clear()
    res = contact_geometry_3d(margin, uv, max_steps=200)
    assert res.rejected_inaccessible > 0
    assert max(rows) > 1 and len(rows) < res.steps + res.rejected_inaccessible
    assert all(margin.accessible([[u, v]], [j])[0] for j, u, v in res.path)


def test_unknown_rule(cube):
    with pytest.raises(ValueError, match="contact-selection rule"):
        contact_geometry_3d(cube, [[0, 0.5], [2, 0.5]], rule="random")
