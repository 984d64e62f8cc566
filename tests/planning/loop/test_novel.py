"""planning.loop.novel: the study on objects nobody chose (rows, summaries, validation)
and, end to end, a fingertip grasp of a flat slab that holds in the physics trial."""

import numpy as np
import pytest

from graspsense.planning.loop.novel import bench_novel, novel_run, summarise


def _row(held_b, held_s, eps=0.05):
    def part(held):
        return {"goal": True, "epsilon": eps, "plan_s": 1.0, "reachable": True,
                "sent": True, "held": held}
    return {"object": "x", "seed": 0, "behaviours": part(held_b), "sampling": part(held_s)}


def test_summary_by_hand():
    """Three runs, the behaviours held 2 and the sampler 1: rates 2/3 and 1/3."""
    s = summarise([_row(True, False), _row(True, True, 0.1), _row(False, False, 0.2)])
    assert s["runs"] == 3 and s["errors"] == 0
    assert s["behaviours"]["held"] == 2 and s["behaviours"]["held_rate"] == pytest.approx(2 / 3)
    assert s["sampling"]["held_rate"] == pytest.approx(1 / 3)
    assert s["behaviours"]["median_epsilon"] == pytest.approx(0.1)


def _box_surface(obj):
    from graspsense.modeling.meshes import box_mesh

    return box_mesh((0.08, 0.05, 0.04)), "prism", {"extent_m": [0.08, 0.05, 0.04],
                                                   "mass_kg": 0.16}


def test_a_run_sends_what_the_hand_reaches_and_reports_the_trial():
    """A fake trial sees every reachable plan (the behaviours' and the sampler's), with
    the palm the planner chose; its answer lands in the row."""
    seen = []

    def trial(obj, points, normals, palm):
        seen.append((obj, points.shape, normals.shape, palm[0].shape))
        return {"held": len(seen) == 1, "slipped_in": None}

    row = novel_run("box", 0, _box_surface, trial, samples=40)
    assert row["extent_m"] == [0.08, 0.05, 0.04] and row["seed"] == 0
    sent = [m for m in ("behaviours", "sampling") if row[m]["sent"]]
    assert len(seen) == len(sent) >= 1
    assert all(s == ("box", (3, 3), (3, 3), (4, 4)) for s in seen)
    assert row[sent[0]]["held"] is True and "slipped_in" in row[sent[0]]
    # a sufficient grasp resists the trial's wrenches with a finite grip, at least the
    # 0.16 * 9.81 N weight it holds up (a friction cone's edge carries at most its
    # normal force times mu = 0.5 of tangential force: the grip is at least 2 W)
    for m in ("behaviours", "sampling"):
        if row[m]["goal"]:
            assert row[m]["required_grip_N"] >= 2 * 0.16 * 9.81 - 1e-9
    # a trial that cannot reach: not sent, not held
    row = novel_run("box", 0, _box_surface, lambda *a: None, samples=40)
    assert not any(row[m]["sent"] or row[m]["held"] for m in ("behaviours", "sampling"))


@pytest.mark.parametrize("kw, match", [({"seeds": 0}, "seeds must be a whole number"),
                                       ({"seeds": 1.5}, "seeds must be a whole number"),
                                       ({"objects": []}, "at least one object")])
def test_validation(kw, match):
    args = {"objects": ["box"], "seeds": 1, "surface": _box_surface, **kw}
    with pytest.raises(ValueError, match=match):
        bench_novel(**args)


@pytest.mark.slow
def test_a_fingertip_grasp_of_a_flat_slab_holds():
    """A 2 cm slab (8 x 5 x 2 cm): contacts on its low sides, between 10 mm (a fingertip's
    radius and 2 mm over the table) and 2 mm under its top rim, reached with the table
    in the way; the behaviours' grasp holds in the trial, in a study of one object."""
    from graspsense.planning.cli.bench import novel_surface, novel_trial

    out = bench_novel(["box:0.08,0.05,0.02"], 1, novel_surface, novel_trial)
    row = out["runs"][0]
    b = row["behaviours"]
    assert b["goal"] and b["reachable"] and b["sent"], b
    assert b["held"], b
    # the fingers pressed harder, together, than the trial's wrenches need
    assert b["grip_N"] > b["required_grip_N"] > 0, b
    assert out["novel"]["overall"]["behaviours"]["held_rate"] == 1.0
    assert np.isclose(max(row["extent_m"]), 0.08)


