"""perception.figures: the perception figures are real PNGs."""

import numpy as np

from graspsense.perception.figures import lines3d_figure, lines_figure, matches_figure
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
              lines3d_figure([], None, tmp_path / "d.png")):
        assert p.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*"))

