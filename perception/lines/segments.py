"""Straight line segments in images (stage 1 of docs/design.md section 8): OpenCV's LSD.

:func:`detect_lines` runs the line segment detector with exposed parameters, drops
segments shorter than ``min_length`` pixels or weaker than ``min_contrast`` (the mean
intensity step across the segment), and describes each segment by its appearance: the
mean grey level on either side, sampled ``side_offset`` pixels off the line. Segments are
oriented so that the brighter side lies on the left of ``p0 -> p1`` (image axes: x right,
y down), which makes the side descriptors comparable between views.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LineParams", "Segments", "detect_lines", "to_gray"]


@dataclass(frozen=True)
class LineParams:
    """LSD and filter parameters (OpenCV's names and defaults for the first seven)."""

    scale: float = 0.8
    sigma_scale: float = 0.6
    quant: float = 2.0
    ang_th: float = 22.5
    log_eps: float = 0.0
    density_th: float = 0.7
    n_bins: int = 1024
    min_length: float = 12.0
    min_contrast: float = 8.0
    side_offset: float = 2.0
    samples: int = 9

    def __post_init__(self):
        if not (0 < self.scale <= 1 and self.min_length >= 0 and self.min_contrast >= 0):
            raise ValueError("LSD scale must be in (0, 1], min_length and min_contrast >= 0")


@dataclass
class Segments:
    """Line segments of one image.

    Attributes
    ----------
    p0, p1 : ndarray, shape (n, 2)
        Endpoints (pixels), brighter side on the left of p0 -> p1.
    left, right : ndarray, shape (n,)
        Mean grey level (0-255) on each side.
    """

    p0: np.ndarray
    p1: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def __len__(self) -> int:
        return len(self.p0)

    @property
    def length(self) -> np.ndarray:
        return np.linalg.norm(self.p1 - self.p0, axis=1)

    @property
    def contrast(self) -> np.ndarray:
        return self.left - self.right

    @property
    def direction(self) -> np.ndarray:
        d = self.p1 - self.p0
        return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)

    def homogeneous_lines(self) -> np.ndarray:
        """Image lines ``l`` (n, 3) with ``l . (x, y, 1) = 0``, normalised ``l0^2 + l1^2 = 1``."""
        a = np.c_[self.p0, np.ones(len(self))]
        b = np.c_[self.p1, np.ones(len(self))]
        lines = np.cross(a, b)
        return lines / np.maximum(np.linalg.norm(lines[:, :2], axis=1, keepdims=True), 1e-12)

    def subset(self, idx) -> Segments:
        return Segments(self.p0[idx], self.p1[idx], self.left[idx], self.right[idx])


def to_gray(image: np.ndarray) -> np.ndarray:
    """Grey image (H, W) uint8 from (H, W, 3) RGB or (H, W)."""
    img = np.asarray(image)
    if img.ndim == 3:
        if img.shape[2] != 3:
            raise ValueError(f"an RGB image must be (H, W, 3), got {img.shape}")
        w = np.array([0.299, 0.587, 0.114])
        img = np.clip(np.rint(img[..., :3].astype(np.float64) @ w), 0, 255)
    elif img.ndim != 2:
        raise ValueError(f"an image must be (H, W) or (H, W, 3), got {img.shape}")
    return img.astype(np.uint8)


def _sample(gray: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Bilinear samples of a grey image at points (..., 2), clamped to the image."""
    h, w = gray.shape
    x = np.clip(pts[..., 0], 0, w - 1.001)
    y = np.clip(pts[..., 1], 0, h - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    g = gray.astype(np.float64)
    return ((1 - fx) * (1 - fy) * g[y0, x0] + fx * (1 - fy) * g[y0, x0 + 1]
            + (1 - fx) * fy * g[y0 + 1, x0] + fx * fy * g[y0 + 1, x0 + 1])


def side_means(gray: np.ndarray, p0: np.ndarray, p1: np.ndarray, offset: float,
               samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean grey level left and right of segments (n, 2) -> (n,), (n,)."""
    d = p1 - p0
    n = np.linalg.norm(d, axis=1, keepdims=True)
    d = d / np.maximum(n, 1e-12)
    left_normal = np.c_[d[:, 1], -d[:, 0]]  # image y points down: (dy, -dx) is on the left
    t = (np.arange(samples) + 0.5) / samples
    pts = p0[:, None, :] + t[None, :, None] * (p1 - p0)[:, None, :]
    left = _sample(gray, pts + offset * left_normal[:, None, :]).mean(axis=1)
    right = _sample(gray, pts - offset * left_normal[:, None, :]).mean(axis=1)
    return left, right


def detect_lines(image: np.ndarray, params: LineParams | None = None) -> Segments:
    """Detect, filter, orient and describe line segments of one image.

    An image without lines gives an empty :class:`Segments`, not an error.
    """
    import cv2

    prm = params or LineParams()
    gray = to_gray(image)
    lsd = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD, prm.scale, prm.sigma_scale,
                                        prm.quant, prm.ang_th, prm.log_eps, prm.density_th,
                                        prm.n_bins)
    raw = lsd.detect(gray)[0]
    if raw is None or len(raw) == 0:
        e = np.zeros((0, 2))
        return Segments(e, e.copy(), np.zeros(0), np.zeros(0))
    s = raw.reshape(-1, 4).astype(np.float64)
    p0, p1 = s[:, :2], s[:, 2:]
    keep = np.linalg.norm(p1 - p0, axis=1) >= prm.min_length
    p0, p1 = p0[keep], p1[keep]
    left, right = side_means(gray, p0, p1, prm.side_offset, prm.samples)
    flip = left < right
    p0, p1 = np.where(flip[:, None], p1, p0), np.where(flip[:, None], p0, p1)
    left, right = np.where(flip, right, left), np.where(flip, left, right)
    strong = (left - right) >= prm.min_contrast
    return Segments(p0[strong], p1[strong], left[strong], right[strong])
