"""sim.bench: the workcell benchmark's bookkeeping (no timing is asserted)."""

from graspsense.sim.bench import bench_sim


def test_bench_sim_reports_both_sizes_and_modes():
    out = bench_sim(discrimination=False)  # the grasp set runs in test_trial.py's style
    assert [r["size"] for r in out["render"]] == [[320, 240], [640, 480]]
    assert {r["mode"] for r in out["probe"]} == {"ray", "contact"}
    for r in out["probe"]:
        assert 0 < r["hits"] <= r["probes"] and r["probes_per_s"] > 0
    assert out["trial"]["held"] and out["trial"]["s_per_trial"] > 0


def test_hand_grasp_set_is_well_formed():
    import numpy as np

    from graspsense.sim.bench import HAND_GRASPS

    for _obj, kind, p, n in HAND_GRASPS:
        assert kind in ("good", "bad") and p.shape == (3, 3) and n.shape == (3, 3)
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
        # inward normals point toward the object's axis (for these convex objects)
        assert np.all(np.einsum("ij,ij->i", n[:, :2], p[:, :2]) <= 1e-12)
