"""planning.loop.refold: recorded touches folded again, per variant, on the recorded
cube run of datasets/ (its vision model, its three touches: the fingertips' contacts, its
true mesh)."""

import json
from pathlib import Path

import pytest

from graspsense.planning.loop.refold import bench_refold, find_runs, parse_variant, refold_run

DATASET = Path(__file__).resolve().parents[3] / "datasets" / "cube-12"


def test_variants_parse_into_rules_and_estimate_settings():
    assert parse_variant("local") == ("local", {})
    assert parse_variant(" literal ") == ("literal", {})
    assert parse_variant("local:length=0.0075, window=3") == (
        "local", {"length": 0.0075, "window": 3.0})
    assert parse_variant("local:max_pieces=64") == ("local", {"max_pieces": 64})


@pytest.mark.parametrize("text, match", [
    ("exact", "unknown touch rules 'exact'; expected one of local, literal"),
    ("local:size=3", "'size=3' is not NAME=VALUE with NAME one of length, window"),
    ("local:length", "'length' is not NAME=VALUE"),
    ("local:length=abc", "length must be a number, got 'abc'"),
    ("literal:length=0.01", "only the local rules take settings"),
    ("local:length=-0.01", "LocalEstimate.length must be a positive number"),
])
def test_variant_validation(text, match):
    with pytest.raises(ValueError, match=match):
        parse_variant(text)


def test_refolding_a_run_with_its_own_rules_gives_its_recorded_figures():
    # the dataset was recorded with the local rules: folding its touches again into its
    # vision model must give the metrics the run wrote (the same model, the same samples)
    rec = json.loads((DATASET / "metrics.json").read_text())
    r = refold_run(DATASET, [parse_variant("local"), parse_variant("literal")])
    assert r["touches"] == 3
    assert r["near_chamfer_before_m"] == pytest.approx(
        rec["near_contacts_before"]["chamfer_m"], rel=1e-12)
    local = r["variants"]["local"]
    assert local["near_ratio"] == pytest.approx(
        rec["near_contacts_after"]["chamfer_m"] / rec["near_contacts_before"]["chamfer_m"],
        rel=1e-9)
    assert local["whole_ratio"] == pytest.approx(
        rec["after_touch"]["chamfer_m"] / rec["before_touch"]["chamfer_m"], rel=1e-9)
    # the literal rules reposition whole patches: another model from the same touches
    assert r["variants"]["literal"]["patches"] != local["patches"]
    assert local["fold_s"] > 0


def test_bench_refold_summarises_each_variant_against_the_first(tmp_path):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "cube-12").symlink_to(DATASET, target_is_directory=True)
    out = bench_refold(tmp_path, ["local", "literal"])
    assert out["runs"] == 1 and out["variants"] == ["local", "literal"]
    row = out["rows"][0]["variants"]
    for name in ("local", "literal"):
        s = out["by_variant"][name]
        assert s["median_near_ratio"] == pytest.approx(row[name]["near_ratio"])
        assert s["near_no_worse"] == int(row[name]["near_ratio"] <= 1.0)
        assert s["whole_worse_over_2pct"] == int(row[name]["whole_ratio"] > 1.02)
    assert out["by_variant"]["local"]["median_near_against_first"] == pytest.approx(1.0)
    assert out["by_variant"]["literal"]["median_near_against_first"] == pytest.approx(
        row["literal"]["near_ratio"] / row["local"]["near_ratio"])
    with pytest.raises(ValueError, match="the same variant twice in local, local"):
        bench_refold(tmp_path, ["local", "local"])


def test_folders_without_recorded_runs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="no run folder"):
        find_runs(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no closed-loop run with its touches"):
        find_runs(tmp_path / "empty")
    assert find_runs(DATASET) == [DATASET]


def test_a_run_whose_last_plan_has_no_contacts_is_refused(tmp_path):
    import shutil

    run = tmp_path / "cube-12"
    shutil.copytree(DATASET, run)
    steps = (run / "steps.jsonl").read_text().splitlines()
    last = max(i for i, line in enumerate(steps) if json.loads(line)["kind"] == "plan")
    entry = json.loads(steps[last])
    entry["points"] = [[0.0, "a", 0.0]]
    steps[last] = json.dumps(entry)
    (run / "steps.jsonl").write_text("\n".join(steps) + "\n")
    with pytest.raises(ValueError, match="steps.jsonl: the last plan's 'points' must be a "
                                         "list of"):
        refold_run(run, [parse_variant("local")])
