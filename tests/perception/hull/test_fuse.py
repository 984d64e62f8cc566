"""The model never worse than the visual hull: the hull's error bound, vision that
agrees with the hull, and the fusion of the two."""

import numpy as np
import pytest

from graspsense.modeling.base.geometry import triangle_normals
from graspsense.perception.hull.fuse import (
    StripRules,
    agree_with_hull,
    facing,
    fuse_with_hull,
    grazing_deg,
    hull_bound,
    hull_fields,
)
from graspsense.perception.hull.silhouettes import VoxelHull

VOX = 0.002
A, B, H = 0.02, 0.015, 0.02  # half length (x), half width (y), height (z) of the box, m


def _box_hull() -> VoxelHull:
    # voxel centres inside the box [-A, A] x [-B, B] x [0, H] are occupied (all on the grid)
    lo = np.array([-0.04, -0.04, 0.0])
    g = lo + VOX * np.stack(np.meshgrid(*[np.arange(k) for k in (41, 41, 26)],
                                        indexing="ij"), -1)
    occ = (np.abs(g[..., 0]) <= A + 1e-9) & (np.abs(g[..., 1]) <= B + 1e-9) & \
        (g[..., 2] <= H + 1e-9)
    return VoxelHull(lo, VOX, occ)


def _box_triangles():
    from graspsense.sim.objects import make_object

    return make_object(f"box:{2 * A},{2 * B},{H}").triangles


def _side_view():
    """A camera 0.3 m out along +x at the height of the box's top, looking along -x, and
    the box's silhouette in it (the projection of its eight corners, filled)."""
    import cv2

    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    X_WC = np.eye(4)
    # camera axes in the world: x_C = -y_W, y_C = -z_W, z_C (the view) = -x_W
    X_WC[:3, :3] = np.array([[0, 0, -1], [-1, 0, 0], [0, -1, 0]], dtype=float)
    X_WC[:3, 3] = [0.3, 0.0, H]
    corners = np.array([[x, y, z] for x in (-A, A) for y in (-B, B) for z in (0, H)])
    X_CW = np.linalg.inv(X_WC)
    p = corners @ X_CW[:3, :3].T + X_CW[:3, 3]
    uv = (p @ K.T)[:, :2] / p[:, 2:]
    mask = np.zeros((480, 640), np.uint8)
    cv2.fillPoly(mask, [cv2.convexHull(np.rint(uv).astype(np.int32))], 1)
    return K, X_WC, mask.astype(bool)


def _tri_at(c, n=(0.0, 0.0, 1.0), size=1e-3):
    """A small triangle centred on c (3,) facing n."""
    n = np.asarray(n, float)
    e1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    ang = np.array([0, 2 * np.pi / 3, 4 * np.pi / 3])
    return (np.asarray(c) + size * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2))[None]


def test_hull_bound_is_the_rays_extent_inside_the_hull():
    # The side view sees the top face edge-on: a point of the top is on its outline, and
    # its ray runs along the top, inside the hull from x = -A to x = A. At the top's
    # centre the farthest hull point on the ray is A away; at x = A/2 it is 1.5 A away
    # (to x = -A); each plus one voxel. The centre of the +x face is inside the
    # silhouette, on no outline: only the search's reach (and a voxel) bounds it.
    K, X_WC, mask = _side_view()
    tris = np.concatenate([_tri_at([0, 0, H]), _tri_at([A / 2, 0, H]),
                           _tri_at([A, 0, H / 2], n=(1, 0, 0))])
    b = hull_bound(_box_hull(), tris, K, [X_WC], [mask], reach=0.1)
    assert b[0] == pytest.approx(A + VOX, abs=1e-9)
    assert b[1] == pytest.approx(1.5 * A + VOX, abs=1e-9)
    assert b[2] == pytest.approx(0.1 + VOX, abs=1e-9)


