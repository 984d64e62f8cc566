"""perception.pipeline: every stage end to end on rendered runs (24 views, 640 x 480).

The targets of the perception issue are checked on real renders: the L-prism in the
fast tests; the square prism, the hexagonal prism and the box, the cylinder (extremal
contours and their radius) and the striped box (markings) in the slow ones.
"""

import numpy as np
import pytest

from graspsense.modeling.base.metrics import object_diagonal, surface_metrics
from graspsense.perception.dataset.runs import read_ground_truth
from graspsense.perception.evaluation import edge_metrics, line_metrics, recovered_edges
from graspsense.perception.lines.lines3d import Line3D
from graspsense.perception.pipeline import _table_z, classify, clip_to_support, perceive
from graspsense.sim.record import render_run


def _render(tmp_path_factory, obj, markings=False):
    d = tmp_path_factory.mktemp("p") / "run"
    render_run(obj, d, views=24, size=(640, 480), seed=0, markings=markings)
    return d


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return _render(tmp_path_factory, "lshape")


def _evaluate(run, res):
    gt = read_ground_truth(run)
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    diag = object_diagonal(gt["triangles"])
    return (line_metrics(res.lines, tris, diagonal=diag),
            surface_metrics(res.patches.triangles, tris, diagonal=diag),
            edge_metrics(tris, recovered_edges(res.lines, res.patches.faces), diagonal=diag), diag)


def _meets_the_geometric_targets(run, res):
    lines, patches, edges, diag = _evaluate(run, res)
    assert edges["edges_recovered"] == edges["edges"]  # every true edge within 2% diag
    assert patches["chamfer_m"] < 0.01 * diag and patches["fscore_2pct"] > 0.9
    assert lines["precision"] >= 0.95
    assert lines["confusion"].get("crease", {}).get("crease", 0) >= \
        0.9 * sum(lines["confusion"].get("crease", {}).values())
    assert res.timings["lines_s_per_frame"] > 0 and res.timings["patches_s"] > 0


def test_perceive_reads_no_ground_truth_and_meets_the_targets_on_the_l_prism(run,
                                                                           monkeypatch):
    from graspsense.perception.dataset import runs

    def forbidden(*a, **k):
        raise AssertionError("perception read the ground truth")

    with monkeypatch.context() as m:
        m.setattr(runs, "read_ground_truth", forbidden)
        res = perceive(run)
    assert len(res.frames) == 24 and len(res.lines) >= 20
    assert res.hull is not None and len(res.hull_points) > 1000
    assert set(res.timings) >= {"lines_s_per_frame", "matching_s", "lines3d_s",
                                "silhouettes_s", "patches_s", "total_s"}
    # 6 sides, the top and the closed bottom; the bottom alone unseen, on the table
    assert len(res.patches.faces) == 8
    (bottom,) = [f for f in res.patches.faces if not f.seen]
    np.testing.assert_allclose(bottom.polygon[:, 2], 0.0, atol=1e-12)
    assert len(bottom.polygon) == 6  # concave, like the footprint
    _meets_the_geometric_targets(run, res)


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["square", "ngon:6", "box:0.1,0.06,0.04"])
def test_the_geometric_targets_on_the_other_polyhedra(tmp_path_factory, obj):
    run = _render(tmp_path_factory, obj)
    _meets_the_geometric_targets(run, perceive(run))


@pytest.mark.slow
def test_a_cylinder_gives_extremal_contours_and_its_radius(tmp_path_factory):
    run = _render(tmp_path_factory, "cylinder")
    res = perceive(run)
    env = [L for L in res.lines if L.generators is not None]
    assert len(env) >= 2 and all(L.label == "extremal" for L in env)
    for L in env:  # the catalogue cylinder has radius 4 cm
        assert abs(L.radius - 0.04) <= 0.05 * 0.04
    lines, patches, _, diag = _evaluate(run, res)
    side = lines["confusion"].get("extremal", {})
    assert side.get("extremal", 0) > 0.5 * sum(side.values())
    assert any(f.plane[2] > 0.99 for f in res.patches.faces)  # the cap over the contours
    assert patches["fscore_2pct"] > 0.9


@pytest.mark.slow
def test_painted_stripes_are_markings(tmp_path_factory):
    run = _render(tmp_path_factory, "box:0.1,0.06,0.04", markings=True)
    res = perceive(run)
    lines, patches, _, diag = _evaluate(run, res)
    paint = lines["confusion"]["marking"]
    assert paint.get("marking", 0) >= 0.8 * sum(paint.values()) and paint["marking"] >= 10
    creases = lines["confusion"]["crease"]
    assert creases.get("crease", 0) >= 0.9 * sum(creases.values())
    assert patches["chamfer_m"] < 0.01 * diag