def test_a_plan_that_cannot_start_fails_its_run_not_the_study():
    """An object whose sides are all below the fingertips' least height (a 6 mm sheet of
    a box) has no accessible surface: both methods' rows say why, nothing is sent."""
    from graspsense.modeling.meshes import box_mesh

    def flat(obj):
        return box_mesh((0.08, 0.05, 0.006)), "prism", {}

    row = novel_run("sheet", 0, flat, lambda *a: {"held": True}, samples=10)
    for m in ("behaviours", "sampling"):
        assert not row[m]["sent"] and not row[m]["held"]
        assert "no accessible surface" in row[f"{m}_error"]


def test_a_planner_error_fails_its_run_with_what_went_wrong(monkeypatch):
    """A planner's internal error (StateMachineError, a RuntimeError) in one run is that
    run's error, named, and the sampler's run beside it still goes (without one)."""
    import graspsense.planning.spatial.grasp as grasp
    from graspsense.planning.machine import StateMachineError

    def broken(*a, **k):
        raise StateMachineError("CHECK entry: a contact is inaccessible")

    monkeypatch.setattr(grasp, "plan_spatial_grasp", broken)
    row = novel_run("box", 0, _box_surface, lambda *a: {"held": True}, samples=40)
    assert row["behaviours_error"] == ("StateMachineError: CHECK entry: a contact is "
                                       "inaccessible")
    assert not row["behaviours"]["sent"] and "sampling_error" not in row


def test_an_object_that_cannot_be_made_fails_its_runs_not_the_study():
    """A surface that refuses one object (as a mesh file of no finite vertex is refused)
    fails that object's runs, with the error in the row and counted in the summary, for
    both methods alike; the study's other object runs as before (no trial here)."""
    def surface(obj):
        if obj == "broken":
            raise ValueError("mesh file broken.obj: non-finite vertices\nmore")
        return _box_surface(obj)

    out = bench_novel(["broken", "box"], 1, surface, samples=20)
    bad, good = out["runs"]
    assert bad["error"] == "ValueError: mesh file broken.obj: non-finite vertices"
    assert bad["behaviours_error"] == bad["sampling_error"] == bad["error"]
    assert not any(bad[m]["held"] or bad[m]["sent"] for m in ("behaviours", "sampling"))
    assert "error" not in good and good["behaviours"]["goal"]
    s = out["novel"]["overall"]
    assert s["runs"] == 2 and s["errors"] == 1 and s["behaviours"]["held"] == 0
    assert out["novel"]["per_object"][1]["errors"] == 0


def test_touch_effect_by_hand():
    """Three runs near the contacts: 2 -> 1 mm, 2 -> 3 mm, 4 -> 2 mm: no worse in 2 of 3,
    ratios 0.5, 1.5, 0.5 (median 0.5); whole 1.0 -> 1.1 the worst; prisms hold 0.6, 0.8
    and 0.7 of the surface after (median 0.7). A run without figures is left out."""
    from graspsense.planning.loop.novel import touch_effect

    def r(nb, na, wb, wa, cal):
        return {"near_chamfer_before_m": nb, "near_chamfer_after_m": na,
                "chamfer_before_m": wb, "chamfer_after_m": wa, "near_in_prisms_after": cal}

    e = touch_effect([r(2, 1, 1, 0.9, 0.6), r(2, 3, 1, 1.1, 0.8), r(4, 2, 1, 1.0, 0.7),
                      r(None, None, None, None, None)])
    assert e["runs"] == 3 and e["no_worse_rate"] == pytest.approx(2 / 3)
    assert e["median_ratio"] == pytest.approx(0.5) and e["worst_whole_ratio"] == 1.1
    assert e["median_in_prisms_after"] == pytest.approx(0.7)
    assert touch_effect([])["median_ratio"] is None
