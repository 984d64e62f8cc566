"""perception.lines.lines3d: planes, pairwise and multi-view triangulation, tracks."""

import numpy as np
import pytest

from graspsense.perception.dataset.runs import CameraModel
from graspsense.perception.lines.lines3d import (
    backproject_plane,
    chain_tracks,
    fit_envelope,
    fit_line,
    grow_tracks,
    triangulate_pair,
)
from graspsense.perception.lines.segments import Segments
from graspsense.sim.camera import orbit

CAM = CameraModel.from_fov(50, 640, 480)
POSES = orbit([0, 0, 0.03], 0.4, 8, (25,))[:5]  # 45 degrees apart
LINE = np.array([[0.05, -0.03, 0.04], [0.05, 0.03, 0.04]])


def _seg(X, ends):
    Xc = np.linalg.inv(X)
    px = CAM.project(ends @ Xc[:3, :3].T + Xc[:3, 3])
    return Segments(px[:1], px[1:], np.array([200.0]), np.array([50.0]))


def test_backprojected_plane_contains_the_line_and_the_camera():
    s = _seg(POSES[0], LINE)
    pl = backproject_plane(CAM.K, POSES[0], s.homogeneous_lines())[0]
    np.testing.assert_allclose(LINE @ pl[:3] + pl[3], 0, atol=1e-9)
    assert abs(POSES[0][:3, 3] @ pl[:3] + pl[3]) < 1e-9


def test_pair_and_multi_view_triangulation_recover_the_line():
    s0, s1 = _seg(POSES[0], LINE), _seg(POSES[1], LINE)
    tri = triangulate_pair(CAM.K, POSES[0], POSES[1], np.r_[s0.p0, s0.p1],
                           s1.homogeneous_lines()[0])
    np.testing.assert_allclose(tri, LINE, atol=1e-9)
    segs = [_seg(X, LINE) for X in POSES[:4]]
    L = fit_line(CAM.K, list(POSES[:4]), [np.r_[s.p0, s.p1] for s in segs],
                 [s.homogeneous_lines()[0] for s in segs], [(k, 0) for k in range(4)])
    ends = L.endpoints if L.endpoints[0] @ [0, 1, 0] < 0 else L.endpoints[::-1]
    np.testing.assert_allclose(ends, LINE, atol=1e-9)
    assert L.plane_residual < 1e-9 and L.spread < 1e-9 and abs(L.length - 0.06) < 1e-9


def test_chain_tracks():
    pm = {(0, 1): np.array([[0, 2], [1, 0]]), (1, 2): np.array([[2, 1]]),
          (2, 3): np.array([[1, 0]])}
    assert chain_tracks(pm) == [[(0, 0), (1, 2), (2, 1), (3, 0)], [(0, 1), (1, 0)]]
    assert chain_tracks(pm, min_views=3) == [[(0, 0), (1, 2), (2, 1), (3, 0)]]


def test_grow_tracks_cuts_a_jump_to_another_edge():
    other = LINE + [0.0, 0.0, -0.04]  # a parallel edge 4 cm lower
    segs = [_seg(X, LINE) for X in POSES[:3]] + [_seg(X, other) for X in POSES[3:5]]
    pm = {(k, k + 1): np.array([[0, 0]]) for k in range(4)}
    lines = grow_tracks(CAM.K, list(POSES), segs, pm, min_views=2)
    assert len(lines) == 2
    assert sorted(len(L.views) for L in lines) == [2, 3]
    for L in lines:
        true = LINE if len(L.views) == 3 else other
        assert np.min(np.abs(L.endpoints[:, 2] - true[0, 2])) < 1e-9


def test_stages_one_to_three_on_a_rendered_l_prism(tmp_path):
    # end to end on real renders: lines, epipolar matches, consistent tracks, 3-D lines;
    # the lines that lie on the object must sit on its true creases
    from graspsense.perception.dataset.runs import read_frames, read_ground_truth
    from graspsense.perception.evaluation import point_segment_distance, true_creases
    from graspsense.perception.lines.matching import fundamental, match_segments
    from graspsense.perception.lines.segments import detect_lines
    from graspsense.sim.record import render_run

    render_run("lshape", tmp_path / "run", views=24, size=(640, 480), seed=0)
    cam, frames = read_frames(tmp_path / "run")
    gt = read_ground_truth(tmp_path / "run")
    segs = [detect_lines(f.image) for f in frames]
    pm = {(i, i + 1): match_segments(fundamental(cam.K, frames[i].X_WC, frames[i + 1].X_WC),
                                     segs[i], segs[i + 1]) for i in range(len(frames) - 1)}
    lines = grow_tracks(cam.K, [f.X_WC for f in frames], segs, pm)
    tris = gt["triangles"] @ gt["X_WO"][:3, :3].T + gt["X_WO"][:3, 3]
    lo, hi = tris.reshape(-1, 3).min(0) - 0.01, tris.reshape(-1, 3).max(0) + 0.01
    on_obj = [L for L in lines if np.all((L.endpoints.mean(0) > lo) & (L.endpoints.mean(0) < hi))]
    edges = true_creases(tris)
    d = np.array([point_segment_distance(L.endpoints, edges).max() for L in on_obj])
    diag = np.linalg.norm(np.ptp(tris.reshape(-1, 3), axis=0))
    assert len(on_obj) >= 20
    assert np.median(d) < 2e-3 and np.mean(d < 0.02 * diag) >= 0.75


