"""modeling.spatial.refine: touches folded in one by one, coefficients current after each."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import sample_surface
from graspsense.modeling.base.metrics import surface_metrics
from graspsense.modeling.fixtures import in_notch, object_mesh, synthetic_touches, vision_like_model
from graspsense.modeling.spatial.force_model import ForceModel3D
from graspsense.modeling.spatial.refine import build_force_model3d, parse_pair, refine
from graspsense.modeling.spatial.surface_estimate import LocalEstimate


def _chamfer(m, truth):
    return surface_metrics(m.triangles, truth, n=8000, seed=1)["chamfer_m"]


def test_touches_reduce_chamfer_and_the_force_model_stays_current():
    truth = object_mesh("lshape")
    m = vision_like_model(truth, seed=0)
    before = _chamfer(m, truth)
    fm = build_force_model3d(m, "prism", (48, 24), (6, 6))
    pts, nrm = synthetic_touches(truth, 20, seed=7)
    res = refine(m, pts, nrm, fm)
    assert len(res.steps) == 20 and len(res.coefficients) == 21
    assert _chamfer(m, truth) < 0.85 * before
    # incremental coefficients equal a fresh batch build of the refined model (with the
    # same parameterisation: the refined patches would give a slightly different rim)
    fresh = ForceModel3D(fm.param, (48, 24), (6, 6))
    fresh.build(m.ids, m.triangles, m.normals)
    np.testing.assert_allclose(fm.F, fresh.F, atol=1e-13)
    assert not np.allclose(res.coefficients[0], res.coefficients[-1])


def test_directed_touches_fill_the_inner_corner():
    from scipy.spatial import cKDTree

    truth = object_mesh("lshape")
    notch = sample_surface(truth[in_notch(truth.mean(axis=1))], 3000, np.random.default_rng(2))
    m = vision_like_model(truth, seed=0)

    def gap(model):
        pts = sample_surface(model.triangles, 20000, np.random.default_rng(3))
        return cKDTree(pts).query(notch)[0].mean()

    g0 = gap(m)
    pts, nrm = synthetic_touches(truth, 20, seed=5, region=in_notch)
    res = refine(m, pts, nrm, build_force_model3d(m, "prism", (48, 24), (6, 6)),
                 keep_history=False)
    # touches off every hull patch make touch-born triangles; later ones beside those
    # fuse into them (the local estimate) rather than pile up beside them
    kinds = [s.kind for s in res.steps]
    assert kinds.count("new") >= 3 and kinds.count("new") + kinds.count("local") >= 10
    assert gap(m) < 0.8 * g0


def test_parse_pair_and_validation():
    assert parse_pair("8x4", "--harmonics") == (8, 4)
    with pytest.raises(ValueError, match="AxB"):
        parse_pair("8", "--harmonics")
    with pytest.raises(ValueError, match="non-negative"):
        parse_pair("-1x2", "--grid")
    truth = object_mesh("cube")
    m = vision_like_model(truth)
    with pytest.raises(ValueError, match="2 touch points but 1 normals"):
        refine(m, np.zeros((2, 3)), np.ones((1, 3)), build_force_model3d(m))


def test_fold_touch_carves_the_path_then_applies_the_rules():
    """A probe down onto the top of a 2 cm cube, through a phantom patch 1 cm above it:
    the probe's tube is carved out of the phantom, the top is repositioned to the touched
    height (by hand)."""
    from graspsense.modeling.meshes import box_mesh
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.refine import TouchDatum, fold_touch, force_change

    cube = box_mesh((0.02, 0.02, 0.02))
    top = cube[(cube[:, :, 2] > 0.0199).all(axis=1)]
    phantom = top + [0, 0, 0.01]
    m = PatchModel(np.concatenate([top, phantom]), 1e-3)
    ids = m.ids.tolist()
    t = TouchDatum(np.array([0.0, 0.0, 0.0205]), np.array([0.0, 0, 1]), True,
                   np.array([0.0, 0, 0.1]), np.array([0.0, 0, -1]))
    upd = fold_touch(m, t, noise=5e-4, rules="literal")
    assert upd.kind == "reposition" and sorted(upd.carved) == ids[2:]
    assert set(upd.removed) == set(ids[2:]) and len(m) == 2 + len(upd.added)
    pieces = m.triangles[np.isin(m.ids, upd.added)]
    assert np.all(pieces[:, :, 2] == pytest.approx(0.03))  # what is left of the phantom
    assert np.all(np.linalg.norm(pieces.mean(axis=1)[:, :2], axis=1) > 0.003)
    row = m.index_of(upd.modified[0])
    assert m.triangles[row, :, 2] == pytest.approx(0.0205)
    change = force_change(m, upd)
    assert change["removed"] == upd.removed + upd.modified
    assert change["added_ids"] == upd.added + upd.modified
    assert change["added_tris"].shape == (len(upd.added) + 1, 3, 3)
    # without carving the phantom stays (the command line's refine does not carve)
    m2 = PatchModel(np.concatenate([top, phantom]), 1e-3)
    assert fold_touch(m2, t, carve=False).carved == [] and set(ids[2:]) <= set(m2.ids)
    # the local estimate carves the same and then moves the top toward the touch: the
    # prior's sigma is h / 2 = 0.5 mm, the probe's 0.25 mm, so at the touch the surface
    # moves 0.25 / (0.25 + 0.0625) = 0.8 of the 0.5 mm residual, 0.4 mm (one Gaussian:
    # the "right or off" mixture is surface_estimate's own test)
    m3 = PatchModel(np.concatenate([top, phantom]), 1e-3)
    upd = fold_touch(m3, t, noise=5e-4, estimate=LocalEstimate(right=0.0))
    assert upd.kind == "local" and sorted(upd.carved) == ids[2:] and len(m3) > 2
    high3 = m3.triangles[:, :, 2].max(axis=1) > 0.025  # what is left of the phantom
    assert high3.any() and np.all(m3.triangles[high3, :, 2] == pytest.approx(0.03))
    top3 = m3.triangles[~high3]
    corners = top3.reshape(-1, 3)
    at = np.argmin(np.linalg.norm(corners[:, :2], axis=1))
    assert np.linalg.norm(corners[at, :2]) < 1e-12  # a piece's corner at the touch
    assert corners[at, 2] == pytest.approx(0.02 + 0.8 * 5e-4, abs=1e-9)
    assert np.all(corners[:, 2] <= corners[at, 2] + 1e-12)  # less with distance


def test_a_miss_carves_what_it_swept_but_never_below_the_support_or_everything():
    from graspsense.modeling.spatial.patches import PatchModel
    from graspsense.modeling.spatial.refine import TouchDatum, fold_touch

    tri = np.array([[[-0.01, -0.01, 0.0], [0.01, -0.01, 0.0], [0.0, 0.01, 0.0]]])
    high = tri + [0, 0, 0.05]
    miss = TouchDatum(np.zeros(3), np.array([0.0, 0, 1]), False, np.array([0.0, 0, 0.1]),
                      np.array([0.0, 0, -1]), travel=0.3)
    m = PatchModel(np.concatenate([high, tri]), 1e-3)
    upd = fold_touch(m, miss, floor_z=0.02)  # stops at the support, 2 cm up
    assert upd.kind == "carve" and upd.removed == [0] and 1 in m.ids
    assert np.all(m.triangles[np.isin(m.ids, upd.added), :, 2] == 0.05)
    tiny = np.array([[[-0.001, -0.001, 0.05], [0.001, -0.001, 0.05], [0.0, 0.001, 0.05]]])
    only = PatchModel(tiny, 1e-3)  # wholly inside the probe's 3 mm tube
    assert fold_touch(only, miss).removed == [] and len(only) == 1  # never all of it


def test_write_refinement_writes_the_model_steps_and_figures(tmp_path):
    from graspsense.modeling.spatial.refine import write_refinement

    truth = object_mesh("lshape")
    m = vision_like_model(truth, seed=0)
    n0 = len(m)
    pts, nrm = synthetic_touches(truth, 4, seed=3)
    out = write_refinement(m, pts, nrm, tmp_path, truth, "prism", (32, 16), (4, 4), misses=2)
    assert (out["patches_before"], out["touches"], out["misses"]) == (n0, 4, 2)
    assert sum(out["kinds"].values()) == 4 and out["patches_after"] == len(m)
    with np.load(tmp_path / "model" / "coefficients.npz") as d:
        assert d["F"].shape[0] == 5  # the start and after each of the 4 touches
    assert len((tmp_path / "model" / "steps.jsonl").read_text().splitlines()) == 4
    assert out["metrics"]["after"]["chamfer_m"] > 0
    assert all(p.endswith(".png") for p in out["figures"])
