"""perception.bench: bookkeeping (no timing asserted)."""

import pytest

from graspsense.perception.bench import bench_perception


def test_bench_on_one_small_run():
    from graspsense.sim.record import render_run

    def render(obj, d, views, size, markings):
        render_run(obj, d, views=views, size=size, seed=0, markings=markings)

    out = bench_perception(objects=(("cube", False),), views=8, size=(320, 240),
                           render=render)
    (row,) = out["objects"]
    assert row["frames"] == 8 and row["perception_lines"]["lines"] > 0
    assert row["visual_hull"]["chamfer_m"] > 0 and row["tsdf_ground_truth_depth"]["time_s"] > 0
    assert row["patches"]["faces"] >= 1 and row["edges"]["edges"] == 12
    assert set(row["stages"]) >= {"lines_s_per_frame", "matching_s", "lines3d_s",
                                  "silhouettes_s", "patches_s", "total_s"}
    assert row["stages_per_frame_s"]["patches"] == pytest.approx(row["stages"]["patches_s"] / 8)
    assert out["perceive_s_median"] == row["perceive_s"] == out["perceive_s_max"]


def test_bench_needs_a_renderer():
    with pytest.raises(ValueError, match="render"):
        bench_perception(objects=("cube",))
