"""modeling.spatial.patches: the uncertain patch model, its queries and its file."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import survives

from graspsense.modeling.base.geometry import point_triangle_distance
from graspsense.modeling.meshes import box_mesh
from graspsense.modeling.spatial.patches import PatchModel

TRI = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=float)  # normal +z


def test_properties_and_ids():
    m = PatchModel(box_mesh(), 1e-3)
    assert len(m) == 12 and m.next_id == 12
    assert m.areas.sum() == pytest.approx(6 * 0.01)
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1)
    new = m.add(TRI * 0.01 + [0, 0, 0.2], 5e-4, 0.1, "touch")
    assert new.tolist() == [12] and m.provenance[-1] == 1
    assert m.remove(m.index_of(3)) == 3
    with pytest.raises(KeyError, match="no patch with id 3"):
        m.index_of(3)
    # several at once: their ids sorted, the rest in order with their data
    keep_tri = m.triangles[[0, 3]].copy()
    assert m.remove_rows([4, 1, 2]) == [1, 2, 5]
    assert m.ids.tolist()[:2] == [0, 4] and len(m) == 9
    np.testing.assert_array_equal(m.triangles[:2], keep_tri)


def test_prisms_containing_and_tetrahedral_reach():
    m = PatchModel(TRI, 0.01)
    assert m.prisms_containing([0.2, 0.2, 0.009]).tolist() == [0]
    assert m.prisms_containing([0.2, 0.2, 0.011]).tolist() == []
    assert m.prisms_containing([0.8, 0.8, 0.0]).tolist() == []  # outside the triangle
    # a tilt widens the volume away from the centroid: reach = h + rho tan(tilt)
    t = PatchModel(TRI, 0.01, tilt=np.radians(10))
    rho = np.max(np.linalg.norm(TRI[0] - TRI[0].mean(0), axis=1))
    assert t.reach()[0] == pytest.approx(0.01 + rho * np.tan(np.radians(10)))
    assert t.prisms_containing([0.2, 0.2, 0.05]).tolist() == [0]


def test_point_triangle_distance_cases():
    d = point_triangle_distance(np.array([0.25, 0.25, 2.0]), TRI)
    assert d[0] == pytest.approx(2.0)  # above the face
    d = point_triangle_distance(np.array([-1.0, 0.0, 0.0]), TRI)
    assert d[0] == pytest.approx(1.0)  # nearest to a corner
    d = point_triangle_distance(np.array([0.5, -2.0, 0.0]), TRI)
    assert d[0] == pytest.approx(2.0)  # nearest to an edge


def test_nearest_and_neighbours():
    m = PatchModel(box_mesh(), 1e-3)
    i, d = m.nearest([0.0, 0.0, 0.2])
    assert m.normals[i] @ [0, 0, 1] == pytest.approx(1.0) and d == pytest.approx(0.1)
    nb = m.neighbours(i)
    assert len(nb) >= 3 and i not in nb


def test_file_round_trip(tmp_path):
    m = PatchModel(box_mesh(), 2e-3, tilt=0.0, provenance="vision")
    m.add(TRI * 0.01, 5e-4, 0.2, "touch")
    p = m.save(tmp_path / "p.npz")
    back = PatchModel.load(p)
    for k in ("triangles", "normals", "uncertainty", "tilt", "provenance", "ids"):
        np.testing.assert_array_equal(getattr(back, k), getattr(m, k))
    m.export_obj(tmp_path / "p.obj")
    lines = (tmp_path / "p.obj").read_text().splitlines()
    assert sum(ln.startswith("f ") for ln in lines) == len(m)


def test_file_errors(tmp_path):
    with pytest.raises(ValueError, match="cannot read patch file"):
        PatchModel.load(tmp_path / "none.npz")
    np.savez(tmp_path / "a.npz", triangles=TRI)
    with pytest.raises(ValueError, match="needs 'triangles' and 'uncertainty'"):
        PatchModel.load(tmp_path / "a.npz")
    np.savez(tmp_path / "b.npz", triangles=TRI, uncertainty=np.array([-1.0]))
    with pytest.raises(ValueError, match="b.npz: uncertainty"):
        PatchModel.load(tmp_path / "b.npz")
    # found by fuzzing: a file's scalar uncertainty was broadcast over every patch
    np.savez(tmp_path / "c.npz", triangles=TRI, uncertainty=np.array(1e-3))
    with pytest.raises(ValueError, match=r"c.npz: field 'uncertainty': expected shape \(1,\)"):
        PatchModel.load(tmp_path / "c.npz")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"triangles": np.zeros((2, 3))}, r"shape \(n, 3, 3\)"),
        ({"triangles": TRI * np.nan}, "finite"),
        ({"triangles": np.zeros((1, 3, 3))}, "degenerate"),
        ({"triangles": TRI, "normals": np.array([[0, 0, -1.0]])}, "disagree with the"),
        ({"triangles": TRI, "normals": np.zeros((2, 3))}, "normals must be finite"),
        ({"triangles": TRI, "uncertainty": [1.0, 2.0]}, "uncertainty must be finite"),
        ({"triangles": np.r_[TRI, TRI + 1], "ids": [1, 1]}, "unique"),
    ],
)
def test_validation(kwargs, match):
    kwargs.setdefault("uncertainty", 1e-3)
    with pytest.raises(ValueError, match=match):
        PatchModel(**kwargs)


def test_hull_provenance_survives_a_round_trip(tmp_path):
    m = PatchModel(box_mesh((0.02, 0.02, 0.02)), 5e-3, provenance="hull")
    assert set(m.provenance.tolist()) == {2}
    back = PatchModel.load(m.save(tmp_path / "hull.npz"))
    assert set(back.provenance.tolist()) == {2}


def test_the_model_owns_its_arrays():
    # the touch rules edit a model in place: the caller's arrays must not change with it
    tris = box_mesh((0.02, 0.02, 0.02))
    keep = tris.copy()
    m = PatchModel(tris, 1e-3)
    m.replace(0, m.triangles[0] + [0.0, 0.0, 0.001], 5e-4)
    np.testing.assert_array_equal(tris, keep)


_DTYPES = ("complex128", "<U8", "int64", "float16", "bool", "object")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(how=st.sampled_from(["truncate", "flip", "dtype", "shape", "nan", "drop", "huge"]),
       field=st.sampled_from(["triangles", "normals", "uncertainty", "tilt", "provenance",
                              "ids"]),
       k=st.integers(0, 10**6), dtype=st.sampled_from(_DTYPES))
def test_mutated_patch_files_give_a_model_or_one_valueerror(tmp_path_factory, how, field,
                                                            k, dtype):
    """Fuzzing: a valid patch file truncated, with bytes flipped, a member of another
    dtype or shape, NaN, missing, or huge is read or refused with ValueError, in bounded
    time and memory."""
    import io

    m = PatchModel(box_mesh(), 2e-3)
    d = tmp_path_factory.mktemp("p")
    good = m.save(d / "good.npz").read_bytes()
    arrays = {f: getattr(m, f) for f in ("triangles", "normals", "uncertainty", "tilt",
                                         "provenance", "ids")}
    buf = io.BytesIO()
    if how == "truncate":
        raw = good[: k % len(good)]
    elif how == "flip":
        b = bytearray(good)
        b[k % len(b)] ^= 0xFF
        raw = bytes(b)
    else:
        a = arrays[field]
        if how == "dtype":
            arrays[field] = a.astype(dtype) if dtype != "object" else a.astype(object)
        elif how == "shape":
            arrays[field] = a.reshape(-1)[: max(a.size - 1, 0)]
        elif how == "nan":
            arrays[field] = a * np.nan
        elif how == "drop":
            arrays.pop(field)
        else:
            arrays[field] = np.repeat(a, 2000, axis=0)
        np.savez(buf, **arrays)
        raw = buf.getvalue()
    survives(PatchModel.load, d / "p.npz", raw)


def test_covers_is_prisms_containing_for_many_points_at_once():
    """Points around a 2 cm cube (prisms 1 mm), some inside a prism and most not: the
    vectorised test agrees with the one-point test everywhere; no patches, nothing."""
    m = PatchModel(box_mesh((0.02, 0.02, 0.02)), 1e-3)
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.012, -0.012, -0.002], [0.012, 0.012, 0.022], (400, 3))
    want = [len(m.prisms_containing(p)) > 0 for p in pts]
    got = m.covers(pts, chunk=64)
    assert got.tolist() == want and 0 < got.sum() < len(pts)
    assert not PatchModel(np.zeros((0, 3, 3)), 1e-3).covers(pts).any()