R_CYL, C_CYL = 0.03, np.array([0.01, 0.02])


def _contour(X, side=1.0):
    """The occluding contour of a vertical cylinder (radius R_CYL about C_CYL, z from 0 to
    0.05) seen from camera X: the tangent from the camera centre, one side."""
    e = X[:3, 3][:2] - C_CYL
    d = np.linalg.norm(e)
    ang = np.arctan2(e[1], e[0]) + side * np.arccos(R_CYL / d)
    foot = C_CYL + R_CYL * np.array([np.cos(ang), np.sin(ang)])
    return np.array([[*foot, 0.0], [*foot, 0.05]]), foot


ORBIT = orbit([0, 0, 0.03], 0.4, 16, (25,))[:6]  # 22.5 degrees apart


def _contour_views(poses):
    segs = [_seg(X, _contour(X)[0]) for X in poses]
    return ([np.r_[s.p0, s.p1] for s in segs], [s.homogeneous_lines()[0] for s in segs],
            segs)


def test_the_envelope_of_a_circles_tangents_gives_its_radius_and_contact_points():
    # every view's contour plane is tangent to the cylinder: the least-squares circle
    # tangent to the planes across their common direction is the cylinder's section
    sp, ln, _ = _contour_views(ORBIT)
    E = fit_envelope(CAM.K, list(ORBIT), sp, ln, [(k, 0) for k in range(len(ORBIT))])
    assert E.radius == pytest.approx(R_CYL, abs=1e-9) and E.plane_residual < 1e-9
    assert abs(abs(E.direction[2]) - 1) < 1e-9
    np.testing.assert_allclose(E.centre[:2], C_CYL, atol=1e-9)
    for X, g in zip(ORBIT, E.generators, strict=True):  # the contact generator per view
        np.testing.assert_allclose(g[:, :2], np.tile(_contour(X)[1], (2, 1)), atol=1e-9)
        np.testing.assert_allclose(np.sort(g[:, 2]), [0.0, 0.05], atol=1e-9)


def test_a_crease_is_an_envelope_of_radius_zero_and_few_views_give_none():
    segs = [_seg(X, LINE) for X in POSES]
    sp, ln = [np.r_[s.p0, s.p1] for s in segs], [s.homogeneous_lines()[0] for s in segs]
    E = fit_envelope(CAM.K, list(POSES), sp, ln, list(range(5)))
    assert E.radius < 1e-9
    assert fit_envelope(CAM.K, list(POSES[:3]), sp[:3], ln[:3], [0, 1, 2]) is None


def test_grow_tracks_keeps_a_sliding_contour_as_an_envelope():
    _, _, segs = _contour_views(ORBIT)
    pm = {(k, k + 1): np.array([[0, 0]]) for k in range(len(ORBIT) - 1)}
    (E,) = grow_tracks(CAM.K, list(ORBIT), segs, pm)
    assert E.generators is not None and len(E.views) == len(ORBIT)
    assert E.radius == pytest.approx(R_CYL, abs=1e-9)
    # the same track as a fixed feature is not kept: no line fits three of its planes
    assert grow_tracks(CAM.K, list(ORBIT), segs, pm, envelope_views=99) == []


def test_chain_tracks_prefers_successive_frames_and_bridges_a_gap():
    # segment 0 of frame 1 has no successor in frame 2: the (1, 3) match bridges it, but
    # a (0, 2) match never steals frame 2's segment from the successive chain 1 -> 2
    pm = {(0, 1): np.array([[0, 0]]), (1, 2): np.array([[1, 0]]),
          (0, 2): np.array([[0, 0]]), (1, 3): np.array([[0, 0]])}
    assert chain_tracks(pm) == [[(0, 0), (1, 0), (3, 0)], [(1, 1), (2, 0)]]
