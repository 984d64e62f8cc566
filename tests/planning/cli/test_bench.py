"""planning.cli.bench: the bench command."""

import json

import pytest
from support import run


@pytest.mark.slow
def test_bench_planar_command(capsys, tmp_path):
    code, out, err = run(capsys, "bench", "planar", "--seeds", "1", "--time-limit", "20",
                         "--polygons", "0",
                         "--out", str(tmp_path / "b.json"), "--plot", str(tmp_path / "b.png"))
    assert code == 0
    d = json.loads(out)
    assert d == json.loads((tmp_path / "b.json").read_text())
    assert len(d["per_config"]) == 5 and "bench planar:" in err
    assert (tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"
