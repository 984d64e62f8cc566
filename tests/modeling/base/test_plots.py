"""modeling.base.plots: the atomic PNG save and the one patch-model figure."""

import numpy as np
import pytest

from graspsense.modeling.base.plots import equal_axes_3d, patches_figure, pyplot, save_png

T = np.array([[[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]],
              [[0, 0, 0], [0, 0.05, 0], [0, 0, 0.05]]], dtype=float)


def test_patch_figures_are_pngs_and_leave_no_temporary(tmp_path):
    made = [patches_figure(T, [5e-4, 1e-2], tmp_path / "a.png", seen=[True, False],
                           truth=T, truth_beside=True),
            patches_figure(T, [5e-4, 1e-2], tmp_path / "b.png", truth=T,
                           points=np.zeros((2, 3))),
            patches_figure(np.zeros((0, 3, 3)), np.zeros(0), tmp_path / "c.png")]
    for p in made:
        assert p.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*"))


def test_a_failed_save_keeps_what_was_there(tmp_path):
    target = tmp_path / "keep.png"
    target.write_bytes(b"old")
    fig = pyplot().figure()
    with pytest.raises(ValueError):
        save_png(fig, target, dpi=-1)
    assert target.read_bytes() == b"old" and not list(tmp_path.glob(".*"))


def test_equal_axes_are_a_cube():
    ax = pyplot().figure().add_subplot(projection="3d")
    equal_axes_3d(ax, np.array([[0, 0, 0], [0.1, 0.02, 0.04]]))
    spans = [np.ptp(f()) for f in (ax.get_xlim, ax.get_ylim, ax.get_zlim)]
    assert spans == pytest.approx([0.1, 0.1, 0.1])
