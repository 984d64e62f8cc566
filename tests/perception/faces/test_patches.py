"""perception.faces.patches: faces, bounds, caps, the closed support face and labels, as
build_patches puts them together.

The inputs are exact: the true edges of a box and of an L-prism as fixed 3-D lines, and a
voxel hull carved exactly from the solid (a voxel is occupied when its centre is within
half a voxel of the solid), so every reference value is the solid's own geometry.
"""

import numpy as np
import pytest
from support import cylinder_envelope as _envelope

from graspsense.modeling.base import tolerances as tol
from graspsense.modeling.base.geometry import sample_surface
from graspsense.modeling.base.metrics import mesh_distance
from graspsense.modeling.meshes import box_mesh
from graspsense.perception.evaluation import true_creases, true_edges
from graspsense.perception.faces import build_patches, label_fixed
from graspsense.perception.hull.silhouettes import VoxelHull
from graspsense.perception.lines.lines3d import Line3D

DIMS = (0.1, 0.06, 0.04)
L_POLY = np.array([[0, 0], [0.1, 0], [0.1, 0.05], [0.05, 0.05], [0.05, 0.1], [0, 0.1]])


def _line(a, b, label="fixed"):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return Line3D(np.array([a, b]), (b - a) / np.linalg.norm(b - a), label=label)


def _hull(inside, lo, hi, voxel=0.002):
    n = np.ceil((np.asarray(hi) - lo) / voxel).astype(int) + 1
    g = np.stack(np.meshgrid(*[lo[i] + voxel * np.arange(n[i]) for i in range(3)],
                             indexing="ij"), -1).reshape(-1, 3)
    return VoxelHull(np.asarray(lo, float), voxel, inside(g, voxel / 2).reshape(tuple(n)))


def _box():
    tris = box_mesh(DIMS)
    lines = [_line(a, b) for a, b in true_edges(true_creases(tris))]
    h = np.array(DIMS) / 2

    def inside(p, m):
        return (np.all(np.abs(p[:, :2]) <= h[:2] + m, axis=1) & (p[:, 2] >= -m)
                & (p[:, 2] <= DIMS[2] + m))

    return tris, lines, _hull(inside, (-0.07, -0.05, 0.0), (0.07, 0.05, 0.06))


