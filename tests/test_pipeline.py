"""perception.pipeline: the built stages end to end on a rendered run."""

import numpy as np
import pytest

from perception.pipeline import classify, perceive
from sim.record import render_run


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("p") / "run"
    render_run("lshape", d, views=24, size=(640, 480), seed=0)
    return d


def test_perceive_reads_no_ground_truth_and_finds_the_creases(run, monkeypatch):
    import perception.runs as runs

    def forbidden(*a, **k):
        raise AssertionError("perception read the ground truth")

    monkeypatch.setattr(runs, "read_ground_truth", forbidden)
    res = perceive(run)
    assert len(res.frames) == 24 and len(res.lines) >= 20
    assert res.hull is not None and len(res.hull_points) > 1000
    assert set(res.timings) >= {"lines_s_per_frame", "matching_s", "lines3d_s",
                                "silhouettes_s", "total_s"}
    fixed = [L for L in res.lines if L.label == "fixed"]
    assert len(fixed) >= 0.6 * len(res.lines)


def test_classification_rule():
    from perception.lines3d import Line3D

    a = Line3D(np.zeros((2, 3)), np.array([1.0, 0, 0]), spread=1e-4, plane_residual=1e-5)
    b = Line3D(np.zeros((2, 3)), np.array([1.0, 0, 0]), spread=0.01, plane_residual=1e-5)
    classify([a, b])
    assert (a.label, b.label) == ("fixed", "extremal")


def test_missing_background_is_a_warning_not_a_crash(run, tmp_path):
    import shutil

    d = tmp_path / "nobg"
    shutil.copytree(run, d)
    shutil.rmtree(d / "background")
    res = perceive(d)
    assert res.hull is None and any("no silhouettes" in w for w in res.warnings)
