"""perception.figures: the perception figures are real PNGs."""

import numpy as np
from graspsense.perception.faces import PatchMesh
from graspsense.perception.figures import (
    lines3d_figure,
    lines_figure,
    matches_figure,
    patches_figure,
)
from graspsense.perception.lines.lines3d import Line3D
from graspsense.perception.lines.segments import Segments


def test_figures(tmp_path):
    img = np.full((60, 80, 3), 200, np.uint8)
    s = Segments(np.array([[10.0, 10], [20, 40]]), np.array([[50.0, 12], [60, 45]]),
                 np.array([200.0, 190]), np.array([50.0, 40]))
    F = np.array([[0, 0, 0.001], [0, 0, -0.01], [-0.001, 0.01, 0.0]])
    line = Line3D(np.array([[0, 0, 0], [0.05, 0, 0]]), np.array([1.0, 0, 0]), label="fixed")
    for p in (lines_figure(img, s, tmp_path / "a.png"),
              matches_figure(img, img, s, s, np.array([[0, 0], [1, 1]]), F, tmp_path / "b.png"),
              lines3d_figure([line], np.zeros((10, 3)), tmp_path / "c.png",
                             np.array([[[0, 0, 0], [0, 0.05, 0]]])),
              patches_figure(_patches(), tmp_path / "d.png", _patches().triangles),
              patches_figure(PatchMesh(np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0),
                                       np.zeros(0, bool), np.zeros(0, np.int8)),
                             tmp_path / "e.png")):
        assert p.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*"))


def _patches():
    t = np.array([[[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]],
                  [[0, 0, 0], [0, 0.05, 0], [0, 0, 0.05]]], dtype=float)
    n = np.array([[0, 0, -1.0], [-1.0, 0, 0]])
    return PatchMesh(t, n, np.array([5e-4, 1e-2]), np.array([True, False]),
                     np.array([0, 2], np.int8))
