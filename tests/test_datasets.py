"""datasets/: the shipped recorded run replays exactly (the regression check that a change
did not silently alter the loop: regenerate with scripts/make_datasets.sh when a change
alters it on purpose), and the shipped NeRF-style folder perceives."""

import json
from pathlib import Path

import pytest
from support import run

pytestmark = pytest.mark.slow

DATASETS = Path(__file__).resolve().parents[1] / "datasets"


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def test_the_shipped_datasets_are_small_and_documented():
    assert sorted(p.name for p in DATASETS.iterdir() if p.is_dir()) == \
        ["cube-12", "cube-12-nerf"]
    assert _size(DATASETS) < 5e6
    readme = (DATASETS / "README.md").read_text()
    assert "scripts/make_datasets.sh" in readme and "cube-12-nerf" in readme
    assert (DATASETS.parent / "scripts" / "make_datasets.sh").is_file()
    manifest = json.loads((DATASETS / "cube-12" / "run.json").read_text())
    assert manifest["object"] == "cube" and manifest["config"]["views"] == 12


def test_replay_reproduces_the_shipped_run(capsys, tmp_path):
    code, out, err = run(capsys, "replay", str(DATASETS / "cube-12"), "--out",
                         str(tmp_path / "r"), "--json")
    assert code == 0, err
    s = json.loads(out)
    assert s["reproduced"] and s["held"]
    recorded = (DATASETS / "cube-12" / "steps.jsonl").read_text().splitlines()
    assert s["steps"] == len(recorded)


def test_the_nerf_folder_perceives(capsys, tmp_path):
    code, out, err = run(capsys, "replay", str(DATASETS / "cube-12-nerf"), "--out",
                         str(tmp_path / "n"), "--json")
    assert code == 0, err
    s = json.loads(out)
    assert s["frames"] == 12 and s["vision_patches"] > 0 and not s["warnings"]
