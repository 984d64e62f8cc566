"""modeling.base.checks: each validator returns the clean value or raises ValueError
naming where the value came from, expected against found; fuzzed with hypothesis."""

import json
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.modeling.base.checks import (
    check_array,
    check_bool,
    check_int,
    check_mesh,
    check_number,
    check_str,
    inside,
    json_depth,
    load_json,
    load_npz,
    parse_json,
)


def test_json_depth_counts_brackets_outside_strings():
    # by hand: [ { "a": [ ] } ] is 3 deep; the brackets in the string do not count
    assert json_depth(b'[{"a": []}]') == 3
    assert json_depth(b'["[[[[\\"]]"]') == 1
    assert json_depth(b"7") == 0


def test_parse_json_refuses_deep_nesting_before_parsing():
    with pytest.raises(ValueError, match="f.json: nested 100000 deep, deeper than the limit"):
        parse_json(b"[" * 100000 + b"]" * 100000, "f.json")
    with pytest.raises(ValueError, match="x: not valid JSON"):
        parse_json(b"{", "x")
    with pytest.raises(ValueError, match="not UTF-8"):
        parse_json(b'"\xff"', "x")


def test_load_json_bounds_the_file_before_reading(tmp_path):
    p = tmp_path / "big.json"
    p.write_text("[" + "1," * 100 + "1]")
    with pytest.raises(ValueError, match="task file .*big.json is 203 bytes, over the limit "
                                         "of 100"):
        load_json(p, "task", max_bytes=100)
    with pytest.raises(ValueError, match="cannot read task file .*: no such file"):
        load_json(tmp_path / "none.json", "task")
    with pytest.raises(ValueError, match="not a regular file"):
        load_json("/dev/zero", "vertices")
    assert load_json(p, "task")[0] == 1


@pytest.mark.parametrize("v, match", [
    ("1", "expected a number, got str"), (True, "expected a number, got bool"),
    (None, "got null"), (float("nan"), "expected a finite number, got nan"),
    (float("inf"), "finite"), (5.0, r"expected a number in \[0, 1\], got 5"),
    (10**400, "too large for a float")])
def test_check_number_refuses(v, match):
    with pytest.raises(ValueError, match="field 'x': .*" + match):
        check_number(v, "field 'x'", 0, 1)


def test_check_number_int_bool_str_accept():
    assert check_number(1, "x") == 1.0 and isinstance(check_number(1, "x"), float)
    assert check_int(3.0, "x", 0, 5) == 3
    with pytest.raises(ValueError, match="expected a whole number, got 2.5"):
        check_int(2.5, "x")
    with pytest.raises(ValueError, match=r"in \[0, 5\], got 6"):
        check_int(6, "x", 0, 5)
    assert check_bool(False, "x") is False
    with pytest.raises(ValueError, match="expected true or false, got str"):
        check_bool("false", "x")
    with pytest.raises(ValueError, match="at most 3 characters, got 4"):
        check_str("abcd", "x", 3)


@pytest.mark.parametrize("v, match", [
    ([[1, 2], [3, 4]], r"expected an array of shape \(n, 3\), got \(2, 2\)"),
    ([1, 2, 3], r"shape \(n, 3\), got \(3,\)"),
    ([[1, 2, 3], [1, 2]], "ragged or non-numeric"),
    ([["a", "b", "c"]], "real numbers, got dtype <U1"),
    (np.zeros((2, 3), complex), "real numbers, got dtype complex128"),
    ([[1, 2, float("nan")]], "expected finite values, got nan"),
    (np.zeros((5, 3)), "at most 4 rows, got 5"),
    ([[1, True, 0]], "got true or false in it"), ([[True, True, True]], "true or false")])
def test_check_array_refuses(v, match):
    with pytest.raises(ValueError, match="pts: .*" + match):
        check_array(v, "pts", (None, 3), max_rows=4)


def test_check_array_returns_float64_copies():
    a = np.arange(6, dtype=np.float16).reshape(2, 3)
    out = check_array(a, "x", (2, 3))
    assert out.dtype == np.float64 and out is not a
    assert check_array([1, 2, 3], "x", (3,)).tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("rel, match", [
    ("../outside/x.png", "leads out of it"), ("/etc/passwd", "absolute path"),
    ("frames/../../x.png", "leads out of it"), (3, "expected a string, got int"),
    (None, "expected a string, got null"), ("", "empty or invalid"),
    ("C:\\x.png", "absolute path")])
def test_inside_refuses_paths_out_of_the_folder(tmp_path, rel, match):
    with pytest.raises(ValueError, match="frames\\[0\\].file: .*" + match):
        inside(tmp_path, rel, "frames[0].file")


