"""sim.record: a rendered run is complete, deterministic and readable."""

import numpy as np
import pytest

from graspsense.perception.dataset.runs import read_frames, read_ground_truth, read_manifest
from graspsense.sim.record import render_run


def test_same_seed_gives_byte_identical_frames(tmp_path):
    a = render_run("lshape", tmp_path / "a", views=3, size=(160, 120), seed=5)
    b = render_run("lshape", tmp_path / "b", views=3, size=(160, 120), seed=5)
    assert a["frames"] == b["frames"] == 3
    assert a["object_extent_m"] == pytest.approx([0.1, 0.1, 0.06])  # the L-prism's size
    for k in range(3):
        fa = (tmp_path / "a" / "frames" / f"{k:04d}.png").read_bytes()
        fb = (tmp_path / "b" / "frames" / f"{k:04d}.png").read_bytes()
        assert fa == fb
    c = render_run("lshape", tmp_path / "c", views=3, size=(160, 120), seed=6)
    assert c["frames"] == 3
    assert (tmp_path / "c" / "frames" / "0000.png").read_bytes() != \
        (tmp_path / "a" / "frames" / "0000.png").read_bytes()  # another yaw


def test_run_contents(tmp_path):
    render_run("cube", tmp_path / "r", views=4, elevations=(20, 50), size=(160, 120),
               markings=True, seed=1)
    cam, frames = read_frames(tmp_path / "r")
    assert len(frames) == 8 and (cam.width, cam.height) == (160, 120)
    gt = read_ground_truth(tmp_path / "r")
    assert gt["mask"](0).any() and np.all(gt["depth"](0) > 0)
    assert read_manifest(tmp_path / "r").config["markings"] is True
    assert (tmp_path / "r" / "figures" / "contact_sheet.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "r" / "transforms.json").exists()
    from graspsense.perception.dataset.runs import read_background

    bg = read_background(tmp_path / "r", 3)
    assert bg.shape == (120, 160, 3)
    assert not np.array_equal(bg, frames[3].image)  # the object is only in the frame


def test_camera_inside_the_object_is_refused(tmp_path):
    X = np.eye(4)
    X[:3, 3] = [0, 0, 0.03]
    with pytest.raises(ValueError, match="inside the object"):
        render_run("cube", tmp_path / "x", poses=[X])
    assert not (tmp_path / "x").exists()


def test_touches_are_recorded_and_identical_for_a_seed(tmp_path):
    from graspsense.perception.dataset.touches import read_touches

    for name in ("a", "b"):
        render_run("cube", tmp_path / name, views=2, size=(80, 60), seed=2, touches=5,
                   probe_mode="ray")
    ta = read_touches(tmp_path / "a" / "touches.jsonl")
    tb = read_touches(tmp_path / "b" / "touches.jsonl")
    assert len(ta) == 5 and sum(t.hit for t in ta) >= 3
    for x, y in zip(ta, tb, strict=True):
        assert x.hit == y.hit and (not x.hit or np.array_equal(x.point, y.point))


def test_orbit_centre_is_half_the_height_above_the_table():
    from graspsense.modeling.meshes import box_mesh
    from graspsense.sim.record import orbit_centre

    # a 4 cm tall box resting on z = 0: the orbit aims 2 cm up over the table's centre
    np.testing.assert_allclose(orbit_centre(box_mesh((0.1, 0.06, 0.04))), [0, 0, 0.02])
