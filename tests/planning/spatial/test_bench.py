"""planning.spatial.bench: the 3-D grasp benchmark's bookkeeping (no timing is asserted)."""

import pytest

from graspsense.planning.spatial.bench import bench_grasp, summary


def _surface(obj):
    from graspsense.sim.objects import make_object

    spec = make_object(obj)
    return spec.triangles, spec.param


@pytest.mark.slow
def test_one_object_one_seed_with_the_real_trial():
    from graspsense.sim.trial import UnreachableGrasp, run_trial

    calls = []

    def trial(obj, p, n, palm):
        calls.append(obj)
        try:
            return run_trial(obj, p, n, palm=palm).held
        except UnreachableGrasp:
            return False

    out = bench_grasp(objects=("cube",), seeds=1, surface=_surface, trial=trial, samples=40,
                      astar_time_limit=10)
    (row,) = out["runs"]
    assert set(row["planning"]) == {"behaviours", "astar", "sampling"}
    assert row["planning"]["behaviours"]["goal"]
    sent = sum(v["reachable"] for v in row["physics"].values())
    assert len(calls) == sent  # only reachable grasps are executed
    ov = out["overall"]
    assert 0 <= ov["behaviours"]["success_rate"] <= 1 and ov["runs"] == 1


def test_planning_only_and_validation():
    out = bench_grasp(objects=("cube",), seeds=1, surface=_surface, samples=20)
    assert "physics" not in out["runs"][0] and "success_rate" not in out["overall"]["astar"]
    with pytest.raises(ValueError, match="surface"):
        bench_grasp(objects=("cube",))
    with pytest.raises(ValueError, match="seeds must be >= 1"):
        bench_grasp(objects=("cube",), seeds=0, surface=_surface)
    with pytest.raises(ValueError, match="uniform or clustered"):
        bench_grasp(objects=("cube",), seeds=1, surface=_surface, starts="ring")
    c = bench_grasp(objects=("cube",), seeds=1, surface=_surface, samples=10,
                    starts="clustered")
    a = c["runs"][0]["planning"]["astar"]
    assert c["starts"] == "clustered" and 0 < a["setup_s"] <= a["time_s"]
    assert 0 < c["overall"]["astar"]["median_setup_share"] <= 1


def _row(b, a, s=(True, 0.01), eps=(0.05, 0.02, 0.09), setup=None):
    # one benchmark row: (goal, time) per method, and A*'s set-up time if given
    names = ("behaviours", "astar", "sampling")
    row = {"planning": {m: {"goal": g, "time_s": t, "epsilon": e}
                        for m, (g, t), e in zip(names, (b, a, s), eps, strict=True)}}
    if setup is not None:
        row["planning"]["astar"]["setup_s"] = setup
    return row


def test_summary_counts_a_run_without_a_grasp_as_slower_than_any():
    # by hand: behaviours 1, 2, 4 ms; A* 30 ms, gave up after 50 ms, gave up after 5 ms.
    # A*'s times to a first grasp are 30, inf, inf: median inf (None); the per-run
    # ratios 30, inf, inf have median inf too; with A* reaching in the last run
    # (5 ms) they are 30, inf, 1.25 (median 30) and its median time is 30 ms
    rows = [_row((True, 0.001), (True, 0.030)), _row((True, 0.002), (False, 0.050)),
            _row((True, 0.004), (False, 0.005))]
    out = summary(rows)
    assert out["astar"]["median_time_to_first_sufficient_s"] is None
    assert out["astar"]["goal_rate"] == pytest.approx(1 / 3)
    assert out["median_ratio_astar_over_behaviours"] is None
    assert out["ratio_of_medians_astar_over_behaviours"] is None
    assert out["behaviours"]["median_time_to_first_sufficient_s"] == pytest.approx(0.002)
    rows[2] = _row((True, 0.004), (True, 0.005))
    out = summary(rows)
    assert out["astar"]["median_time_to_first_sufficient_s"] == pytest.approx(0.030)
    assert out["median_ratio_astar_over_behaviours"] == pytest.approx(30.0)
    assert out["ratio_of_medians_astar_over_behaviours"] == pytest.approx(15.0)
    # a run neither reached is left out of the ratios; epsilon medians are plain
    rows.append(_row((False, 0.5), (False, 0.9)))
    out = summary(rows)
    assert out["median_ratio_astar_over_behaviours"] == pytest.approx(30.0)
    assert out["behaviours"]["median_epsilon"] == pytest.approx(0.05)
    assert "success_rate" not in out["astar"]


def test_summary_reports_how_much_of_astars_time_is_its_set_up():
    # by hand: A* 30, 50 and 5 ms, of which 6, 6 and 4 ms building the model: shares
    # 0.2, 0.12 and 0.8 (median 0.2), set-up median 6 ms; without set-up times, no figure
    rows = [_row((True, 0.001), (True, 0.030), setup=0.006),
            _row((True, 0.002), (True, 0.050), setup=0.006),
            _row((True, 0.004), (True, 0.005), setup=0.004)]
    out = summary(rows)
    assert out["astar"]["median_setup_s"] == pytest.approx(0.006)
    assert out["astar"]["median_setup_share"] == pytest.approx(0.2)
    assert "median_setup_s" not in summary([_row((True, 0.001), (True, 0.03))])["astar"]
