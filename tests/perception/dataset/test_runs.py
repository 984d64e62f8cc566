"""perception.dataset.runs: camera models, poses, the run directory and NeRF transforms."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import mutated_json, survives

from graspsense.perception.dataset.runs import (
    OPENGL_FROM_OPENCV,
    CameraModel,
    Frame,
    RunManifest,
    RunWriter,
    check_pose,
    read_frames,
    read_ground_truth,
    read_manifest,
    read_transforms,
)


def _pose(k):
    a = 0.3 * k
    X = np.eye(4)
    X[:3, :3] = [[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]
    X[:3, 3] = [0.1 * k, -0.2, 0.3]
    return X


def _write_run(path, n=3, rng=None):
    rng = rng or np.random.default_rng(0)
    cam = CameraModel.from_fov(50, 32, 24)
    imgs = [rng.integers(0, 255, (24, 32, 3), dtype=np.uint8) for _ in range(n)]
    with RunWriter(path) as w:
        for k in range(n):
            w.add_frame(cam, Frame(k, imgs[k], _pose(k), 0.5 * k),
                        depth=rng.random((24, 32)), mask=rng.random((24, 32)) > 0.5)
        tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float)
        w.write_ground_truth(tri, _pose(1))
        w.write_manifest(RunManifest("cube", 7, {"views": n}))
    return cam, imgs


def test_check_pose():
    assert check_pose(np.eye(4)).shape == (4, 4)
    with pytest.raises(ValueError, match=r"expected an array of shape \(4, 4\)"):
        check_pose(np.eye(3))
    with pytest.raises(ValueError, match="non-finite"):
        check_pose(np.full((4, 4), np.nan))
    bad = np.eye(4)
    bad[0, 0] = 2
    with pytest.raises(ValueError, match="not rigid"):
        check_pose(bad)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="not rigid"):
        check_pose(mirror)
    last = np.eye(4)
    last[3, 0] = 1
    with pytest.raises(ValueError, match="last row"):
        check_pose(last)


def test_camera_model():
    cam = CameraModel.from_fov(90, 200, 100)
    # vertical fov 90 degrees: f = (H/2) / tan(45) = 50
    np.testing.assert_allclose(cam.K, [[50, 0, 100], [0, 50, 50], [0, 0, 1]])
    np.testing.assert_allclose(cam.project(np.array([[1.0, -0.5, 2.0]])), [[125, 37.5]])
    with pytest.raises(ValueError, match="field of view"):
        CameraModel.from_fov(180, 10, 10)
    with pytest.raises(ValueError, match="positive focal"):
        CameraModel(np.zeros((3, 3)), 10, 10)


def test_round_trip_is_lossless(tmp_path):
    cam, imgs = _write_run(tmp_path / "run")
    cam2, frames = read_frames(tmp_path / "run")
    np.testing.assert_array_equal(cam2.K, cam.K)
    for k, f in enumerate(frames):
        np.testing.assert_array_equal(f.image, imgs[k])
        np.testing.assert_array_equal(f.X_WC, _pose(k))
        assert f.t == 0.5 * k
    gt = read_ground_truth(tmp_path / "run")
    np.testing.assert_array_equal(gt["X_WO"], _pose(1))
    assert gt["triangles"].shape == (1, 3, 3) and gt["depth"](2).dtype == np.float32
    assert gt["mask"](0).dtype == bool
    m = read_manifest(tmp_path / "run")
    assert (m.object, m.seed, m.config) == ("cube", 7, {"views": 3})
    assert not list(tmp_path.glob(".*"))


def test_nerf_transforms_round_trip_and_foreign_files(tmp_path):
    cam, imgs = _write_run(tmp_path / "run")
    cam2, frames = read_transforms(tmp_path / "run" / "transforms.json")
    np.testing.assert_allclose(cam2.K, cam.K)
    for k, f in enumerate(frames):
        np.testing.assert_allclose(f.X_WC, _pose(k), atol=1e-12)
        np.testing.assert_array_equal(f.image, imgs[k])
    # a Blender-style file: camera_angle_x only, file paths without extension
    (tmp_path / "nerf" / "train").mkdir(parents=True)
    import cv2

    cv2.imwrite(str(tmp_path / "nerf" / "train" / "r_0.png"), imgs[0])
    X_gl = _pose(2) @ OPENGL_FROM_OPENCV
    (tmp_path / "nerf" / "transforms_train.json").write_text(json.dumps({
        "camera_angle_x": 2 * np.arctan(16 / cam.K[0, 0]),
        "frames": [{"file_path": "./train/r_0", "transform_matrix": X_gl.tolist()}]}))
    cam3, fr = read_transforms(tmp_path / "nerf" / "transforms_train.json")
    assert (cam3.width, cam3.height) == (32, 24)
    np.testing.assert_allclose(cam3.K[0, 0], cam.K[0, 0])
    np.testing.assert_allclose(fr[0].X_WC, _pose(2), atol=1e-12)


def test_interrupted_writer_leaves_nothing(tmp_path):
    _write_run(tmp_path / "run")
    before = sorted(p.name for p in (tmp_path / "run").rglob("*"))
    with pytest.raises(RuntimeError), RunWriter(tmp_path / "run", force=True) as w:
        w.add_frame(CameraModel.from_fov(50, 32, 24),
                    Frame(0, np.zeros((24, 32, 3), np.uint8), np.eye(4)))
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in (tmp_path / "run").rglob("*")) == before
    assert not list(tmp_path.glob(".*"))


def test_reader_errors_name_file_and_field(tmp_path):
    _write_run(tmp_path / "run")
    fj = tmp_path / "run" / "frames.json"
    d = json.loads(fj.read_text())
    fj.write_text(json.dumps({**d, "format": "graspsense.frames/9"}))
    with pytest.raises(ValueError, match="unknown format version"):
        read_frames(tmp_path / "run")
    bad = json.loads(json.dumps(d))
    bad["frames"][1]["X_WC"][0][0] = 3.0
    fj.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"frames\[1\].X_WC: rotation is not rigid"):
        read_frames(tmp_path / "run")
    bad = json.loads(json.dumps(d))
    bad["frames"][0]["X_WC"][0][3] = float("nan")
    fj.write_text(json.dumps(bad).replace("NaN", "NaN"))
    with pytest.raises(ValueError, match="non-finite"):
        read_frames(tmp_path / "run")
    bad = json.loads(json.dumps(d))
    del bad["K"]
    fj.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="missing field 'K'"):
        read_frames(tmp_path / "run")
    fj.write_text(json.dumps({**d, "width": 64}))
    with pytest.raises(ValueError, match="inconsistent intrinsics"):
        read_frames(tmp_path / "run")
    fj.write_text(json.dumps(d))
    (tmp_path / "run" / "frames" / "0001.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="corrupt or unreadable image"):
        read_frames(tmp_path / "run")
    (tmp_path / "run" / "frames" / "0002.png").unlink()
    with pytest.raises(ValueError, match=r"frames\[1\]: corrupt|missing image"):
        read_frames(tmp_path / "run")
    with pytest.raises(ValueError, match="missing file"):
        read_frames(tmp_path / "nothing")
    (tmp_path / "run" / "run.json").write_text('{"format": "x"}')
    with pytest.raises(ValueError, match="unknown format version"):
        read_manifest(tmp_path / "run")


def test_writer_validation(tmp_path):
    cam = CameraModel.from_fov(50, 32, 24)
    with pytest.raises(ValueError, match=r"image must be \(24, 32, 3\) uint8"), \
            RunWriter(tmp_path / "r") as w:
        w.add_frame(cam, Frame(0, np.zeros((24, 32), np.uint8), np.eye(4)))
    with pytest.raises(ValueError, match="share one camera model"), RunWriter(tmp_path / "r") as w:
        w.add_frame(cam, Frame(0, np.zeros((24, 32, 3), np.uint8), np.eye(4)))
        w.add_frame(CameraModel.from_fov(40, 32, 24),
                    Frame(1, np.zeros((24, 32, 3), np.uint8), np.eye(4)))
    assert not (tmp_path / "r").exists()


def test_writer_replaces_a_run_only_with_force_and_keeps_the_old_one(tmp_path):
    """A second render into the same folder is refused; with force the new run is in
    place and the old one kept beside it as run.prev (the next one replaced as run.prev2:
    the first free name, so nothing kept is ever overwritten)."""
    cam = CameraModel.from_fov(50, 32, 24)
    final = tmp_path / "run"

    def write(k, force=False):
        with RunWriter(final, force=force) as w:
            w.add_frame(cam, Frame(k, np.full((24, 32, 3), k, np.uint8), np.eye(4)))

    write(1)
    with pytest.raises(ValueError, match="holds an earlier render output; give --force"):
        write(2)
    write(2, force=True)
    write(3, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.prev", "run.prev2"]
    assert [read_frames(d)[1][0].index for d in (final, tmp_path / "run.prev",
                                                  tmp_path / "run.prev2")] == [3, 1, 2]


def test_writer_refuses_a_folder_of_other_files(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.txt").write_text("years of work")
    with pytest.raises(ValueError, match="folder with other files in it"), \
            RunWriter(tmp_path / "mine"):
        pass
    assert (tmp_path / "mine" / "thesis.txt").read_text() == "years of work"


def test_every_manifest_version_read_and_an_unknown_one_named(tmp_path):
    """The current manifest, the closed loop's older spelling and a render's first
    version are read (the older ones with the kind they stood for); others are refused
    with the version found and the versions read."""
    import json

    from graspsense.perception.dataset.runs import (
        RUN_FORMAT,
        RunManifest,
        read_manifest,
        read_pose,
        write_manifest,
    )

    run = tmp_path / "r"
    write_manifest(run, RunManifest("cube", 3, {"agent": {}}, kind="explore"))
    m = read_manifest(run)
    assert (m.format, m.kind, m.seed) == (RUN_FORMAT, "explore", 3)
    for fmt, kind in (("graspsense-run-2", "explore"), ("graspsense.run/1", "render")):
        (run / "run.json").write_text(json.dumps({"format": fmt, "object": "cube", "seed": 1}))
        assert read_manifest(run).kind == kind
    (run / "run.json").write_text(json.dumps({"format": "graspsense.run/7", "object": "c",
                                              "seed": 0}))
    with pytest.raises(ValueError, match=r"format 'graspsense.run/7' is not one .*"
                                         r"'graspsense.run/2'"):
        read_manifest(run)
    (run / "run.json").write_text(json.dumps({"format": RUN_FORMAT, "kind": "draw",
                                              "object": "c", "seed": 0}))
    with pytest.raises(ValueError, match="field 'kind' must be"):
        read_manifest(run)
    (run / "run.json").write_text(json.dumps({"format": RUN_FORMAT, "object": "c",
                                              "seed": 0}))
    with pytest.raises(ValueError, match="missing field 'kind'"):
        read_manifest(run)
    (run / "run.json").write_text(json.dumps({"format": RUN_FORMAT, "kind": "render",
                                              "object": "c", "seed": "x"}))
    with pytest.raises(ValueError, match="field 'seed' must be a whole number"):
        read_manifest(run)
    (run / "run.json").write_text(json.dumps({"format": RUN_FORMAT, "kind": "render",
                                              "object": "c", "seed": 0, "config": [1]}))
    with pytest.raises(ValueError, match="field 'config' must be a JSON object"):
        read_manifest(run)
    (run / "ground_truth").mkdir()
    (run / "ground_truth" / "pose.json").write_text("{}")
    with pytest.raises(ValueError, match="pose.json: missing field 'X_WO'"):
        read_pose(run)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("small") / "run"
    _write_run(d)
    return d


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_frames_and_transforms_give_frames_or_one_valueerror(small_run, data):
    """Fuzzing: frames.json and transforms.json truncated, retyped (paths out of the run
    among them), deepened, made huge: read, or refused with ValueError, in bounded time
    and memory."""
    import shutil

    name = data.draw(st.sampled_from(["frames.json", "transforms.json"]))
    valid = json.loads((small_run / name).read_text())
    raw = data.draw(mutated_json(valid))
    run = small_run.parent / "mutated"
    shutil.rmtree(run, ignore_errors=True)
    shutil.copytree(small_run, run)
    read = (lambda p: read_frames(p.parent)) if name == "frames.json" else read_transforms
    survives(read, run / name, raw)


@pytest.mark.parametrize("K", [
    [[1e308, 0, 16], [0, 50, 12], [0, 0, 1]], [[50, 0, 16], [1, 50, 12], [0, 0, 1]],
    [[50, 0, 16], [0, 50, 12], [0, 0, 2]], [[-50, 0, 16], [0, 50, 12], [0, 0, 1]],
    [[50, 0, 1e9], [0, 50, 12], [0, 0, 1]]])
def test_intrinsics_must_be_a_pinhole_camera(small_run, tmp_path, K):
    """Found by fuzzing: a K of 1e308 was read and perceived."""
    import shutil

    run = tmp_path / "r"
    shutil.copytree(small_run, run)
    d = json.loads((run / "frames.json").read_text())
    d["K"] = K
    (run / "frames.json").write_text(json.dumps(d))
    with pytest.raises(ValueError, match="field 'K': expected pinhole intrinsics"):
        read_frames(run)