def test_hull_bound_on_the_table_is_a_voxel():
    # The box's hull rests on the grid's floor: its bottom's half-way surface is at
    # z = -VOX/2. With no view's outline through it its bound is the reach; with the
    # table at z = 0 (within a voxel of every corner, facing down) it is the voxel
    # alone. A triangle there facing up, and one a voxel and a half above the table
    # facing down, are not on the table: the reach.
    tris = np.concatenate([_tri_at([A / 2, 0, -VOX / 2], n=(0, 0, -1)),
                           _tri_at([A / 2, 0, -VOX / 2], n=(0, 0, 1)),
                           _tri_at([A / 2, 0, 1.5 * VOX], n=(0, 0, -1))])
    free = hull_bound(_box_hull(), tris, np.eye(3), [], [], reach=0.1)
    on = hull_bound(_box_hull(), tris, np.eye(3), [], [], reach=0.1, table_z=0.0)
    assert free == pytest.approx([0.1 + VOX] * 3, abs=1e-9)
    assert on == pytest.approx([VOX, 0.1 + VOX, 0.1 + VOX], abs=1e-9)


def test_hull_bound_needs_a_mask_per_pose():
    K, X_WC, mask = _side_view()
    with pytest.raises(ValueError, match="one mask per pose, got 1 poses and 2 masks"):
        hull_bound(_box_hull(), _tri_at([0, 0, H]), K, [X_WC], [mask, mask])


def test_agree_with_hull_keeps_the_surface_and_drops_outside_and_deep_pieces():
    f = hull_fields(_box_hull())
    on_top = _tri_at([0, 0, H])                 # on the hull's surface
    above = _tri_at([0, 0, H + 0.01])           # 1 cm outside: nothing of the object
    through = _tri_at([0, 0, H / 2])            # 1 cm deep: a plane through the object
    shallow = _tri_at([0, 0, H - VOX])          # one voxel deep
    keep = agree_with_hull(np.concatenate([on_top, above, through, shallow]), f,
                           slack=1.5 * VOX, depth=2 * VOX)
    assert keep.tolist() == [True, False, False, True]
    with pytest.raises(ValueError, match="slack and depth must be >= 0 m"):
        agree_with_hull(on_top, f, slack=-1.0, depth=0.0)


def test_a_deep_piece_no_view_sees_edge_on_agrees():
    # A horizontal piece 1 cm deep (the top of a box under the excess of cones from above):
    # cameras 0.3 m out at 25 degrees of elevation see it 25 degrees from edge-on, beyond
    # the 20 allowed, so it agrees; cameras level with it see it edge-on (0 degrees), so
    # it contradicts their cones.
    f = hull_fields(_box_hull())
    deep = _tri_at([0, 0, H / 2])
    up = np.array([[0.0, 0.0, 1.0]])
    az = np.radians(np.arange(0, 360, 30))
    el = np.radians(25.0)
    above = np.c_[0.3 * np.cos(el) * np.cos(az), 0.3 * np.cos(el) * np.sin(az),
                  H / 2 + 0.3 * np.sin(el) + 0 * az]
    level = np.c_[0.3 * np.cos(az), 0.3 * np.sin(az), H / 2 + 0 * az]
    assert grazing_deg(deep.mean(1), up, above)[0] == pytest.approx(25.0)
    assert grazing_deg(deep.mean(1), up, level)[0] == pytest.approx(0.0, abs=1e-9)
    assert grazing_deg(deep.mean(1), up, np.zeros((0, 3)))[0] == 90.0
    kw = dict(slack=1.5 * VOX, depth=2 * VOX, normals=up, unseen_deg=20.0)
    assert agree_with_hull(deep, f, eyes=above, **kw).tolist() == [True]
    assert agree_with_hull(deep, f, eyes=level, **kw).tolist() == [False]


def test_signed_distance_to_the_hull_by_hand():
    # The box's top centres are at z = H, the first empty ones at H + VOX: the half-way
    # surface is at H + VOX/2. Over the middle of the top the signed distance is linear in
    # z between centres: VOX/2 at H, 0 at H + VOX/2, -VOX/2 at H + VOX, and at
    # H - 0.3 VOX, 0.3 of the way to the next centre in (1.5 VOX), 0.8 VOX.
    f = hull_fields(_box_hull())
    z = np.array([H, H + VOX / 2, H + VOX, H - 0.3 * VOX])
    got = f.signed(np.c_[0 * z, 0 * z, z])
    assert got == pytest.approx([VOX / 2, 0.0, -VOX / 2, 0.8 * VOX], abs=1e-12)


