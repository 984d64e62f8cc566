"""perception.lines.segments: LSD segments at known positions, orientation, filters."""

import cv2
import numpy as np
import pytest

from graspsense.perception.lines.segments import LineParams, Segments, detect_lines, to_gray


def _rectangle_image():
    img = np.full((120, 160), 40, np.uint8)
    cv2.rectangle(img, (30, 30), (120, 90), 200, -1)  # filled: pixels 30..120 x 30..90
    return img


def test_rectangle_edges_are_found_where_drawn():
    s = detect_lines(_rectangle_image())
    assert len(s) == 4
    # the intensity step lies between pixel 29 and 30 (and 120 and 121...): at x = 29.5 etc.
    for p0, p1 in zip(s.p0, s.p1, strict=True):
        mid = (p0 + p1) / 2
        on_vertical = min(abs(mid[0] - 29.5), abs(mid[0] - 120.5)) < 1.0
        on_horizontal = min(abs(mid[1] - 29.5), abs(mid[1] - 90.5)) < 1.0
        assert on_vertical or on_horizontal
    # the steps span 61 and 91 px between the corners; LSD stops about a pixel short of
    # each corner, where the gradient turns and belongs to neither side
    np.testing.assert_allclose(sorted(s.length), [61, 61, 91, 91], atol=3.0)
    assert np.all(np.array(sorted(s.length)) <= [61, 61, 91, 91])
    # oriented bright-left: the left side is the rectangle (200), the right the background
    np.testing.assert_allclose(s.left, 200, atol=1)
    np.testing.assert_allclose(s.right, 40, atol=1)
    assert np.all(s.contrast > 150)


def test_homogeneous_lines_pass_through_the_endpoints():
    s = detect_lines(_rectangle_image())
    L = s.homogeneous_lines()
    for pts in (s.p0, s.p1):
        np.testing.assert_allclose(np.einsum("ij,ij->i", L, np.c_[pts, np.ones(len(s))]), 0,
                                   atol=1e-9)


def test_filters_and_empty_images():
    img = _rectangle_image()
    assert len(detect_lines(img, LineParams(min_length=80))) == 2  # only the long sides
    assert len(detect_lines(img, LineParams(min_contrast=200))) == 0
    empty = detect_lines(np.zeros((50, 50, 3), np.uint8))
    assert isinstance(empty, Segments) and len(empty) == 0


def test_gray_conversion_and_validation():
    rgb = np.zeros((4, 4, 3), np.uint8)
    rgb[..., 1] = 100
    assert to_gray(rgb)[0, 0] == round(0.587 * 100)
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        to_gray(np.zeros((4, 4, 4)))
    with pytest.raises(ValueError, match=r"\(H, W\) or"):
        to_gray(np.zeros(4))
    with pytest.raises(ValueError, match="scale"):
        LineParams(scale=0)
