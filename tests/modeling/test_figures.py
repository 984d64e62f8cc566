"""modeling.figures: the 3-D model figures are real PNGs."""

from graspsense.modeling.figures import diagram_figure, spectrum_figure
from graspsense.modeling.fixtures import object_mesh, vision_like_model
from graspsense.modeling.spatial.refine import build_force_model3d


def test_figures(tmp_path):
    truth = object_mesh("lshape")
    m = vision_like_model(truth)
    fm = build_force_model3d(m, "prism", (32, 16), (4, 4))
    for f in (diagram_figure(fm, tmp_path / "d.png"), spectrum_figure(fm, tmp_path / "s.png")):
        data = f.read_bytes()
        assert data[:4] == b"\x89PNG" and len(data) > 5000
    assert not list(tmp_path.glob(".*"))