def test_a_deep_piece_must_face_a_view_and_stay_within_the_hull_s_bound():
    # A horizontal piece 1 cm deep, seen from 25 degrees up (unseen at 20): facing up it
    # agrees, as deep as the hull's bound allows (11 mm deep: a bound of 2 cm lets it, one
    # of 5 mm does not); facing down no camera sees its front, so neither being unseen nor
    # its face being sure keeps it.
    f = hull_fields(_box_hull())
    deep = _tri_at([0, 0, H / 2])
    az = np.radians(np.arange(0, 360, 30))
    el = np.radians(25.0)
    eyes = np.c_[0.3 * np.cos(el) * np.cos(az), 0.3 * np.cos(el) * np.sin(az),
                 H / 2 + 0.3 * np.sin(el) + 0 * az]
    up, down = np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]])
    kw = dict(slack=VOX / 2, depth=VOX, eyes=eyes, unseen_deg=20.0)
    assert agree_with_hull(deep, f, normals=up, **kw).tolist() == [True]
    assert agree_with_hull(deep, f, normals=up, bound=[0.02], **kw).tolist() == [True]
    assert agree_with_hull(deep, f, normals=up, bound=[0.005], **kw).tolist() == [False]
    assert agree_with_hull(deep, f, normals=down, **kw).tolist() == [False]
    assert agree_with_hull(deep, f, normals=down, sure=[True], **kw).tolist() == [False]
    # Sure of its face, it may be deep under the hull's unseen excess, but not deeper
    # than the hull's bound says the hull can be off (so not where no view is unseen).
    assert agree_with_hull(deep, f, normals=up, sure=[True], bound=[0.02],
                           **dict(kw, unseen_deg=90.0)).tolist() == [True]
    assert agree_with_hull(deep, f, normals=up, sure=[True], bound=[0.005],
                           **dict(kw, unseen_deg=90.0)).tolist() == [False]
    assert facing(deep.mean(1), up, eyes).tolist() == [True]
    assert facing(deep.mean(1), down, eyes).tolist() == [False]


def test_no_hole_opens_beside_a_vision_patch():
    # Vision saw half of the box's top (x <= 0); the hull gives the rest. Every point of
    # the true top is within a voxel (2 mm) of the model: a hull triangle gives way only
    # where all of its corners are within HOLE_GAP of the patch, or the inward rays from
    # its centroid and every corner meet it. (With 4 mm, and the centroid alone for both,
    # a point beside the patch's border was 3.4 mm from the model.)
    from graspsense.modeling.base.geometry import sample_surface
    from graspsense.perception.hull.mesh import distance_to_triangles

    half = np.array([[[-A, -B, H], [0.0, -B, H], [0.0, B, H]],
                     [[-A, -B, H], [0.0, B, H], [-A, B, H]]])
    m = fuse_with_hull(_Patches(half), _box_hull(), np.eye(3), [], [], target=300,
                       unseen_deg=90.0)
    assert (~m.from_hull).sum() == 2 and m.from_hull.any()
    top = np.array([[[-A, -B, H], [A, -B, H], [A, B, H]], [[-A, -B, H], [A, B, H], [-A, B, H]]])
    pts = sample_surface(top, 3000, np.random.default_rng(0))
    pts = pts[(np.abs(pts[:, 0]) < A - 2 * VOX) & (np.abs(pts[:, 1]) < B - 2 * VOX)]
    assert distance_to_triangles(pts, m.triangles).max() < VOX


class _Patches:
    """The part of a PatchMesh the fusion reads."""

    def __init__(self, tris, height=5e-4):
        self.triangles = np.asarray(tris, float)
        self.normals = triangle_normals(self.triangles)
        self.uncertainty = np.full(len(tris), height)
        self.faces, self.face_id = [], None  # no faces known: none unambiguous

    def __len__(self):
        return len(self.triangles)


