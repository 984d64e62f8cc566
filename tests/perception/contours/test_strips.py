"""perception.contours.strips: contour generators joined into surface triangles.

Reference: the ellipsoid of test_apparent (semi-axes 50, 30, 40 mm) seen from its masks;
a point's distance to the ellipsoid is measured along the scaled radius (for a point
``x`` near the surface, ``(|S x| - 1)`` times the local radius, first order), the
outward normal is ``S^2 x`` normalised.
"""

import numpy as np
import pytest
from support import SILHOUETTE_K, ellipsoid_mask, orbit_poses

from graspsense.perception.contours.apparent import path_neighbours
from graspsense.perception.contours.strips import contour_generators, contour_strips

AXES = (0.05, 0.03, 0.04)
K = np.array(SILHOUETTE_K)


def _off(points):
    S = 1 / np.asarray(AXES)
    r = np.linalg.norm(points * S, axis=1)
    return np.abs(r - 1) * np.linalg.norm(points / r[:, None], axis=1)


@pytest.fixture(scope="module")
def views():
    poses = orbit_poses(24)
    return poses, [ellipsoid_mask(X, AXES) for X in poses]


def test_strips_lie_on_the_ellipsoid_and_face_out(views):
    poses, masks = views
    s = contour_strips(K, poses, masks)
    assert len(s) > 500 and s.points > 1000
    d = _off(s.triangles.mean(axis=1))
    assert np.median(d) < 0.3e-3 and np.percentile(d, 95) < 1.0e-3
    c = s.triangles.mean(axis=1)
    g = c / np.asarray(AXES) ** 2
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    assert np.median(np.einsum("ij,ij->i", s.normals, g)) > 0.99
    assert np.all(np.einsum("ij,ij->i", s.normals, g) > 0)
    # counterclockwise from outside: the corners' order agrees with the normals
    tn = np.cross(s.triangles[:, 1] - s.triangles[:, 0], s.triangles[:, 2] - s.triangles[:, 0])
    assert np.all(np.einsum("ij,ij->i", tn, s.normals) > 0)
    # each prism height is at least a pixel's footprint (0.3 m / 600 px = 0.5 mm) and
    # holds most of the error
    assert s.uncertainty.min() >= 0.4e-3
    assert np.mean(d <= s.uncertainty) > 0.9
    # two sides of each triangle are sides of its quad, at most max_edge (8 mm) long
    edges = np.sort(np.linalg.norm(s.triangles - np.roll(s.triangles, 1, axis=1), axis=2))
    assert edges[:, 1].max() <= 8e-3


def test_the_order_of_the_views_does_not_matter(views):
    # shuffled, the views find their neighbours again: the same triangles (as a set)
    poses, masks = views
    perm = np.random.default_rng(0).permutation(len(poses))
    a = contour_strips(K, poses, masks)
    b = contour_strips(K, poses[perm], [masks[i] for i in perm])
    assert len(a) == len(b)
    ka = np.sort(np.round(a.triangles.mean(axis=1) * 1e6).astype(np.int64), axis=0)
    kb = np.sort(np.round(b.triangles.mean(axis=1) * 1e6).astype(np.int64), axis=0)
    assert np.array_equal(ka, kb)


def test_path_neighbours_of_two_circles():
    # 12 views at 25 degrees and 12 at 60, shuffled: each view's neighbours are the two
    # views 30 degrees round its own circle, all in one sense
    lo, hi = orbit_poses(12, elevation_deg=25.0), orbit_poses(12, elevation_deg=60.0)
    poses = np.concatenate([lo, hi])
    perm = np.random.default_rng(1).permutation(24)
    pairs = path_neighbours(poses[perm])
    inv = np.argsort(perm)
    for v, (b, a) in enumerate(pairs):
        orig, ob, oa = perm[v], perm[b], perm[a]
        assert orig // 12 == ob // 12 == oa // 12  # the same circle
        assert {(ob - orig) % 12, (oa - orig) % 12} == {1, 11}
    senses = {(perm[a] - perm[v]) % 12 for v, (b, a) in enumerate(pairs)}
    assert len(senses) == 1
    assert inv is not None


def test_views_too_far_apart_are_not_neighbours():
    # within 35 degrees of each other's optical axis only: 12 views 30 degrees apart are
    # each other's neighbours, 8 views 45 degrees apart are not; on an arc of three views
    # and one 90 degrees round, only the arc's middle view has both sides
    assert all(p is not None for p in path_neighbours(orbit_poses(12)))
    assert all(p is None for p in path_neighbours(orbit_poses(8)))
    arc = np.concatenate([orbit_poses(24)[:3], orbit_poses(4)[1:2]])
    pairs = path_neighbours(arc)
    assert pairs[1] in ((0, 2), (2, 0))
    assert pairs[0] is None and pairs[2] is None and pairs[3] is None


def test_an_empty_view_leaves_its_generator_out(views):
    poses, masks = views
    masks = list(masks)
    masks[5] = np.zeros_like(masks[5])
    gens, outlines, pairs = contour_generators(K, poses, masks)
    assert outlines[5] is None and gens[5] is None
    assert gens[pairs[5][0]] is None and gens[pairs[5][1]] is None  # their neighbour
    assert sum(g is not None for g in gens) == 21
    assert len(contour_strips(K, poses, masks)) > 0


def test_validation(views):
    poses, masks = views
    with pytest.raises(ValueError, match="step_px must be >= 1"):
        contour_generators(K, poses, masks, step_px=0)
    with pytest.raises(ValueError, match="one per pose"):
        contour_generators(K, poses, masks[:3])
