"""planning.planar.placement: the slide and the placed restart, on the true geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspsense.planning.planar.placement import relocate, slide
from graspsense.planning.planar.problem import Constraints


def _fxfy_square():
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.tasks import parse_task

    return PlanarProblem(make_contour("square"), ContactModel("frictionless"),
                         parse_task("fx,fy"))


def test_relocate_lifts_a_redundant_contact_onto_the_missing_side():
    # By hand. The square (side 2, u = 0 at the +x edge's midpoint, each edge 2 long),
    # frictionless unit normals, the task fx, fy at +-1. Contacts at u = 0 (+x edge,
    # pushes -x) and u = 4, 4.5 (-x edge, push +x): fx has beta+ = 2, beta- = -1
    # (covered), fy nothing, so the uncovered error is 1^2 + 1^2 = 2.
    # - Lifting a +x pusher onto the +y or -y edge keeps fx covered and covers one side
    #   of fy: 1.
    # - Lifting the only -x pusher (contact 0) uncovers fx- as it covers one fy side: 2.
    # The first grid position on an edge of fy is u = 1 + 1/64 (positions (k + 1/2) 8/256,
    # k = 32), on the +y edge (inward normal -y).
    p = _fxfy_square()
    us = [0.0, 4.0, 4.5]
    assert p.evaluate(us).residual2 == pytest.approx(2.0)
    move = relocate(p, us)
    assert (move.contact, move.u, move.residual2) == (1, pytest.approx(1 + 1 / 64), 1.0)
    assert relocate(p, us, exclude=(1,)).contact == 2
    rest = relocate(p, us, exclude=(1, 2))
    assert rest.contact == 0 and rest.residual2 == pytest.approx(2.0)
    assert relocate(p, us, exclude=(0, 1, 2)) is None


def test_relocate_respects_inaccessible_surface():
    # the +y and -y edges (u in (1, 3) and (5, 7)) closed: no move covers fy any more, so
    # the best is a move that leaves the error as it is (a +x pusher along its own edge)
    p = _fxfy_square()
    p.constraints = Constraints(8.0, [(1.0, 3.0), (5.0, 7.0)])
    move = relocate(p, [0.0, 4.0, 4.5])
    assert move.residual2 == pytest.approx(2.0)
    assert p.constraints.allows(move.u, move.contact)


@given(st.integers(0, 40), st.lists(st.floats(0.0, 0.999), min_size=3, max_size=3))
def test_relocate_is_the_brute_force_best_single_move(seed, fractions):
    # reference: every (contact, grid position) grasp evaluated on its own with the full
    # grasp evaluation (extents summed from all generators afresh)
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.tasks import parse_task

    p = PlanarProblem(make_contour(f"randpoly:{seed}"), ContactModel("friction"),
                      parse_task("hypercube"))
    us = np.array(fractions) * p.length
    move = relocate(p, us, samples=32)
    grid = (np.arange(32) + 0.5) * p.length / 32
    best = np.inf
    for j in range(3):
        for u in grid:
            if abs((u - us[j] + p.length / 2) % p.length - p.length / 2) <= p.length / 64:
                continue  # its own place is not a move
            trial = us.copy()
            trial[j] = u
            best = min(best, p.evaluate(trial, with_efficiency=False).residual2)
    trial = us.copy()
    trial[move.contact] = move.u
    assert move.residual2 == pytest.approx(best, abs=1e-9)
    assert p.evaluate(trial, with_efficiency=False).residual2 == pytest.approx(best, abs=1e-9)


def test_slide_carries_a_contact_round_a_corner_onto_the_missing_side():
    # The hand-worked grasp above: uncovered error 2 (fy on both sides). 63 positions a
    # side (odd, so that none lands on a corner: the step 2/63 does not divide 1).
    # - Reach a quarter of the perimeter (2): contact 1 (u = 4, the -x edge's middle,
    #   corners at 3 and 5) slides past u = 5 onto the -y edge (inward normal +y) and
    #   covers fy+: error 1, first at k = 32, u = 4 + 64/63. Sliding back past u = 3 onto
    #   the +y edge ties (1) and so does contact 2 (u = 4.5): the first found is kept.
    #   Contact 0 is the only -x pusher: off its edge it uncovers fx- (error 2, no gain).
    # - Reach 0.1 (0.8): contact 1 reaches neither corner (3.2 to 4.8); contact 2 reaches
    #   5.3, first past 5 at k = 40, u = 4.5 + 32/63.
    # - Reach 0.05 (0.4): no contact reaches another edge, nothing lowers the error.
    p = _fxfy_square()
    us = [0.0, 4.0, 4.5]
    move = slide(p, us, reach=0.25, samples=63)
    assert (move.contact, move.u, move.residual2) == (1, pytest.approx(4 + 64 / 63), 1.0)
    move = slide(p, us, reach=0.1, samples=63)
    assert (move.contact, move.u, move.residual2) == (2, pytest.approx(4.5 + 32 / 63), 1.0)
    assert slide(p, us, reach=0.05, samples=63) is None
    # a covered grasp has nothing to lower: one pusher on each of the four edges
    assert p.evaluate([0.0, 2.0, 4.0, 6.0]).residual2 == 0.0
    assert slide(p, [0.0, 2.0, 4.0, 6.0]) is None


def test_slide_does_not_cross_inaccessible_surface():
    # An arc (4.7, 4.9) closed: contacts 1 and 2 can no longer slide past u = 5, which a
    # relocation would jump; contact 1 still slides the other way onto the +y edge (first
    # below u = 3 at k = 32, u = 4 - 64/63). With the +y and -y edges closed as well no
    # slide lowers the error.
    p = _fxfy_square()
    p.constraints = Constraints(8.0, [(4.7, 4.9)])
    move = slide(p, [0.0, 4.0, 4.5], reach=0.25, samples=63)
    assert (move.contact, move.u, move.residual2) == (1, pytest.approx(4 - 64 / 63), 1.0)
    p.constraints = Constraints(8.0, [(1.0, 3.0), (5.0, 7.0)])
    assert slide(p, [0.0, 4.0, 4.5], reach=0.25, samples=63) is None


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 40), st.lists(st.floats(0.0, 0.999), min_size=3, max_size=3),
       st.sampled_from([0.05, 0.25, 0.5]))
def test_slide_is_the_brute_force_best_move_within_reach(seed, fractions, reach):
    # reference: every contact at each of the 16 positions a side, each grasp evaluated
    # on its own with the full grasp evaluation; a move is kept only if it lowers the
    # error, and it stays within reach along the contour
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.tasks import parse_task

    p = PlanarProblem(make_contour(f"randpoly:{seed}"), ContactModel("friction"),
                      parse_task("hypercube"))
    us = np.array(fractions) * p.length
    here = p.evaluate(us, with_efficiency=False).residual2
    move = slide(p, us, reach=reach, samples=16)
    best = here
    for j in range(3):
        steps = np.arange(1, 17) * reach * p.length / 16
        for u in us[j] + np.r_[steps, -steps]:
            trial = us.copy()
            trial[j] = u % p.length
            best = min(best, p.evaluate(trial, with_efficiency=False).residual2)
    if move is None:
        assert best >= here * (1 - 1e-9)
        return
    assert move.residual2 == pytest.approx(best, abs=1e-9) and move.residual2 < here
    trial = us.copy()
    trial[move.contact] = move.u
    assert p.evaluate(trial, with_efficiency=False).residual2 == pytest.approx(move.residual2)
    gap = abs((move.u - us[move.contact] + p.length / 2) % p.length - p.length / 2)
    assert gap <= reach * p.length + 1e-9


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"reach": 0.0}, r"reach must be in \(0, 0.5\] of the perimeter, got 0.0"),
    ({"reach": 0.6}, r"reach must be in \(0, 0.5\] of the perimeter, got 0.6"),
    ({"samples": 0}, "samples must be a whole number >= 1, got 0"),
    ({"samples": 2.5}, "samples must be a whole number >= 1, got 2.5"),
])
def test_slide_refuses_settings_out_of_range(kwargs, match):
    with pytest.raises(ValueError, match=match):
        slide(_fxfy_square(), [0.0, 4.0, 4.5], **kwargs)
