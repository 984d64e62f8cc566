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
    with pytest.raises(ValueError, match="poses file .*a.json: not valid JSON"):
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


def test_strict_json_jsonl_and_obj(tmp_path):
    import json

    import numpy as np

    from graspsense.modeling.base.files import (
        append_jsonl,
        atomic_path,
        read_jsonl,
        write_json,
        write_obj,
    )

    p = write_json(tmp_path / "m.json", {"x": np.float64(np.inf), "y": np.arange(2),
                                          "z": np.int64(3), "b": np.bool_(True)})
    assert json.loads(p.read_text()) == {"x": None, "y": [0, 1], "z": 3, "b": True}
    for e in ({"a": 1}, {"a": float("nan")}):
        append_jsonl(tmp_path / "log.jsonl", e)
    assert read_jsonl(tmp_path / "log.jsonl") == [{"a": 1}, {"a": None}]
    assert read_jsonl(tmp_path / "none.jsonl") == []
    (tmp_path / "bad.jsonl").write_text('{"a": 1}\n{oops\n')
    with pytest.raises(ValueError, match=r"bad.jsonl:2: not valid JSON"):
        read_jsonl(tmp_path / "bad.jsonl")
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]]], float)
    merged = write_obj(tmp_path / "m.obj", tri, merge=True, header="two").read_text()
    assert merged.startswith("# two\n") and merged.count("\nv ") == 4
    assert write_obj(tmp_path / "s.obj", tri).read_text().count("v ") == 6
    # an error inside the block leaves the target as it was and no temporary behind
    keep = tmp_path / "keep.txt"
    keep.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(keep) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert keep.read_text() == "old" and not list(tmp_path.glob(".*"))


def test_source_fingerprint_follows_the_code_and_only_the_code(tmp_path):
    from graspsense.modeling.base.files import source_fingerprint

    (tmp_path / "sim").mkdir()
    (tmp_path / "planning" / "loop").mkdir(parents=True)
    (tmp_path / "sim" / "a.py").write_text("x = 1\n")
    (tmp_path / "planning" / "loop" / "b.py").write_text("y = 2\n")
    first = source_fingerprint(tmp_path)
    assert len(first) == 12 and first == source_fingerprint(tmp_path)
    # data, docs and folders outside the package leave it as it is
    (tmp_path / "sim" / "notes.md").write_text("not code")
    (tmp_path / "datasets").mkdir()
    (tmp_path / "datasets" / "c.py").write_text("z = 3\n")
    assert source_fingerprint(tmp_path) == first
    # one byte of code, or the same bytes under another name, changes it
    (tmp_path / "sim" / "a.py").write_text("x = 2\n")
    edited = source_fingerprint(tmp_path)
    (tmp_path / "sim" / "a.py").rename(tmp_path / "sim" / "a2.py")
    assert len({first, edited, source_fingerprint(tmp_path)}) == 3
    # the installed package has one
    assert len(source_fingerprint()) == 12


def test_source_fingerprint_needs_the_package_s_folders(tmp_path):
    with pytest.raises(ValueError, match="none of the package's folders"):
        from graspsense.modeling.base.files import source_fingerprint

        source_fingerprint(tmp_path)