def test_matched_pairs_skip_views_too_far_apart():
    """On a circle 25 degrees up the optical axes of views an azimuth ``a`` apart meet at
    ``acos(cos^2 25 cos a + sin^2 25)``: 40.6 degrees at a = 45 (an orbit of 8, matched
    under MATCH_MAX_DEG = 60), 67.0 at a = 75 and 79.7 at a = 90 (not); a jump to a view
    from above (65 degrees from every view of the circle) is not matched either."""
    from graspsense.modeling.base import tolerances as tol
    from graspsense.perception.pipeline import matched_pairs
    from graspsense.sim.camera import look_at, orbit

    assert tol.MATCH_MAX_DEG == 60.0
    eight = orbit([0, 0, 0.03], 0.35, 8, (25.0,))
    assert matched_pairs(eight) == [(i, i + 1) for i in range(7)]
    assert matched_pairs(eight, neighbours=2) == [(i, i + 1) for i in range(7)]
    five = orbit([0, 0, 0.03], 0.35, 24, (25.0,))[::5]  # 75 degrees apart
    assert matched_pairs(five) == []
    top = look_at([0, 0, 0.5], [0, 0, 0.03])
    assert matched_pairs(np.r_[eight[:2], top[None]]) == [(0, 1)]
    assert matched_pairs(eight, max_deg=35.0) == []


def test_classification_rule():
    a = Line3D(np.zeros((2, 3)), np.array([1.0, 0, 0]), spread=1e-4, plane_residual=1e-5)
    b = Line3D(np.zeros((2, 3)), np.array([1.0, 0, 0]), spread=0.01, plane_residual=1e-5)
    c = Line3D(np.zeros((2, 3)), np.array([0, 0, 1.0]), radius=0.04,
               generators=np.zeros((4, 2, 3)))
    classify([a, b, c])
    assert (a.label, b.label, c.label) == ("fixed", "extremal", "extremal")
    assert c.evidence["radius_m"] == 0.04 and a.evidence["spread_m"] == 1e-4


def test_the_table_height_of_a_support_plane():
    # n . x + d = 0 with n = (0, 0, 2), d = -0.02: z = 0.01; a tilted plane has no one
    # height, and no plane none.
    assert _table_z((0.0, 0.0, 1.0, 0.0)) == 0.0
    assert _table_z((0.0, 0.0, 2.0, -0.02)) == pytest.approx(0.01)
    assert _table_z((0.0, 0.1, 1.0, 0.0)) is None
    assert _table_z(None) is None


def test_lines_are_clipped_to_the_support_plane():
    up = (0.0, 0.0, 1.0, 0.0)
    a = Line3D(np.array([[0, 0, -0.01], [0, 0, 0.03]]), np.array([0, 0, 1.0]))
    below = Line3D(np.array([[0, 0, -0.02], [0.01, 0, -0.01]]), np.array([1.0, 0, 0]))
    g = np.array([[[0.04, 0, -0.005], [0.04, 0, 0.08]]] * 4)
    c = Line3D(np.array([[0.04, 0, 0], [0.04, 0, 0.08]]), np.array([0, 0, 1.0]),
               generators=g.copy())
    out = clip_to_support([a, below, c], up)
    assert out == [a, c]
    np.testing.assert_allclose(a.endpoints, [[0, 0, 0], [0, 0, 0.03]], atol=1e-12)
    np.testing.assert_allclose(c.generators[:, 0], [[0.04, 0, 0]] * 4, atol=1e-12)


def test_missing_background_is_a_warning_not_a_crash(run, tmp_path):
    import shutil

    d = tmp_path / "nobg"
    shutil.copytree(run, d)
    shutil.rmtree(d / "background")
    res = perceive(d)
    assert res.hull is None and any("no silhouettes" in w for w in res.warnings)
    assert res.patches is not None  # faces without the hull checks, nothing closed
    assert res.patches.seen.all()


def test_images_without_lines_give_an_empty_result_and_warnings(run, tmp_path):
    # every frame and plate a flat grey: no segment anywhere, no silhouette, no object
    import shutil

    import cv2

    d = tmp_path / "blank"
    shutil.copytree(run, d)
    for png in list((d / "frames").glob("*.png")) + list((d / "background").glob("*.png")):
        cv2.imwrite(str(png), np.full((480, 640, 3), 128, np.uint8))
    res = perceive(d)
    assert res.lines == [] and all(len(s) == 0 for s in res.segments)
    assert sum("no line segments" in w for w in res.warnings) == 24
    assert any("no object seen" in w for w in res.warnings)
    assert len(res.patches) == 0 and res.patches.faces == []


def test_matching_more_neighbours_and_its_validation(run):
    res = perceive(run, neighbours=2)
    assert (0, 2) in res.matches and (0, 1) in res.matches and len(res.lines) >= 20
    with pytest.raises(ValueError, match="neighbours must be"):
        perceive(run, neighbours=0)
