"""modeling.jsonio: one-line errors naming the file."""

import pytest

from modeling.jsonio import read_json


def test_read_json(tmp_path):
    p = tmp_path / "a.json"
    p.write_text('{"x": 1}')
    assert read_json(p, "task") == {"x": 1}
    with pytest.raises(ValueError, match=r"cannot read task file .*none.json"):
        read_json(tmp_path / "none.json", "task")
    p.write_text("{")
    with pytest.raises(ValueError, match="poses file .*a.json is not valid JSON"):
        read_json(p, "poses")
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="not UTF-8"):
        read_json(p, "grasp")
