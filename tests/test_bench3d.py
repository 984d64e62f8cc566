"""planning.bench3d: the 3-D grasp benchmark's bookkeeping (no timing is asserted)."""

import pytest

from planning.bench3d import bench_grasp


def _tris(obj):
    from sim.objects import make_object

    return make_object(obj).triangles


@pytest.mark.slow
def test_one_object_one_seed_with_the_real_trial():
    from sim.trial import UnreachableGrasp, run_trial

    calls = []

    def trial(obj, p, n, palm):
        calls.append(obj)
        try:
            return run_trial(obj, p, n, palm=palm).held
        except UnreachableGrasp:
            return False

    out = bench_grasp(objects=("cube",), seeds=1, triangles=_tris, trial=trial, samples=40,
                      astar_time_limit=10)
    (row,) = out["runs"]
    assert set(row["planning"]) == {"behaviours", "astar", "sampling"}
    assert row["planning"]["behaviours"]["goal"]
    sent = sum(v["reachable"] for v in row["physics"].values())
    assert len(calls) == sent  # only reachable grasps are executed
    ov = out["overall"]
    assert 0 <= ov["behaviours"]["success_rate"] <= 1 and ov["runs"] == 1


def test_planning_only_and_validation():
    out = bench_grasp(objects=("cube",), seeds=1, triangles=_tris, samples=20)
    assert "physics" not in out["runs"][0] and "success_rate" not in out["overall"]["astar"]
    with pytest.raises(ValueError, match="triangles"):
        bench_grasp(objects=("cube",))
    with pytest.raises(ValueError, match="seeds must be >= 1"):
        bench_grasp(objects=("cube",), seeds=0, triangles=_tris)
    with pytest.raises(ValueError, match="uniform or clustered"):
        bench_grasp(objects=("cube",), seeds=1, triangles=_tris, starts="ring")
    c = bench_grasp(objects=("cube",), seeds=1, triangles=_tris, samples=10,
                    starts="clustered")
    assert c["starts"] == "clustered" and c["runs"][0]["planning"]["astar"]["time_s"] > 0
