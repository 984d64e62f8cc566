"""perception.evaluation: creases, line metrics and surface metrics on known geometry."""

import numpy as np
import pytest

from modeling.meshes import box_mesh, sample_surface
from perception.evaluation import line_metrics, surface_metrics, true_creases, tsdf_points
from perception.lines3d import Line3D


def test_a_box_has_twelve_creases():
    c = true_creases(box_mesh((0.1, 0.06, 0.04)))
    # each box edge may be split at a face diagonal's end: 12 edges, total length 4 (a+b+c)
    length = np.linalg.norm(c[:, 1] - c[:, 0], axis=1).sum()
    assert length == pytest.approx(4 * (0.1 + 0.06 + 0.04))


def test_line_metrics_on_perfect_and_wrong_lines():
    tris = box_mesh((0.1, 0.06, 0.04))
    creases = true_creases(tris)
    perfect = [Line3D(e, (e[1] - e[0]) / np.linalg.norm(e[1] - e[0]), label="fixed")
               for e in creases]
    m = line_metrics(perfect, tris)
    assert m["precision"] == 1.0 and m["recall"] == 1.0 and m["classification_accuracy"] == 1.0
    off = [Line3D(np.array([[0, 0, 0.2], [0.05, 0, 0.2]]), np.array([1.0, 0, 0]),
                  label="fixed")]
    m = line_metrics(off, tris)
    assert m["precision"] == 0.0 and m["recall"] == 0.0 and m["classification_accuracy"] == 0.0
    assert line_metrics([], tris)["lines"] == 0


def test_surface_metrics():
    tris = box_mesh((0.1, 0.06, 0.04))
    pts = sample_surface(tris, 20000, np.random.default_rng(3))
    m = surface_metrics(pts, tris)
    # two independent samplings of the same surface, ~1 mm apart on average
    assert m["chamfer_m"] < 2e-3 and m["fscore_1pct"] > 0.95 and m["fscore_2pct"] > 0.99
    far = surface_metrics(pts + [0, 0, 0.05], tris)
    assert far["chamfer_m"] > 0.02 and far["fscore_1pct"] < 0.5


def test_tsdf_baseline_recovers_a_rendered_box(tmp_path):
    from perception.runs import read_frames, read_ground_truth
    from sim.record import render_run

    render_run("box:0.1,0.06,0.04", tmp_path / "r", views=12, size=(320, 240), seed=0)
    cam, frames = read_frames(tmp_path / "r")
    gt = read_ground_truth(tmp_path / "r")
    depths = [np.where(gt["mask"](f.index), gt["depth"](f.index), 0.0) for f in frames]
    pts = tsdf_points(cam.K, cam.width, cam.height, [f.X_WC for f in frames], depths)
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    m = surface_metrics(pts, tris)
    assert len(pts) > 1000 and m["fscore_2pct"] > 0.8