def test_fusion_fills_the_missing_face_from_the_hull_and_drops_a_plane_through_it():
    box = _box_triangles()
    n = triangle_normals(box)
    seen = box[n[:, 1] < 0.9]  # perception missed the +y face ...
    # ... and proposed a plane through the middle of the box (z = H/2)
    wrong = np.array([[[-A, -B, H / 2], [A, -B, H / 2], [A, B, H / 2]]])
    # (no views: the edge-on exception is left out, as if every view grazed everything)
    m = fuse_with_hull(_Patches(np.concatenate([seen, wrong])), _box_hull(), np.eye(3),
                       [], [], target=300, unseen_deg=90.0)
    assert m.vision_dropped > 0
    # of the wrong plane only pieces within two voxels of the box's sides are left (there
    # a piece is as shallow as the surface), well under half of its area
    from graspsense.modeling.base.geometry import triangle_areas

    mid = m.triangles[~m.from_hull & (np.abs(m.triangles.mean(1)[:, 2] - H / 2) < 1e-9)
                      & (np.abs(m.normals[:, 2]) > 0.9)]
    c = mid.mean(1)
    assert np.all(np.minimum(A - np.abs(c[:, 0]), B - np.abs(c[:, 1])) <= 2 * VOX + 1e-9)
    assert triangle_areas(mid).sum() < 0.5 * triangle_areas(wrong).sum()
    # what the hull gives faces +y, where the face was missing (its rims bend a little)
    hn = m.normals[m.from_hull]
    assert m.from_hull.any() and np.median(hn[:, 1]) > 0.9
    assert np.all(m.triangles[m.from_hull].mean(1)[:, 1] > B - 0.004)
    # with every face seen the hull adds nothing; with no pose, its prisms are the reach
    full = fuse_with_hull(_Patches(box), _box_hull(), np.eye(3), [], [], target=300)
    assert not full.from_hull.any() and full.vision_dropped == 0
    assert np.allclose(m.uncertainty[m.from_hull], 0.12 + VOX)


def test_fusion_without_vision_is_the_hull_and_validates_its_sizes():
    m = fuse_with_hull(None, _box_hull(), np.eye(3), [], [], target=100)
    assert len(m) > 0 and m.from_hull.all()
    with pytest.raises(ValueError, match="piece and gap must be positive"):
        fuse_with_hull(None, _box_hull(), np.eye(3), [], [], piece=0.0)
    with pytest.raises(ValueError, match="slack_voxels and depth_voxels must be >= 0, got "
                                         "-0.5 and 1.0"):
        fuse_with_hull(None, _box_hull(), np.eye(3), [], [], slack_voxels=-0.5)


def test_contour_strips_replace_the_hull_they_lie_on_and_those_off_it_are_refused():
    # Strips on the box's -x face (the outlines' grazing points there) and one 8 mm off
    # the hull: the first are kept, marked from_contours, and the hull triangles within
    # StripRules.gap of them are dropped; the one off the hull is left out.
    from graspsense.perception.contours.strips import ContourStrips

    box = _box_triangles()
    face = box[triangle_normals(box)[:, 0] < -0.9]  # the -x face
    off = np.array([[[-A - 0.008, -B, 0.0], [-A - 0.008, B, 0.0], [-A - 0.008, 0.0, H]]])
    T = np.concatenate([face, off])
    strips = ContourStrips(T, triangle_normals(T), np.full(len(T), 6e-4), 12)
    plain = fuse_with_hull(None, _box_hull(), np.eye(3), [], [], target=300)
    m = fuse_with_hull(None, _box_hull(), np.eye(3), [], [], target=300, strips=strips,
                       strip_rules=StripRules(gap=VOX))
    assert m.from_contours.sum() == len(face)
    assert np.allclose(m.triangles[m.from_contours], face)
    assert np.allclose(m.uncertainty[m.from_contours], 6e-4)
    assert not (m.from_contours & m.from_hull).any()
    # no hull triangle is left within a voxel of the -x face (the rim's bend aside)
    hc = m.triangles[m.from_hull].mean(1)
    near = (hc[:, 0] < -A + 1e-3) & (np.abs(hc[:, 1]) < B - VOX) & \
        (hc[:, 2] > VOX) & (hc[:, 2] < H - VOX)
    pc = plain.triangles.mean(1)
    assert not near.any()
    assert ((pc[:, 0] < -A + 1e-3) & (np.abs(pc[:, 1]) < B - VOX) & (pc[:, 2] > VOX)
            & (pc[:, 2] < H - VOX)).any()  # the plain hull had them
    assert m.from_hull.sum() < plain.from_hull.sum()


