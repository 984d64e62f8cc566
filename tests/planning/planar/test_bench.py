"""planning.planar.bench: the side-by-side benchmark's bookkeeping (no timing is asserted)."""

import numpy as np
import pytest

from graspsense.planning.planar.bench import bench_planar


@pytest.mark.slow
def test_bench_runs_both_methods_on_the_same_starts():
    out = bench_planar(seeds=2, time_limit=20.0,
                       configs=(("square", "friction", 3, "hypercube"),))
    assert out["benchmark"] == "planar" and len(out["runs"]) == 2
    for row in out["runs"]:
        assert row["behaviours"]["goal"] and row["astar"]["goal"]
        assert row["ratio"] == pytest.approx(row["astar"]["time_s"] / row["behaviours"]["time_s"])
        assert row["behaviours"]["residual2"] == 0.0 and row["astar"]["residual2"] == 0.0
    ov = out["overall"]
    tb = [r["behaviours"]["time_s"] for r in out["runs"]]
    assert ov["behaviours_median_time_s"] == pytest.approx(float(np.median(tb)))
    # the two runs started from different seeded grasps
    assert out["runs"][0]["init"] != out["runs"][1]["init"]
    thr = out["series_throughput"]
    assert thr["series_evals_per_s"] > 0 and thr["exact_evals_per_s"] > 0


def test_bench_rejects_no_seeds():
    with pytest.raises(ValueError, match="seeds must be >= 1"):
        bench_planar(seeds=0)


def test_bench_rejects_no_repeats():
    with pytest.raises(ValueError, match="repeats must be >= 1"):
        bench_planar(seeds=1, repeats=0)


@pytest.mark.slow
def test_random_polygons_beside_the_named_shapes():
    """Two seeded random polygons, one start each, 3 contacts with friction: their rows,
    and a summary of their own (with the share of runs that restarted)."""
    out = bench_planar(seeds=1, time_limit=5.0, repeats=1, configs=(), polygons=2,
                       polygon_contacts=(("friction", 3),))
    assert [r["shape"] for r in out["runs"]] == ["randpoly:0", "randpoly:1"]
    assert out["overall"] is None and out["polygons"] == 2
    summ = out["random_polygons"]["random polygons, friction x3"]
    assert summ["runs"] == 2 and 0.0 <= summ["restart_rate"] <= 1.0
    assert summ["restart_rate"] == np.mean([r["behaviours"]["restarts"] > 0
                                            for r in out["runs"]])
    for key, field in (("relocation_rate", "relocations"), ("slide_rate", "slides")):
        assert summ[key] == np.mean([r["behaviours"][field] > 0 for r in out["runs"]])


def test_random_polygons_from_a_later_seed():
    # first_polygon=7, polygons=1: the one row is randpoly:7, and the output says so
    out = bench_planar(seeds=1, time_limit=1.0, repeats=1, configs=(), polygons=1,
                       first_polygon=7, polygon_contacts=(("friction", 3),))
    assert [r["shape"] for r in out["runs"]] == ["randpoly:7"]
    assert out["first_polygon"] == 7


def test_bench_rejects_bad_polygon_counts():
    with pytest.raises(ValueError, match="polygons must be a whole number >= 0"):
        bench_planar(seeds=1, polygons=-1)
    with pytest.raises(ValueError, match="first_polygon must be a whole number >= 0"):
        bench_planar(seeds=1, polygons=1, first_polygon=-2)
