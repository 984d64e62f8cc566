"""planning.spatial.reach: the hand's reach as contact ranges."""

import numpy as np

from graspsense.modeling.hand import HandSpec
from graspsense.planning.spatial.reach import FingerReach, reach


def _ring(z, degrees, r=0.04):
    a = np.radians(degrees)
    return np.c_[r * np.cos(a), r * np.sin(a), np.full(len(a), z)], \
        -np.c_[np.cos(a), np.sin(a), np.zeros(len(a))]


def test_contacts_under_the_fingers_are_reachable_and_far_off_ones_are_not():
    # a 4 cm radius ring under a palm of radius 5 cm: each finger reaches almost straight
    # down, so it barely swings sideways: 120 degrees apart reaches, 10 degrees off not
    p, n = _ring(0.03, [17, 137, 257])
    r = reach(p, n)
    assert r.reachable and r.worst_residual < 1e-6
    assert sorted(r.assignment.tolist()) == [0, 1, 2]
    p2, n2 = _ring(0.03, [17, 147, 247])
    bad = reach(p2, n2)
    assert not bad.reachable and bad.worst_residual > 1e-3


def test_finger_reach_keeps_contacts_where_their_finger_reaches():
    hand = HandSpec()
    p, n = _ring(0.03, [0, 120, 240])
    r = reach(p, n, hand)
    fr = FingerReach(hand, r)
    for j in range(3):
        assert fr(j, p[j:j + 1], n[j:j + 1])[0]
    # a small move along the surface stays reachable; the far side of the object does not
    q, m = _ring(0.032, [2])
    assert fr(0, q, m)[0]
    far, fm = _ring(0.03, [180])
    assert not fr(0, far, fm)[0]
    assert not fr(7, p[:1], n[:1])[0]  # no finger holds contact 7