def test_a_vision_plane_behind_the_contour_strips_gives_way():
    # Strips on the -x face; vision proposes the -x face itself (kept) and a plane 2.5 mm
    # inside it, facing the same way: 3.5 mm inside the hull's half-way surface (half a
    # voxel out of the face), which two voxels' depth lets the hull alone keep. With
    # StripRules.veto = 1.5 mm the plane behind the strips goes and the face stays.
    from graspsense.modeling.base.geometry import split_long_edges
    from graspsense.perception.contours.strips import ContourStrips

    box = _box_triangles()
    face = box[triangle_normals(box)[:, 0] < -0.9]
    inside = face + np.array([0.0025, 0.0, 0.0])
    small = split_long_edges(face, 3e-3)[0]  # strips are narrow: pieces of 3 mm
    strips = ContourStrips(small, triangle_normals(small), np.full(len(small), 6e-4), 12)
    for vision, kept in ((face, True), (inside, False)):
        m = fuse_with_hull(_Patches(vision), _box_hull(), np.eye(3), [], [], target=300,
                           unseen_deg=90.0, strips=strips, strip_rules=StripRules(veto=1.5e-3),
                           depth_voxels=2.0)
        mine = ~m.from_hull & ~m.from_contours
        assert mine.any() == kept
        plain = fuse_with_hull(_Patches(vision), _box_hull(), np.eye(3), [], [],
                               target=300, unseen_deg=90.0, strips=strips,
                               strip_rules=StripRules(veto=None), depth_voxels=2.0)
        assert (~plain.from_hull & ~plain.from_contours).any()  # no veto: kept either way
    assert m.vision_dropped >= len(inside)


def test_a_strip_on_a_polyhedron_s_face_is_left_out(monkeypatch):
    # Vision's -x face, its face unambiguous, and strips on it and on the +x face (which
    # vision did not see):
    # those within StripRules.redundant (2 mm) of the face are left out, the others stay.
    import graspsense.perception.hull.fuse as fu
    from graspsense.modeling.base.geometry import split_long_edges
    from graspsense.perception.contours.strips import ContourStrips

    box = _box_triangles()
    n = triangle_normals(box)
    face = box[n[:, 0] < -0.9]
    other = split_long_edges(box[n[:, 0] > 0.9], 3e-3)[0]
    small = split_long_edges(face, 3e-3)[0]
    T = np.concatenate([small, other])
    strips = ContourStrips(T, triangle_normals(T), np.full(len(T), 6e-4), 12)
    monkeypatch.setattr(fu, "unambiguous", lambda patches: np.ones(len(patches), bool))
    m = fuse_with_hull(_Patches(face), _box_hull(), np.eye(3), [], [], target=300,
                       unseen_deg=90.0, strips=strips)
    kept = m.triangles[m.from_contours]
    assert len(kept) == len(other) and np.allclose(kept, other)
    every = fuse_with_hull(_Patches(face), _box_hull(), np.eye(3), [], [], target=300,
                           unseen_deg=90.0, strips=strips,
                           strip_rules=StripRules(redundant=None))
    assert every.from_contours.sum() == len(T)


def _box_views(n=12, elev_deg=25.0):
    """n cameras 0.3 m from the box's mid-height, elev_deg up, looking at it; the box's
    silhouette in each and two images: a flat grey, and the top painted with a ramp
    (128 + 3 levels per mm of x) over sides of grey 60, each found by casting every
    pixel's ray at the box (slabs)."""
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    c = np.array([0.0, 0.0, H / 2])
    az, el = np.radians(np.arange(n) * 360.0 / n), np.radians(elev_deg)
    poses, masks, flat, ramp = [], [], [], []
    v, u = np.mgrid[0:480, 0:640]
    d_C = np.stack([(u - 320.0) / 500.0, (v - 240.0) / 500.0, np.ones(u.shape)], -1)
    lo, hi = np.array([-A, -B, 0.0]), np.array([A, B, H])
    for a in az:
        eye = c + 0.3 * np.array([np.cos(el) * np.cos(a), np.cos(el) * np.sin(a), np.sin(el)])
        z = (c - eye) / np.linalg.norm(c - eye)
        x = np.cross(z, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = np.c_[x, np.cross(z, x), z], eye
        d = d_C @ X[:3, :3].T
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - eye) / d, (hi - eye) / d
        t_in = np.minimum(t1, t2).max(-1)
        hit = t_in < np.maximum(t1, t2).min(-1)
        p = eye + t_in[..., None] * d
        top = hit & (np.abs(p[..., 2] - H) < 1e-9)
        poses.append(X)
        masks.append(hit)
        flat.append(np.where(hit, 100.0, 0.0))
        ramp.append(np.where(top, 128.0 + 3e3 * p[..., 0], np.where(hit, 60.0, 0.0)))
    return K, poses, masks, flat, ramp


