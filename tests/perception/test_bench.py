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
    # the fused model is evaluated beside the patches and the hull
    m = row["model"]
    assert m["triangles"] >= row["patches"]["triangles"] - m["vision_dropped"]
    assert 0 < m["fscore_2pct"] <= 1 and out["summary"]["objects"] == 1


def test_summary_by_hand():
    # two objects: model F@2% 0.9 and 0.7 against the hull's 0.8 and 0.8; Chamfer 1 mm and
    # 3 mm on a 0.1 m diagonal (1% and 3%) against 2 mm (2%): medians 0.8, 0.8, 2%, 2%;
    # the model is at least the hull on one
    from graspsense.perception.bench import _summary

    def row(f_model, ch_model, within):
        return {"model": {"fscore_2pct": f_model, "chamfer_m": ch_model, "diagonal_m": 0.1,
                          "hull_within_prism": within},
                "visual_hull": {"fscore_2pct": 0.8, "chamfer_m": 0.002, "diagonal_m": 0.1}}

    s = _summary([row(0.9, 0.001, 1.0), row(0.7, 0.003, None)])
    assert s["objects"] == 2 and s["model_at_least_hull_fscore_2pct"] == 1
    assert s["model_fscore_2pct_median"] == pytest.approx(0.8)
    assert s["model_chamfer_pct_median"] == pytest.approx(2.0)
    assert s["visual_hull_chamfer_pct_median"] == pytest.approx(2.0)
    assert s["hull_within_prism_median"] == 1.0


def test_bench_needs_a_renderer():
    with pytest.raises(ValueError, match="render"):
        bench_perception(objects=("cube",))


def test_side_by_side_by_hand():
    # two paths on two objects: nbv's F@2% 0.95 and 0.85 against fixed's 0.9 and 0.9 (at
    # least on one); its Chamfer 1 mm and 3 mm against 2 mm on a 0.1 m diagonal (1% and
    # 3% against 2%: at most on one)
    from graspsense.perception.bench import side_by_side

    def run(fs, chs):
        rows = [{"object": o, "model": {"fscore_2pct": f, "chamfer_m": c, "diagonal_m": 0.1},
                 "visual_hull": {"fscore_2pct": 0.8}}
                for o, f, c in zip("ab", fs, chs, strict=True)]
        return {"objects": rows, "summary": {"objects": 2}}

    out = side_by_side({"fixed": run([0.9, 0.9], [0.002, 0.002]),
                        "nbv": run([0.95, 0.85], [0.001, 0.003])})
    assert out["first"] == "fixed" and [r["object"] for r in out["objects"]] == ["a", "b"]
    a = out["objects"][0]
    assert a["nbv"] == {"model_fscore_2pct": 0.95, "model_chamfer_pct": pytest.approx(1.0),
                        "hull_fscore_2pct": 0.8}
    assert out["nbv_fscore_2pct_at_least_fixed"] == 1
    assert out["nbv_chamfer_at_most_fixed"] == 1
    assert out["summary"] == {"fixed": {"objects": 2}, "nbv": {"objects": 2}}