def _polygon_area(p2):
    x, y = p2[:, 0], p2[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def test_a_box_from_its_edges_is_the_box():
    tris, lines, hull = _box()
    P = build_patches(lines, hull)
    assert len(P.faces) == 6 and sum(not f.seen for f in P.faces) == 1
    # exact faces: patch points on the true surface and the true surface covered (to the
    # float32 precision of Open3D's distance queries)
    assert mesh_distance(P.sample(5000), tris).max() < 1e-7
    truth = sample_surface(tris, 5000, np.random.default_rng(0))
    assert mesh_distance(truth, P.triangles).max() < 1e-7
    out = P.triangles.mean(axis=1) + 1e-3 * P.normals  # every normal points out
    h = np.array(DIMS) / 2
    assert not np.any(np.all(np.abs(out[:, :2]) < h[:2], axis=1)
                      & (out[:, 2] > 0) & (out[:, 2] < DIMS[2]))
    # prism heights: exact lines, so seen faces get the floor; the closed face UNSEEN
    np.testing.assert_allclose(P.uncertainty[P.seen], tol.MIN_PRISM)
    np.testing.assert_allclose(P.uncertainty[~P.seen], tol.UNSEEN_PRISM)
    assert np.all(P.normals[~P.seen] == [0, 0, -1]) and np.all(P.source[~P.seen] == 2)
    assert all(L.label == "crease" for L in lines)
    # each of the box's edges is the crease between two faces: no face shares a line
    # with more than one other, and every triangle knows its face
    seen = [f for f in P.faces if f.seen]
    assert [f.shared for f in seen] == [2] * 5
    assert P.face_id.shape == (len(P),) and set(P.face_id.tolist()) == set(range(6))
    for k, f in enumerate(P.faces):
        assert np.allclose(P.normals[P.face_id == k], f.plane[:3])
    bottom = [L for L in lines if np.all(np.abs(L.endpoints[:, 2]) < 1e-9)]
    assert len(bottom) == 4 and all(L.evidence["dihedral_deg"] == pytest.approx(90)
                                    for L in bottom)


def test_a_painted_line_inside_a_face_is_a_marking_and_a_lone_line_stays_fixed():
    _, lines, hull = _box()
    paint = _line([-0.02, -0.01, 0.04], [0.02, 0.01, 0.04])
    lone = _line([0.2, 0.2, 0.2], [0.25, 0.2, 0.2])
    build_patches(lines + [paint, lone], hull)
    assert paint.label == "marking" and paint.evidence["inset_m"] > tol.MARKING_INSET
    assert lone.label == "fixed" and lone.evidence == {"faces": 0}
    assert all(L.label == "crease" for L in lines)


def test_an_l_prism_has_a_concave_top_and_a_concave_closed_bottom():
    h = 0.06
    v = np.c_[L_POLY, np.zeros(6)]
    lines = []
    for i in range(6):
        a, b = v[i], v[(i + 1) % 6]
        lines += [_line(a, b), _line(a + [0, 0, h], b + [0, 0, h]), _line(a, a + [0, 0, h])]
    from matplotlib.path import Path

    def inside(p, m):
        xy = p[:, :2]
        ok = Path(L_POLY).contains_points(xy, radius=-2 * m) | Path(L_POLY).contains_points(
            xy, radius=2 * m)
        return ok & (p[:, 2] >= -m) & (p[:, 2] <= h + m)

    hull = _hull(inside, (-0.01, -0.01, 0.0), (0.11, 0.11, 0.07))
    P = build_patches(lines, hull)
    assert len(P.faces) == 8
    top = [f for f in P.faces if f.plane[2] > 0.99]
    bottom = [f for f in P.faces if not f.seen]
    assert len(top) == 1 and len(bottom) == 1
    for f in top + bottom:
        assert len(f.polygon) == 6
        assert abs(_polygon_area(f.polygon[:, :2])) == pytest.approx(0.0075, rel=1e-6)
    assert not any(L.label == "fixed" for L in lines)


def test_envelopes_get_a_cap_on_their_coplanar_free_ends():
    L = _envelope()
    P = build_patches([L], None)
    assert [f.seen for f in P.faces] == [True]
    (cap,) = P.faces
    np.testing.assert_allclose(cap.plane, [0, 0, 1, -0.05], atol=1e-12)
    assert np.sum(P.source == 3) == len(cap.polygon) - 2 and np.sum(P.source == 1) == 18


def test_patch_files_load_as_the_modeling_patch_model(tmp_path):
    from graspsense.modeling.spatial.patches import PatchModel

    _, lines, hull = _box()
    P = build_patches(lines, hull)
    m = PatchModel.load(P.save(tmp_path / "model" / "patches_vision.npz"))
    assert len(m) == len(P)
    np.testing.assert_allclose(m.uncertainty, P.uncertainty)
    np.testing.assert_allclose(m.normals, P.normals, atol=1e-9)
    with np.load(tmp_path / "model" / "patches_vision.npz") as d:
        assert d["seen"].dtype == bool and (~d["seen"]).sum() == (~P.seen).sum()
    text = P.save_obj(tmp_path / "p.obj").read_text()
    assert text.count("\nv ") == 8 and text.count("\nf ") == len(P)
    assert not list(tmp_path.rglob(".*tmp*"))


def test_label_fixed_leaves_other_labels_alone():
    ext = _line([0, 0, 0], [0, 0, 0.05], label="extremal")
    label_fixed([ext], [])
    assert ext.label == "extremal" and ext.evidence == {}