def test_a_deep_piece_stays_only_where_the_views_prefer_it_to_the_hull():
    # A piece 6 mm under the box's top (7 mm under the hull's half-way surface, half a
    # voxel over the top), facing up, seen only from 25 degrees up (no view within 20
    # degrees of edge-on: the unseen rule lets it lie deep). Each view sees it through
    # the top, about 6 mm / tan(26 deg) = 12 mm toward the camera: with the ramp on the
    # top the views show 128 + 3 * 12 cos(a) levels about the piece, a spread of about
    # 1.48 * 36 * 0.71 = 38 levels (41 computed), against 7.7 at the hull's surface 7 mm
    # out (1 mm over the top): it goes. On a flat grey object both places show one grey:
    # a tie, which gives a piece of no known face to the hull and keeps one of an
    # unambiguous face. Without images nothing is tested.
    from graspsense.perception.faces.planes import Face

    K, poses, masks, flat, ramp = _box_views()
    piece = _tri_at([0.0, 0.0, H - 3 * VOX], size=1.5e-3)
    kw = dict(target=300, unseen_deg=20.0)
    plain = fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, **kw)
    same = fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=flat, **kw)
    seen = fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=ramp, **kw)
    assert (~plain.from_hull).sum() == 1 and (~same.from_hull).sum() == 0
    assert (~seen.from_hull).sum() == 0 and seen.vision_dropped == 1
    face = _Patches(piece)
    face.faces = [Face(np.r_[0, 0, 1.0, -H], np.zeros((3, 3)), [0, 1])]  # two lines
    face.face_id = np.array([0])
    sure = fuse_with_hull(face, _box_hull(), K, poses, masks, images=flat, **kw)
    assert (~sure.from_hull).sum() == 1
    # compared only from 10 mm deep, the piece faces the spread limit alone: it stays on
    # the flat grey (spread 0) and goes under the ramp (41)
    for images, kept in ((flat, 1), (ramp, 0)):
        m = fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=images,
                           compare_voxels=5.0, **kw)
        assert (~m.from_hull).sum() == kept
    # In the band (at most a voxel under the half-way surface) a piece more than half a
    # voxel deep is compared with the hull too: 0.8 mm under the top (1.8 mm deep) a
    # piece is seen 0.8 / tan(26 deg) = 1.6 mm off, a spread of about 5 levels (6.0
    # computed), against 7.7 at the hull's point 1.8 mm out: it stays. Held to the
    # spread of 3 from half a voxel down (photo_voxels=0.5) it goes; 0.8 mm over the top
    # (0.2 mm deep) it is not tested, though its views disagree as much (8 computed).
    band = np.concatenate([_tri_at([0.0, 0.0, H - 0.8e-3], size=1.5e-3),
                           _tri_at([0.01, 0.0, H + 0.8e-3], size=1.5e-3)])
    m = fuse_with_hull(_Patches(band), _box_hull(), K, poses, masks, images=ramp, **kw)
    assert (~m.from_hull).sum() == 2
    m = fuse_with_hull(_Patches(band), _box_hull(), K, poses, masks, images=ramp,
                       photo_voxels=0.5, **kw)
    v = m.triangles[~m.from_hull].mean(axis=1)
    assert len(v) == 1 and v[0] == pytest.approx([0.01, 0.0, H + 0.8e-3])
    with pytest.raises(ValueError, match="photo, photo_voxels and compare_voxels must be >= 0 "
                                         "with one image per pose, got 3.0, 1.0, 0.5 and 2 "
                                         "images for 12"):
        fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=flat[:2], **kw)
    with pytest.raises(ValueError, match="got -1.0, 1.0, 0.5 and 12 images"):
        fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=flat,
                       photo=-1.0, **kw)
    with pytest.raises(ValueError, match="got 3.0, nan, 0.5 and 12 images"):
        fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=flat,
                       photo_voxels=float("nan"), **kw)
    with pytest.raises(ValueError, match="got 3.0, 1.0, -0.5 and 12 images"):
        fuse_with_hull(_Patches(piece), _box_hull(), K, poses, masks, images=flat,
                       compare_voxels=-0.5, **kw)
