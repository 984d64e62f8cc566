"""perception.perception_bench: bookkeeping (no timing asserted)."""

import pytest

from perception.perception_bench import bench_perception


def test_bench_on_one_small_run():
    from sim.record import render_run

    def render(obj, d, views, size):
        render_run(obj, d, views=views, size=size, seed=0)

    out = bench_perception(objects=("cube",), views=8, size=(320, 240), render=render)
    (row,) = out["objects"]
    assert row["frames"] == 8 and row["perception_lines"]["lines"] > 0
    assert row["visual_hull"]["chamfer_m"] > 0 and row["tsdf_ground_truth_depth"]["time_s"] > 0
    assert out["perceive_s_median"] == row["perceive_s"]


def test_bench_needs_a_renderer():
    with pytest.raises(ValueError, match="render"):
        bench_perception(objects=("cube",))
