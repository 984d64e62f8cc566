"""modeling.base.limits: the ranges are well formed and the command line uses them."""

from graspsense.modeling.base import limits


def test_every_range_is_ordered_and_whole():
    for name, (lo, hi) in limits.OPTIONS.items():
        assert isinstance(lo, int) and isinstance(hi, int) and lo <= hi, name
    assert limits.option_range("views") == limits.OPTIONS["views"]


def test_image_bound_is_the_largest_size_option():
    # by hand: the largest frame allowed, 4096 x 4096, is the pixel bound
    assert limits.IMAGE_PIXELS == limits.OPTIONS["width"][1] * limits.OPTIONS["height"][1]
