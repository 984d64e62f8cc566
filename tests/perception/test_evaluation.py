"""perception.evaluation: creases, line metrics and surface metrics on known geometry."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import sample_surface
from graspsense.modeling.base.metrics import mesh_distance, object_diagonal, surface_metrics
from graspsense.modeling.meshes import box_mesh
from graspsense.perception.evaluation import (
    edge_metrics,
    line_metrics,
    near_metrics,
    recovered_edges,
    true_creases,
    true_edges,
    tsdf_points,
)
from graspsense.perception.lines.lines3d import Line3D


def test_a_box_has_twelve_creases():
    c = true_creases(box_mesh((0.1, 0.06, 0.04)))
    # each box edge may be split at a face diagonal's end: 12 edges, total length 4 (a+b+c)
    length = np.linalg.norm(c[:, 1] - c[:, 0], axis=1).sum()
    assert length == pytest.approx(4 * (0.1 + 0.06 + 0.04))


def test_line_metrics_on_perfect_and_wrong_lines():
    tris = box_mesh((0.1, 0.06, 0.04))
    creases = true_creases(tris)
    perfect = [Line3D(e, (e[1] - e[0]) / np.linalg.norm(e[1] - e[0]), label="crease")
               for e in creases]
    m = line_metrics(perfect, tris)
    assert m["precision"] == 1.0 and m["recall"] == 1.0 and m["classification_accuracy"] == 1.0
    assert m["crease_precision"] == 1.0 and m["confusion"] == {"crease": {"crease": len(creases)}}
    off = [Line3D(np.array([[0, 0, 0.2], [0.05, 0, 0.2]]), np.array([1.0, 0, 0]),
                  label="crease")]
    m = line_metrics(off, tris)
    assert m["precision"] == 0.0 and m["recall"] == 0.0 and m["classification_accuracy"] == 0.0
    assert line_metrics([], tris)["lines"] == 0
    # a line painted across the top face is a marking, on the surface but on no crease
    paint = Line3D(np.array([[-0.02, 0, 0.04], [0.02, 0, 0.04]]), np.array([1.0, 0, 0]),
                   label="marking")
    m = line_metrics([paint], tris)
    assert m["precision"] == 1.0 and m["classification_accuracy"] == 1.0
    assert m["crease_precision"] is None


def test_the_truth_label_on_a_tessellated_cylinder_is_extremal():
    from graspsense.sim.objects import make_object

    tris = make_object("cylinder").triangles  # 48 sides: 7.5 degree facet edges
    side = Line3D(np.array([[0.04, 0, 0.0], [0.04, 0, 0.08]]), np.array([0, 0, 1.0]),
                  label="extremal")
    m = line_metrics([side], tris)
    assert m["confusion"] == {"extremal": {"extremal": 1}}
    assert m["diagonal_m"] == pytest.approx(np.sqrt(0.08**2 + 0.08**2 + 0.08**2), rel=1e-2)


def test_true_edges_merge_collinear_pieces_and_edge_recovery():
    tris = box_mesh((0.1, 0.06, 0.04))
    edges = true_edges(true_creases(tris))
    assert len(edges) == 12
    assert sum(np.linalg.norm(e[1] - e[0]) for e in edges) == pytest.approx(0.8)
    # longest first (the order of the edges is not part of the contract)
    segs = np.array(sorted(edges, key=lambda e: -np.linalg.norm(e[1] - e[0])))
    assert edge_metrics(tris, segs)["edges_recovered"] == 12
    m = edge_metrics(tris, segs[1:])  # a 10 cm edge gone
    # only its ends, within tau of the neighbouring edges, count as covered
    assert m["edges_recovered"] == 11 and m["worst_edge_coverage"] < 0.1
    # half of an edge is not enough (90% of its length must be within tau)
    half = segs.copy()
    half[0, 1] = (half[0, 0] + half[0, 1]) / 2
    assert edge_metrics(tris, half)["edges_recovered"] == 11


def test_true_edges_of_a_subdivided_box_are_its_twelve():
    """Each of the box's 12 edges split into 2**4 pieces by four subdivisions: merged back
    into 12 edges of total length 0.8 m (by hand: 4 x (0.1 + 0.06 + 0.04)), at once."""
    from graspsense.modeling.meshes import subdivide

    tris = subdivide(box_mesh((0.1, 0.06, 0.04)), 4)
    creases = true_creases(tris)
    assert len(creases) == 12 * 16
    edges = true_edges(creases)
    assert len(edges) == 12
    assert sum(np.linalg.norm(e[1] - e[0]) for e in edges) == pytest.approx(0.8)
    assert true_edges(np.zeros((0, 2, 3))) == []


def test_mesh_distance_and_object_diagonal():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=float)
    d = mesh_distance(np.array([[0.2, 0.2, 0.5], [2.0, 0, 0], [0.1, 0.1, 0]]), tri)
    np.testing.assert_allclose(d, [0.5, 1.0, 0.0], atol=1e-7)  # float32 inside Open3D
    assert np.isinf(mesh_distance(np.zeros((1, 3)), np.zeros((0, 3, 3)))).all()
    box = box_mesh((0.1, 0.06, 0.04))
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert object_diagonal(box) == pytest.approx(np.sqrt(0.01 + 0.0036 + 0.0016))
    assert object_diagonal(box @ R.T) > object_diagonal(box)  # why the object frame


def test_surface_metrics():
    tris = box_mesh((0.1, 0.06, 0.04))
    pts = sample_surface(tris, 20000, np.random.default_rng(3))
    m = surface_metrics(pts, tris)
    # two independent samplings of the same surface, ~1 mm apart on average
    assert m["chamfer_m"] < 2e-3 and m["fscore_1pct"] > 0.95 and m["fscore_2pct"] > 0.99
    far = surface_metrics(pts + [0, 0, 0.05], tris)
    assert far["chamfer_m"] > 0.02 and far["fscore_1pct"] < 0.5
    # a mesh against itself: exact distances both ways, so no sampling floor
    same = surface_metrics(tris, tris)
    assert same["chamfer_m"] < 1e-7 and same["fscore_1pct"] == 1.0
    lifted = surface_metrics(tris + [0, 0, 0.001], tris)  # 1 mm off: top/bottom move
    assert 0 < lifted["chamfer_m"] < 2e-3 and lifted["accuracy_m"] <= 1e-3 + 1e-7


def test_tsdf_baseline_recovers_a_rendered_box(tmp_path):
    from graspsense.perception.dataset.runs import read_frames, read_ground_truth
    from graspsense.sim.record import render_run

    render_run("box:0.1,0.06,0.04", tmp_path / "r", views=12, size=(320, 240), seed=0)
    cam, frames = read_frames(tmp_path / "r")
    gt = read_ground_truth(tmp_path / "r")
    depths = [np.where(gt["mask"](f.index), gt["depth"](f.index), 0.0) for f in frames]
    pts = tsdf_points(cam.K, cam.width, cam.height, [f.X_WC for f in frames], depths)
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    m = surface_metrics(pts, tris)
    assert len(pts) > 1000 and m["fscore_2pct"] > 0.8


def test_recovered_edges_are_lines_and_face_boundaries():
    from graspsense.perception.faces import Face

    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    f = Face(np.array([0, 0, 1.0, 0]), sq)
    a = Line3D(np.zeros((2, 3)), np.array([1.0, 0, 0]), label="crease")
    b = Line3D(np.ones((2, 3)), np.array([1.0, 0, 0]), label="extremal")
    e = recovered_edges([a, b], [f])
    assert e.shape == (5, 2, 3)
    np.testing.assert_allclose(e[1:, 0], sq)
    np.testing.assert_allclose(e[1:, 1], np.roll(sq, -1, axis=0))
    assert recovered_edges([]).shape == (0, 2, 3)


def test_near_metrics_see_only_the_error_near_the_contacts():
    # a 6 cm cube whose +x face is reconstructed 1 mm too far out: near the middle of
    # that face (1 cm radius: no other face within reach) both the reconstruction's
    # samples and the truth's are 1 mm from the other surface, Chamfer 1 + 1 = 2 mm;
    # near the untouched -x face the reconstruction is exact
    truth = box_mesh((0.06, 0.06, 0.06))
    n = np.cross(truth[:, 1] - truth[:, 0], truth[:, 2] - truth[:, 0])
    recon = truth.copy()
    recon[n[:, 0] > 0] += [0.001, 0.0, 0.0]
    m = near_metrics(recon, truth, [[0.03, 0.0, 0.03]], radius=0.01, n=20000)
    assert m["accuracy_m"] == pytest.approx(0.001, rel=1e-6)
    assert m["completeness_m"] == pytest.approx(0.001, rel=1e-6)
    assert m["chamfer_m"] == pytest.approx(0.002, rel=1e-6)
    # (exact distances by Open3D raycasting, in float32)
    assert near_metrics(recon, truth, [[-0.03, 0.0, 0.03]], radius=0.01)["chamfer_m"] < 1e-7
    assert near_metrics(recon, truth, np.zeros((0, 3)))["chamfer_m"] == np.inf
