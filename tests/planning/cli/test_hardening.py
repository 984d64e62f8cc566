"""The command line against an adversarial user: every case of the fuzzing issue, each a
row here. A bad input gives exit 2 and one line on stderr naming what was wrong, and
nothing is written; nothing the user had is lost; reads stay inside the run."""

import json
import os
import shutil
import zipfile

import numpy as np
import pytest
from support import run

from graspsense.planning.cli import main

NESTED = "[" * 5000 + "]" * 5000


def _bad(capsys, argv, match):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("graspsense: error:"), err
    assert match in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Valid inputs of every format, made by the commands themselves."""
    d = tmp_path_factory.mktemp("files")
    assert main(["fixture", "--object", "cube", "--touches", "3", "--out",
                 str(d / "fx")]) == 0
    assert main(["sim", "render", "--object", "cube", "--views", "3", "--size", "96x72",
                 "--out", str(d / "run")]) == 0
    (d / "task.json").write_text(json.dumps({"directions": [{"basis": [1, 0, 0]}]}))
    (d / "square.json").write_text(json.dumps({"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]]}))
    return d


def _copy_run(files, tmp_path, name="run"):
    dst = tmp_path / name
    shutil.copytree(files / "run", dst)
    return dst


# -- never destroy what the user has ----------------------------------------------------
def _user_folder(tmp_path):
    mine = tmp_path / "mine"
    (mine / "sub").mkdir(parents=True)
    (mine / "thesis.txt").write_text("years of work")
    (mine / "sub" / "data.csv").write_text("1,2,3")
    return mine


def _intact(mine):
    assert (mine / "thesis.txt").read_text() == "years of work"
    assert (mine / "sub" / "data.csv").read_text() == "1,2,3"
    assert sorted(os.listdir(mine.parent)) == ["mine"] or "mine" in os.listdir(mine.parent)


@pytest.mark.parametrize("cmd", [
    ["explore", "--views", "3", "--size", "96x72"],
    ["sim", "render", "--object", "cube", "--views", "1", "--size", "64x48"],
    ["fixture"], ["grasp", "--object", "cube", "--no-trial"], ["demo-planar"]])
def test_a_folder_of_the_users_is_refused_and_kept(capsys, tmp_path, cmd):
    mine = _user_folder(tmp_path)
    _bad(capsys, cmd + ["--out", mine], "is a folder with other files in it")
    _intact(mine)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("cmd", [["explore", "--views", "3", "--size", "96x72"],
                                 ["sim", "render", "--object", "cube", "--views", "1",
                                  "--size", "64x48"]])
def test_a_file_given_as_out_is_refused_and_kept(capsys, tmp_path, cmd):
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    _bad(capsys, cmd + ["--out", f], "exists and is not a folder")
    assert f.read_text() == "keep" and sorted(os.listdir(tmp_path)) == ["notes.txt"]


def test_an_earlier_run_is_replaced_only_with_force_and_kept(capsys, files, tmp_path):
    out = tmp_path / "r"
    argv = ["sim", "render", "--object", "cube", "--views", "1", "--size", "64x48", "--out",
            out]
    assert run(capsys, *map(str, argv))[0] == 0
    _bad(capsys, argv, "holds an earlier render output; give --force")
    code, _, err = run(capsys, *map(str, argv + ["--force"]))
    assert code == 0 and "kept as" in err and (tmp_path / "r.prev" / "run.json").exists()


def test_replay_into_its_own_run_or_around_it_is_refused(capsys, files, tmp_path):
    parent = tmp_path / "parent"
    parent.mkdir()
    src = _copy_run(files, parent, "A")
    (parent / "sibling.txt").write_text("keep")
    before = sorted(p.name for p in src.rglob("*"))
    _bad(capsys, ["replay", src, "--out", src], "is the input")
    _bad(capsys, ["replay", src, "--out", parent], "holds the input")
    _bad(capsys, ["replay", src, "--out", src / "inside"], "is inside the input")
    assert sorted(p.name for p in src.rglob("*")) == before
    assert (parent / "sibling.txt").read_text() == "keep"


@pytest.mark.parametrize("out", ["..", ".", "runs/.."])
def test_an_out_without_a_name_of_its_own_is_refused(capsys, tmp_path, out, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _bad(capsys, ["sim", "render", "--object", "cube", "--views", "1", "--size", "64x48",
                  "--out", out], "must name a folder of its own")
    assert os.listdir(tmp_path) == [] and not list(tmp_path.parent.glob(".*partial*"))


def test_an_out_that_cannot_be_made_leaves_nothing(capsys, tmp_path):
    (tmp_path / "afile").write_text("x")
    code = main(["sim", "render", "--object", "cube", "--views", "1", "--size", "64x48",
                 "--out", str(tmp_path / "afile" / "run")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert sorted(os.listdir(tmp_path)) == ["afile"]


def test_model_with_a_bad_truth_writes_nothing(capsys, files, tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\n")
    _bad(capsys, ["model", "--patches", files / "fx" / "patches.npz", "--truth",
                  tmp_path / "bad.obj", "--out", tmp_path / "m"], "bad.obj")
    assert sorted(os.listdir(tmp_path)) == ["bad.obj"]


# -- reads stay inside the run --------------------------------------------------------------
def _with_frame(files, tmp_path, k, key, value):
    """A copy of the render run with frames.json's frame ``k`` field ``key`` set to
    ``value``."""
    r = _copy_run(files, tmp_path)
    d = json.loads((r / "frames.json").read_text())
    d["frames"][k][key] = value
    (r / "frames.json").write_text(json.dumps(d))
    return r


@pytest.mark.parametrize("file, match", [
    ("../../outside/x.png", "leads out of it"), ("/etc/hostname", "absolute path"),
    (7, "expected a string, got int"), (None, "expected a string, got null")])
def test_frames_json_paths_stay_inside_the_run(capsys, files, tmp_path, file, match):
    r = _with_frame(files, tmp_path, 1, "file", file)
    line = _bad(capsys, ["perceive", r, "--out", tmp_path / "p"], "frames[1].file")
    assert match in line and not (tmp_path / "p").exists()


@pytest.mark.parametrize("index, match", [("0", "got str"), (None, "got null"),
                                          (1.5, "got 1.5"), (True, "got bool")])
def test_frames_json_index_must_be_a_whole_number(capsys, files, tmp_path, index, match):
    r = _with_frame(files, tmp_path, 0, "index", index)
    assert match in _bad(capsys, ["perceive", r, "--out", tmp_path / "p"], "frames[0].index")


def _nerf(files, tmp_path, **change):
    r = _copy_run(files, tmp_path)
    (r / "frames.json").unlink()
    d = json.loads((r / "transforms.json").read_text())
    for k, v in change.items():
        if k == "file_path":
            d["frames"][0]["file_path"] = v
        else:
            d[k] = v
    (r / "transforms.json").write_text(json.dumps(d))
    return r


@pytest.mark.parametrize("change, match", [
    ({"file_path": "../../outside/x"}, "frames[0].file_path: expected a path inside"),
    ({"file_path": "/etc/hostname"}, "absolute path"),
    ({"fl_x": [500, 500]}, "field 'fl_x': expected a number, got list"),
    ({"fl_x": -1}, "field 'fl_x': expected a number in"),
    ({"w": "wide"}, "field 'width': expected a whole number, got str")])
def test_nerf_transforms_are_checked(capsys, files, tmp_path, change, match):
    r = _nerf(files, tmp_path, **change)
    _bad(capsys, ["replay", r, "--out", tmp_path / "o"], match)
    assert not (tmp_path / "o").exists()


# -- one line for every malformed file ------------------------------------------------------
@pytest.mark.parametrize("what", ["vertices", "task", "grasp", "poses", "touches"])
def test_deeply_nested_json_is_one_line(capsys, files, tmp_path, what):
    f = tmp_path / ("t.jsonl" if what == "touches" else "f.json")
    f.write_text(NESTED + ("\n" if what == "touches" else ""))
    argv = {"vertices": ["plan", "--shape", "polygon", "--vertices", f, "--contacts", "3",
                         "--task", "hypercube"],
            "task": ["plan", "--shape", "square", "--contacts", "3", "--task", f],
            "grasp": ["sim", "trial", "--object", "cube", "--grasp", f],
            "poses": ["sim", "render", "--object", "cube", "--poses", f, "--out",
                      tmp_path / "o"],
            "touches": ["model", "--patches", files / "fx" / "patches.npz", "--touches", f,
                        "--out", tmp_path / "o"]}[what]
    _bad(capsys, argv, "nested 5000 deep, deeper than the limit of 32")
    assert not (tmp_path / "o").exists()


def _npz_cases(tmp_path, files):
    good = (files / "fx" / "patches.npz").read_bytes()
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "trunc.npz").write_bytes(good[: len(good) // 2])
    (tmp_path / "garbage.npz").write_bytes(os.urandom(500))
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**11, 3, 3)}
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    with zipfile.ZipFile(tmp_path / "huge.npz", "w") as z:
        z.writestr("triangles.npy", buf.getvalue() + b"\0" * 72)
        z.writestr("uncertainty.npy", buf.getvalue())
    # a "bomb": 520 MB of zeros in a 0.5 MB file, over the 512 MB a member may hold; the
    # zip's own header says so, and it is refused before anything is decompressed
    with zipfile.ZipFile(tmp_path / "bomb.npz", "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("triangles.npy", "w", force_zip64=True) as fh:
            np.lib.format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False,
                                                      "shape": (520 << 17, )})
            zero = b"\0" * (8 << 20)
            for _ in range(65):
                fh.write(zero)
    return ["empty", "trunc", "garbage", "huge", "bomb"]


def test_broken_npz_files_are_one_line(capsys, files, tmp_path):
    for name in _npz_cases(tmp_path, files):
        _bad(capsys, ["model", "--patches", tmp_path / f"{name}.npz", "--out",
                      tmp_path / "o"], f"{name}.npz")
        _bad(capsys, ["grasp", "--object", "cube", "--model", tmp_path / f"{name}.npz",
                      "--no-trial", "--out", tmp_path / "o"], f"{name}.npz")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("field, value, match", [
    ("triangles", lambda t: t.astype(complex), "expected float32 or float64, got dtype complex"),
    ("triangles", lambda t: t.astype(str), "member 'triangles' has dtype <U"),
    ("triangles", lambda t: np.round(t * 100).astype(np.int64), "got dtype int64"),
    ("triangles", lambda t: t.astype(np.float16), "got dtype float16"),
    ("provenance", lambda p: p + 7, "provenance must be whole numbers 0..2"),
    ("uncertainty", lambda u: u * np.nan, "uncertainty must be finite")])
def test_patch_files_of_the_wrong_type_are_refused(capsys, files, tmp_path, field, value,
                                                   match):
    with np.load(files / "fx" / "patches.npz") as z:
        d = dict(z)
    d[field] = value(d[field])
    np.savez(tmp_path / "p.npz", **d)
    _bad(capsys, ["model", "--patches", tmp_path / "p.npz", "--out", tmp_path / "o"], match)


@pytest.mark.parametrize("change, match", [
    ({"force": float("inf")}, "'force' (N): expected a finite number"),
    ({"t": float("nan")}, "'t': expected a finite number"),
    ({"hit": "false"}, "'hit': expected true or false, got str"),
    ({"point": [10.0, 0.0, 0.0]}, "touch 0 lies 9.9"),
    ({"point": [0.0, 0.0, "x"]}, "real numbers")])
def test_touches_are_checked(capsys, files, tmp_path, change, match):
    lines = (files / "fx" / "touches.jsonl").read_text().splitlines()
    d = json.loads(lines[0]) | change
    (tmp_path / "t.jsonl").write_text(json.dumps(d) + "\n" + "\n".join(lines[1:]) + "\n")
    _bad(capsys, ["model", "--patches", files / "fx" / "patches.npz", "--touches",
                  tmp_path / "t.jsonl", "--out", tmp_path / "o"], match)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("task, match", [
    ({"basis": [1, 0, 0], "alpha_plus": 0, "alpha_minus": 0}, "asks for nothing"),
    ({"basis": [1, 0, 0], "alpha_plus": 1e300}, "task magnitudes must be at most"),
    ({"basis": [1, 0, 0], "alpha_plus": -2, "alpha_minus": -1}, "alpha_plus must be >= 0")])
def test_bad_tasks_are_refused(capsys, tmp_path, task, match):
    (tmp_path / "t.json").write_text(json.dumps({"directions": [task]}))
    _bad(capsys, ["plan", "--shape", "square", "--contacts", "3", "--task",
                  tmp_path / "t.json"], match)


def test_a_task_with_too_many_directions_is_refused(capsys, tmp_path):
    (tmp_path / "t.json").write_text(json.dumps(
        {"directions": [{"basis": [1, 0, 0]}] * 100_000}))
    _bad(capsys, ["plan", "--shape", "square", "--contacts", "3", "--task",
                  tmp_path / "t.json"], "100000 directions, over the limit")


# -- options: each bounded, one line past its bound ------------------------------------------
@pytest.mark.parametrize("argv, match", [
    (["force-model", "--shape", "square", "--samples", "100000000"], "--samples: expected"),
    (["force-model", "--shape", "ngon:100000"], "N in [3, 1000]"),
    (["force-model", "--shape", "ngon:inf"], "must be finite numbers"),
    (["policy", "--shape", "square", "--fixed", "0", "--points", "100000000"], "--points"),
    (["explore", "--views", "100000"], "--views: expected a whole number from 3 to 360"),
    (["explore", "--fingers", "100"], "--fingers: expected a whole number from 2 to 5"),
    (["explore", "--size", "100000x100000"], "--size must be at most 4096x4096"),
    (["grasp", "--object", "cube", "--fingers", "100", "--out", "x"], "--fingers"),
    (["sim", "render", "--object", "cube", "--size", "100000x100000", "--out", "x"],
     "--size must be at most"),
    (["sim", "render", "--object", "cube", "--touches", "100000", "--out", "x"], "--touches"),
    (["sim", "render", "--object", "cube", "--elevation", "1e300", "--out", "x"],
     "--elevation must be degrees from -89 to 89"),
    (["sim", "render", "--object", "cube", "--views", "100000", "--out", "x"], "--views"),
    (["fixture", "--touches", "10000000", "--out", "x"], "--touches: expected"),
    (["fixture", "--perturb", "nan", "--out", "x"], "--perturb: expected a number"),
    (["model", "--patches", "p.npz", "--grid", "100000x100000", "--out", "x"],
     "--grid must be at most 512x512"),
    (["model", "--patches", "p.npz", "--edges", "1000000", "--out", "x"], "--edges"),
    (["sim", "probe", "--object", "cube", "--origin", "0,0,1", "--toward", "0,0,0",
      "--sigma-p", "nan"], "--sigma-p: expected a number"),
    (["sweep", "--objects", "cube", "--seeds", "100000", "--out", "x"], "--seeds"),
    (["bench", "planar", "--seeds", "-1"], "--seeds")])
def test_options_past_their_bounds_are_refused(capsys, tmp_path, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    _bad(capsys, argv, match)
    assert os.listdir(tmp_path) == []


def _tetra(path, size):
    path.write_text(f"v 0 0 0\nv {size} 0 0\nv 0 {size} 0\nv 0 0 {size}\n"
                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    return path


@pytest.mark.parametrize("mesh, match", [
    ("one", "no usable triangles"), ("tiny", "largest extent 0.0001 m"),
    ("flat", "encloses no volume"), ("nan", "non-finite"), ("huge", "over the limit")])
def test_meshes_are_checked_before_pybullet_sees_them(capsys, tmp_path, mesh, match):
    f = tmp_path / f"{mesh}.obj"
    if mesh == "one":
        f.write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nf 1 2 3\n")
    elif mesh == "tiny":
        _tetra(f, 1e-4)
    elif mesh == "flat":
        f.write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0.05 0.05 0\n"
                     "f 1 2 3\nf 2 4 3\nf 1 3 2\nf 2 3 4\n")
    elif mesh == "nan":
        _tetra(f, 0.05)
        f.write_text(f.read_text().replace("v 0 0 0", "v nan 0 0"))
    else:
        n = 210_000
        rng = np.random.default_rng(0)
        v = rng.uniform(0, 0.05, (n + 2, 3))
        f.write_text("".join(f"v {a:.4f} {b:.4f} {c:.4f}\n" for a, b, c in v)
                     + "".join(f"f {k + 1} {k + 2} {k + 3}\n" for k in range(n)))
    _bad(capsys, ["sim", "probe", "--object", f, "--origin", "0.2,0,0.03", "--toward",
                  "0,0,0.03"], match)


# -- accepted: --json everywhere, strict JSON out ---------------------------------------------
def test_every_command_takes_json_and_prints_strict_json(capsys, tmp_path):
    code, out, _ = run(capsys, "sim", "probe", "--object", "cube", "--origin", "0.2,0,0.03",
                       "--toward", "0,0,0.03", "--json")
    assert code == 0 and json.loads(out)["hit"] is True
    code, out, _ = run(capsys, "plan", "--shape", "square", "--contacts", "2", "--task",
                       "hypercube", "--json")
    assert code == 0
    json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    code = main(["bench", "nothing", "--json"])
    assert code == 2 and "unknown benchmark" in capsys.readouterr().err


def test_an_unexpected_error_is_one_line_with_a_hint(capsys, monkeypatch):
    import graspsense.planning.cli.planar as planar

    def broken(args):
        raise TypeError("something nobody expected")

    monkeypatch.setattr(planar, "cmd_force_model", broken)
    from graspsense.planning.cli import build_parser

    args = build_parser().parse_args(["force-model", "--shape", "square"])
    assert args.func is broken
    code = main(["force-model", "--shape", "square"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    assert "unexpected error: TypeError: something nobody expected" in err
    assert "--debug" in err
    with pytest.raises(TypeError, match="something nobody expected"):
        main(["--debug", "force-model", "--shape", "square"])
