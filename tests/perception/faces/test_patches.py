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
from graspsense.perception.faces.patches import unambiguous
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


def _halfspaces(tris):
    """Outward unit normals (k, 3) and offsets (k,) of a convex solid's faces (k, 3, 3),
    wound either way: each normal is turned away from the centroid."""
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    c = tris.reshape(-1, 3).mean(axis=0)
    n *= np.sign(np.einsum("ij,ij->i", tris[:, 0] - c, n))[:, None]
    return n, -np.einsum("ij,ij->i", n, tris[:, 0])


def _union_hull(pieces, lo, hi):
    """A voxel hull of a union of convex solids (each its faces (k, 3, 3)): a voxel is in
    when its centre is within half a voxel of a piece's every face plane."""
    planes = [_halfspaces(t) for t in pieces]

    def inside(p, m):
        return np.any([np.all(p @ n.T + d <= m, axis=1) for n, d in planes], axis=0)

    return _hull(inside, lo, hi)


def _prism(poly2, top):
    """The faces (k, 3, 3) of a prism over a plane polygon ``poly2`` (counterclockwise),
    from z = 0 up to the plane ``z = top(x, y)``: vertical sides, a sloped top."""
    from graspsense.modeling.base.geometry import triangulate_polygon

    b, t = np.c_[poly2, np.zeros(len(poly2))], np.c_[poly2, top(poly2)]
    side = [[b[i], b[i - 1], t[i - 1]] for i in range(len(poly2))] + \
        [[b[i], t[i - 1], t[i]] for i in range(len(poly2))]
    cap = np.asarray(triangulate_polygon(poly2))
    cap = poly2[cap] if cap.ndim == 2 else cap
    tops = [np.c_[c, top(c)] for c in cap]
    bottoms = [np.c_[c[::-1], np.zeros(3)] for c in cap]
    return np.array(side + tops + bottoms, dtype=np.float64)


def _exact(P, tris, n_faces):
    """The patches are the solid: as many faces, every patch point on the true surface
    and the true surface covered (to Open3D's float32 distances)."""
    assert len(P.faces) == n_faces
    assert mesh_distance(P.sample(5000), tris).max() < 1e-6
    truth = sample_surface(tris, 5000, np.random.default_rng(0))
    assert mesh_distance(truth, P.triangles).max() < 1e-6


def test_an_oblique_tetrahedron_from_its_edges_is_the_tetrahedron():
    """No face aligned with an axis or another face; the apex leans out over an edge."""
    v = np.array([[0.0, 0, 0], [0.09, 0.01, 0], [0.03, 0.075, 0], [0.065, 0.05, 0.07]])
    tris = v[np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])]
    lines = [_line(a, b) for a, b in true_edges(true_creases(tris))]
    assert len(lines) == 6
    P = build_patches(lines, _union_hull([tris], (-0.01, -0.01, 0.0), (0.1, 0.09, 0.08)))
    _exact(P, tris, 4)
    assert sum(not f.seen for f in P.faces) == 1 and all(L.label == "crease" for L in lines)
    for f in P.faces:  # the outward normal of each face: away from the centroid
        assert (f.polygon.mean(axis=0) - v.mean(axis=0)) @ f.plane[:3] > 0


def test_a_non_convex_polyhedron_from_its_edges_is_the_polyhedron():
    """The L-prism turned 27 degrees about z, under a top sloping 14 and 6 degrees: the
    top and the closed bottom are concave hexagons across the voxel grid. Their outlines
    are the loops their edges close, not the hull's staircase (2.8 mm off before)."""
    c, s = np.cos(np.radians(27)), np.sin(np.radians(27))
    turn = np.array([[c, s], [-s, c]])

    def top(xy):
        return 0.04 + 0.25 * xy[:, 0] + 0.1 * xy[:, 1]

    tris = _prism(L_POLY @ turn, top)
    lines = [_line(a, b) for a, b in true_edges(true_creases(tris))]
    assert len(lines) == 18
    arms = [np.array([[0, 0], [0.1, 0], [0.1, 0.05], [0, 0.05]]),
            np.array([[0, 0], [0.05, 0], [0.05, 0.1], [0, 0.1]])]
    hull = _union_hull([_prism(a @ turn, top) for a in arms], (-0.06, -0.01, 0.0),
                       (0.1, 0.12, 0.07))
    P = build_patches(lines, hull)
    _exact(P, tris, 8)
    concave = [f for f in P.faces if abs(f.plane[2]) > 0.9]
    assert len(concave) == 2 and [len(f.polygon) for f in concave] == [6, 6]
    for f in concave:  # the L's area, 0.0075 m^2, over the plane's cosine to z
        area = 0.5 * np.linalg.norm(np.cross(f.polygon - f.polygon[0],
                                             np.roll(f.polygon, -1, 0) - f.polygon[0]).sum(0))
        assert area == pytest.approx(0.0075 / abs(f.plane[2]), rel=1e-6)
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


def test_unambiguous_faces_share_no_line_with_a_third_face():
    # Three seen faces: two polyhedral ones (their lines each in two faces), one whose
    # lines three faces claim (planes proposed through a curved surface), and an unseen
    # face; a triangle of each, and a strip (face -1). Only the first two are sure; a
    # mesh that does not know its triangles' faces is sure of none.
    from types import SimpleNamespace

    from graspsense.perception.faces.planes import Face

    faces = [Face(np.r_[0, 0, 1.0, 0], np.zeros((3, 3)), [0, 1], shared=2),
             Face(np.r_[1.0, 0, 0, 0], np.zeros((3, 3)), [1, 2, 3], shared=1),
             Face(np.r_[0, 1.0, 0, 0], np.zeros((3, 3)), [4, 5], shared=3),
             Face(np.r_[0, 0, -1.0, 0], np.zeros((3, 3)), [], seen=False)]

    class _Mesh(SimpleNamespace):  # the part of a PatchMesh unambiguous reads
        def __len__(self):
            return len(self.triangles)

    P = _Mesh(triangles=np.zeros((5, 3, 3)), faces=faces, face_id=np.array([0, 1, 2, 3, -1]))
    assert unambiguous(P).tolist() == [True, True, False, False, False]
    P.face_id = None
    assert not unambiguous(P).any()
