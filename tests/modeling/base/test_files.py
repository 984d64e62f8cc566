"""modeling.base.files: one-line errors naming the file."""

import pytest
from graspsense.modeling.base.files import read_json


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


def test_atomic_writers_replace_whole_files(tmp_path):
    import numpy as np
    from graspsense.modeling.base.files import save_npz, write_text

    p = write_text(tmp_path / "a" / "b.txt", "one\n")
    write_text(p, "two\n")
    assert p.read_text() == "two\n"
    z = save_npz(tmp_path / "c.npz", x=np.arange(3))
    with np.load(z) as d:
        assert d["x"].tolist() == [0, 1, 2]
    assert sorted(x.name for x in tmp_path.rglob("*")) == ["a", "b.txt", "c.npz"]
