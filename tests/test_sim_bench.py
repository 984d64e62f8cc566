"""sim.sim_bench: the workcell benchmark's bookkeeping (no timing is asserted)."""

from sim.sim_bench import bench_sim


def test_bench_sim_reports_both_sizes_and_modes():
    out = bench_sim()
    assert [r["size"] for r in out["render"]] == [[320, 240], [640, 480]]
    assert {r["mode"] for r in out["probe"]} == {"ray", "contact"}
    for r in out["probe"]:
        assert 0 < r["hits"] <= r["probes"] and r["probes_per_s"] > 0
    assert out["trial"]["held"] and out["trial"]["s_per_trial"] > 0