def test_inside_refuses_a_symlink_out_and_accepts_a_path_in(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "secret.png").write_bytes(b"x")
    (tmp_path / "run" / "link.png").symlink_to(tmp_path / "secret.png")
    with pytest.raises(ValueError, match="leads out of it"):
        inside(tmp_path / "run", "link.png", "f")
    assert inside(tmp_path / "run", "frames/0000.png", "f") == tmp_path / "run/frames/0000.png"


def _npz(path, **arrays):
    np.savez_compressed(path, **arrays)
    return path


def test_load_npz_reads_numbers(tmp_path):
    d = load_npz(_npz(tmp_path / "a.npz", x=np.arange(4), F=np.ones(2, complex)))
    assert d["x"].tolist() == [0, 1, 2, 3] and d["F"].dtype == complex


def test_load_npz_refuses_what_it_should_before_decompressing(tmp_path):
    with pytest.raises(ValueError, match="not an .npz"):
        (tmp_path / "g.npz").write_bytes(b"garbage")
        load_npz(tmp_path / "g.npz", "patch file")
    with pytest.raises(ValueError, match="not an .npz"):
        (tmp_path / "e.npz").write_bytes(b"")
        load_npz(tmp_path / "e.npz")
    good = _npz(tmp_path / "t.npz", x=np.arange(1000.0)).read_bytes()
    (tmp_path / "t2.npz").write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="not an .npz|truncated"):
        load_npz(tmp_path / "t2.npz")
    with pytest.raises(ValueError, match="member 'o' has dtype object"):
        np.savez(tmp_path / "o.npz", o=np.array([{"a": 1}], dtype=object))
        load_npz(tmp_path / "o.npz")
    # a "bomb": 64 MB of zeros that compresses to a few kB, refused from the zip header
    np.savez_compressed(tmp_path / "bomb.npz", z=np.zeros(8 << 20))
    assert (tmp_path / "bomb.npz").stat().st_size < 200_000
    with pytest.raises(ValueError, match="member 'z' is 67108992 bytes uncompressed, over"):
        load_npz(tmp_path / "bomb.npz", max_bytes=1 << 20)


def test_load_npz_refuses_a_huge_declared_shape(tmp_path):
    """A member whose header declares (10**12,) float64 but holds 8 bytes."""
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    buf.write(b"\x00" * 8)
    with zipfile.ZipFile(tmp_path / "h.npz", "w") as z:
        z.writestr("x.npy", buf.getvalue())
    with pytest.raises(ValueError, match=r"declares shape \(1000000000000,\)"):
        load_npz(tmp_path / "h.npz")


def _cube(s=0.05):
    v = np.array([[x, y, z] for x in (0, s) for y in (0, s) for z in (0, s)], float)
    faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v[faces]


def test_check_mesh():
    t = _cube()
    assert check_mesh(t, "m").shape == (12, 3, 3)
    with pytest.raises(ValueError, match="m: non-finite"):
        check_mesh(np.where(np.arange(108).reshape(12, 3, 3) == 5, np.nan, t), "m")
    with pytest.raises(ValueError, match="13 triangles, over the limit of 12"):
        check_mesh(np.r_[t, t[:1]], "m", max_faces=12)
    with pytest.raises(ValueError, match="1 triangles of non-zero area"):
        check_mesh(np.r_[t[:1], np.zeros((5, 3, 3))], "m")
    with pytest.raises(ValueError, match="largest extent 0.001 m, expected 0.005 to 1 m"):
        check_mesh(_cube(0.001), "m")
    assert check_mesh(_cube(100), "m", metres=False).shape == (12, 3, 3)
    flat = t.copy()
    flat[..., 2] = 0  # the cube squashed flat: no volume
    with pytest.raises(ValueError, match="encloses no volume"):
        check_mesh(flat, "m")
    assert len(check_mesh(flat, "m", allow_shell=True)) > 0


# -- property-based fuzzing: any JSON-ish value gives a value or a ValueError ---------------
_json = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(),
                     lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(), c,
                                                                          max_size=4),
                     max_leaves=20)


@settings(max_examples=200, deadline=None)
@given(_json)
def test_validators_raise_only_valueerror(v):
    for f, args in ((check_number, ()), (check_int, ()), (check_bool, ()), (check_str, ()),
                    (check_array, ((None, 3),)), (check_array, ((4, 4),))):
        try:
            f(v, "x", *args)
        except ValueError:
            pass


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=200) | _json.map(lambda v: json.dumps(v).encode()))
def test_parse_json_raises_only_valueerror(raw):
    try:
        parse_json(raw, "x")
    except ValueError:
        pass
