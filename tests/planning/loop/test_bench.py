"""planning.loop.bench: policies side by side (a tiny catalogue here; the full one in
`graspsense bench loop`)."""

import numpy as np
import pytest
from support import FAST_SETTINGS

from graspsense.planning.loop.bench import ANCHOR, bench_loop, bench_touch, touch_curves

pytestmark = pytest.mark.slow


def test_bench_loop_compares_the_policies_on_the_same_runs(tmp_path):
    # the comparison's bookkeeping, on the fast settings (the runs' quality is
    # tests/planning/loop/test_explore.py's)
    r = bench_loop(seeds=1, workers=2, out=tmp_path, objects=("box:0.1,0.06,0.04",),
                   policies=("task", "random"), settings=dict(FAST_SETTINGS, touches=2))
    assert {x["policy"] for x in r["rows"]} == {"task", "random"}
    for p in ("task", "random"):
        rows = [x for x in r["rows"] if x["policy"] == p]
        want = np.median([x["touches_to_hold"] if x["held"] else np.inf for x in rows])
        assert r["by_policy"][p]["median_touches_to_hold"] == want
    c = r["comparison"]["task_vs_random"]
    a, b = c["median_touches_to_hold"]
    assert c["fewer_touches"] == (a < b)
    assert r["median_wall_s"] > 0


def _row(policy, curve, near=(2e-3, 1e-3), status="done"):
    return {"policy": policy, "status": status, "chamfer_by_probe_m": curve,
            "near_chamfer_before_m": near[0], "near_chamfer_after_m": near[1]}


def test_touch_curves_are_medians_of_the_ratio_to_vision():
    # by hand: run A 2.0 -> 1.0 -> 0.5 mm (50, 25), run B 4.0 -> 3.0 mm (75, one probe
    # only), run C 1.0 -> 1.5 mm (150, 150): k = 1 median of 50, 75, 150 = 75; k = 2 of
    # 25, 150 = 87.5 (B never got there); failed runs and runs without a curve don't count
    rows = [_row("task", [2e-3, 1e-3, 5e-4]), _row("task", [4e-3, 3e-3]),
            _row("task", [1e-3, 1.5e-3, 1.5e-3]), _row("task", [1e-3, 1e-4], status="failed"),
            _row("task", None), _row("even", [1e-3, 1e-3])]
    c = touch_curves(rows, k_max=3)
    assert c["task"]["runs"] == 3 and c["task"]["runs_reaching"] == {1: 3, 2: 2, 3: 0}
    assert c["task"]["ratio_x100"] == {1: pytest.approx(75.0), 2: pytest.approx(87.5),
                                       3: None}
    assert c["even"]["ratio_x100"][1] == pytest.approx(100.0)


def test_bench_touch_spends_the_budget_for_the_curve_and_not_for_the_hold(tmp_path):
    settings = dict(FAST_SETTINGS, touches=2)
    r = bench_touch(("cube",), seeds=1, workers=2, out=tmp_path, policies=("task", "random"),
                    settings=settings)
    assert r["anchor"] == ANCHOR and set(r["by_policy"]) == {"task", "random"}
    curve, hold = r["rows"]["curve"], r["rows"]["hold"]
    # every curve run spent its whole budget; its curve is vision's and one per probe
    assert all(x["touches_used"] == 2 and len(x["chamfer_by_probe_m"]) == 3 for x in curve)
    assert all(x["touches_used"] <= 2 for x in hold)
    for p in ("task", "random"):
        b = r["by_policy"][p]
        c = next(x["chamfer_by_probe_m"] for x in curve if x["policy"] == p)
        assert b["ratio_x100"][2] == pytest.approx(100 * c[2] / c[0])
        h = next(x for x in hold if x["policy"] == p)
        assert b["near_ratio_x100"] == pytest.approx(
            100 * h["near_chamfer_after_m"] / h["near_chamfer_before_m"])
    cmp = r["comparison"]["task_vs_random"]
    a, b = cmp["near_ratio_x100"]
    assert cmp["lower_near_ratio"] == (a < b)
    assert (tmp_path / "curve" / "summary.csv").is_file()
    assert (tmp_path / "hold" / "summary.csv").is_file()
