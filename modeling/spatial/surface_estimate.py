"""A local surface estimate that fuses a touch into the patch model (docs/design.md
section 8): a Gaussian process on the surface's offset along the touch normal, in a window
around the touch.

The patches near a touch are the prior: their planes are the prior mean of the surface,
and a prism of height ``h`` claims ``h = k sigma`` (``k = SIGMAS``, two standard
deviations: about 95% of the true surface inside). The offset field ``delta(x)`` of the
surface along the measured outward normal ``n`` has the squared-exponential covariance

    cov(delta(x), delta(x')) = s(x) s(x') rho(|x - x'|),   rho(d) = exp(-d^2 / (2 l^2)),

with ``s`` the prior standard deviation, ``l`` the length scale and distances taken
across ``n`` (along the surface: the offset itself is what is unknown). A touch observes the
offset at its point ``p``: the residual ``r`` (signed distance, along ``n``, from the
model's surface to ``p``) with the probe's noise ``sigma_t``. Vision's facets are
separate estimates (vision fits each face on its own), so each takes its own residual
``r_k``, the distance along ``n`` at which its plane passes ``p``. The hull's triangles
and touch-born pieces are one surface meshed finely, not separate estimates: each takes
the residual measured on that surface at the touch, where the touch's line crosses it
(the nearest such crossing), else ``r`` (a triangle's own plane, carried a centimetre
over a curved surface to ``p``, passes millimetres from it). A crossing is the surface at
the touch only if no patch lies nearer the touch than half its distance along the line:
else the line passed through a seam between pieces or past an edge and met a surface
behind, and the nearest patch's plane gives the residual (on random:391, a development
object, a crossing 12.3 mm behind a seam with pieces 0.7 mm from the touch had pushed a
window of right hull pieces 12 mm out). A vision facet crossed nearer is another
estimate, over their surface or under it, and its residual is its own.
A vision facet the touch does not lie on sees its own offset at ``p`` only through its
plane carried there, off by its tilt as far as it is carried (its distance from ``p``
times the tangent of its normal's angle to ``n``: nothing for a parallel face,
millimetres for the next facet of a curved surface); that adds to the noise of its
observation, ``sigma_k^2 = sigma_t^2 + carried^2``, so a facet tilted to the touch moves
little. (With the touch's noise alone, on random:251 three exact fingertip contacts
moved facets 1-2 cm from them by up to 2.4 mm and left the whole model 2.3% worse; with
the residual measured at the touch for every facet beside it, right facets beside a hull
triangle far off moved with it, and random:194's model came out 10% worse, not 13%
better.) Each patch keeps its own prior. The posterior is the textbook one-observation
update:

    mean shift   delta(x) = s_p^2 rho(|x - p|) / (s_p^2 + sigma_k^2) * r_k
    variance     s(x)^2 - (s(x) s_p rho(|x - p|))^2 / (s_p^2 + sigma_k^2)

(the shift uses ``s_p`` at every point of a patch, so that a corner shared by two of its
pieces moves once).

What happens to the model:

1. the *window*: the patches within ``window x l`` of ``p`` whose normals agree with ``n``
   (within ``agree_deg``) and whose planes pass within ``gate`` prism heights of ``p``; a
   vision facet's ``l`` is at least its circumradius (``facet``), a hull triangle's or a
   touch-born one's the base ``length``;
2. they are *subdivided* (each into four by its edges' midpoints, again where a piece
   still reaches into the window and is longer than ``piece``), so that the change stays
   local;
3. every corner moves by ``delta(x) n``: toward the touch, fully at the touch, less with
   distance, never past it;
4. each piece's prism height becomes ``k`` times its posterior standard deviation at its
   corner farthest from ``p``: small where the touch says something, the prior's beyond.

A touch outside its patch's prism shows that the prior claimed too much there: within the
window the prior is widened to ``|r| rho / k`` (the evidence, as far as it reaches), so
that the posterior's prisms are honest, not the vision's claim; and a model off by
``|r|`` is off over at least that much around, so the length scale (and with it the
window and the pieces) is at least ``|r|``: the correction is a bump no steeper than the
kernel's own slope.

*Right or off.* The errors of a model are not one Gaussian: most of vision's facets lie
within a few tenths of a millimetre of the truth, a few are off by as much as their prism
allows, and the hull's triangles are right on the object's flat sides and off at its
concavities (on the 40 development runs of the loop, vision's patches were a median
0.31 mm off under prisms of 1.5 mm, the hull's 0.68 mm under 9 mm). Each window patch is
therefore either *right*, within the least prism any patch claims (``right_height``, the
cameras' floor ``MIN_PRISM``: ``a = min(right_height, h) / k``), with prior probability
``right``, or *off* as its prism says (``s_p``). The touch's residual weighs the two:

    P(right | r) = right N(r; a^2 + sigma_t^2) / (right N(r; a^2 + sigma_t^2)
                   + (1 - right) N(r; s_p^2 + sigma_t^2)),

the shift is the mixture's mean, ``(P g_a + (1 - P) g_s) r rho`` with
``g_c = c^2 / (c^2 + sigma_t^2)``, and the spread is bounded from above by the off
posterior's plus the two means' disagreement, ``v_s + P (1 - P) ((g_a - g_s) r rho)^2``
(the right posterior's own spread is the smaller), and never above the prior's; the two
terms are taken where each is largest on a piece, its farthest corner from the touch and
its nearest. So a residual within the probe's noise of a patch that is likely right
moves it little (a touch 0.4 mm off a facet that was 0.1 mm from the truth had moved the
whole facet by 0.3 mm), one far beyond it moves the patch as the single Gaussian does,
and nothing is claimed that the mixture does not hold. ``right = 0`` is the single
Gaussian above. (For a vision facet beside the touch, read ``sigma_k`` for ``sigma_t``
throughout, and ``r_k`` for ``r``.)

Successive touches compose: each uses the current pieces and heights as its prior (the
cross-covariance that a full process would carry between touches is dropped, which makes
nearby second touches slightly over-confident). The cost depends on the window, not on the
model's size, bar one vectorised distance test over every patch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.geometry import point_triangle_distance
from graspsense.modeling.base.rays import TrianglePlanes
from graspsense.modeling.base.tolerances import MIN_PRISM
from graspsense.modeling.spatial.patches import PatchModel

__all__ = ["LocalEstimate", "SIGMAS", "kernel", "posterior_std", "subdivide_near",
           "fuse_touch"]

#: a prism height is this many standard deviations of the surface's offset
SIGMAS = 2.0


@dataclass(frozen=True)
class LocalEstimate:
    """The estimate's settings.

    Attributes
    ----------
    length : float
        Length scale ``l`` of the covariance (m).
    window : float
        The window's radius, in length scales: the kernel there is ``exp(-window^2 / 2)``
        (4.4% at 2.5).
    piece : float or None
        Longest edge (m) of a piece inside the window, at the base length scale (it
        scales with a patch's own); None: ``length / 2``.
    facet : float
        A vision facet's length scale is at least this many times its circumradius: a
        plane fitted to a whole face errs alike across it, where a hull triangle laid
        over a curved surface is right only near its corners. 0: every patch at
        ``length``.
    gate : float
        A patch takes part only when the touch lies within ``gate`` times its prism
        height of its plane (``gate x SIGMAS`` of its standard deviations): a touch
        farther off is on another surface (a parallel face across a notch), and the
        caller's other rules take it.
    max_pieces : int
        At most this many pieces per subdivided patch (the splitting stops a level early
        rather than exceed it).
    right : float
        Prior probability that a patch lies where it is, within ``right_height``, and not
        off as far as its prism allows (module doc, "Right or off"); 0: one Gaussian.
    right_height : float
        The prism height (m, ``SIGMAS`` standard deviations) of a patch that is right.
    """

    length: float = 0.005
    window: float = 2.5
    piece: float | None = None
    facet: float = 1.0
    gate: float = 2.0
    max_pieces: int = 1024
    right: float = 0.5
    right_height: float = MIN_PRISM

    def __post_init__(self):
        for name in ("length", "window"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"LocalEstimate.{name} must be a positive number, got {v}")
        if not (np.isfinite(self.facet) and self.facet >= 0):
            raise ValueError(f"LocalEstimate.facet must be a number >= 0, got {self.facet}")
        if not (np.isfinite(self.gate) and self.gate > 0):
            raise ValueError(f"LocalEstimate.gate must be a positive number, got {self.gate}")
        if self.piece is not None and not (np.isfinite(self.piece) and self.piece > 0):
            raise ValueError(f"LocalEstimate.piece must be a positive number or None, "
                             f"got {self.piece}")
        if not (np.isfinite(self.right) and 0 <= self.right < 1):
            raise ValueError(f"LocalEstimate.right must be a probability in [0, 1), got "
                             f"{self.right}")
        if not (np.isfinite(self.right_height) and self.right_height > 0):
            raise ValueError(f"LocalEstimate.right_height must be a positive number, got "
                             f"{self.right_height}")
        if int(self.max_pieces) != self.max_pieces or self.max_pieces < 4:
            raise ValueError(f"LocalEstimate.max_pieces must be a whole number >= 4, got "
                             f"{self.max_pieces}")

    @property
    def piece_m(self) -> float:
        """The longest edge of a piece in the window (m)."""
        return self.length / 2 if self.piece is None else self.piece


def kernel(d, length: float) -> np.ndarray:
    """The correlation ``rho(d) = exp(-d^2 / (2 l^2))`` of distances ``d`` (m), any shape."""
    d = np.asarray(d, dtype=np.float64)
    return np.exp(-0.5 * (d / length) ** 2)


def posterior_std(prior_std, touch_std, noise_std, rho) -> np.ndarray:
    """Posterior standard deviation (m) of the offset at points of prior standard
    deviation ``prior_std`` and correlation ``rho`` with a touch whose point has prior
    standard deviation ``touch_std``, observed with noise ``noise_std`` (all m; arrays
    broadcast): ``sqrt(s^2 - (s s_p rho)^2 / (s_p^2 + sigma_t^2))``."""
    s = np.asarray(prior_std, dtype=np.float64)
    sp = np.asarray(touch_std, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    var = s**2 - (s * sp * rho) ** 2 / (sp**2 + noise_std**2)
    return np.sqrt(np.maximum(var, 0.0))


def _split4(tris: np.ndarray) -> np.ndarray:
    """Each triangle (k, 3, 3) into four by its edges' midpoints (4k, 3, 3), each piece
    wound as its parent."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    return np.stack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1),
                     np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1)], 1).reshape(-1, 3, 3)


def subdivide_near(tri: np.ndarray, point: np.ndarray, radius: float, piece: float,
                   max_pieces: int = 1024) -> np.ndarray:
    """Split a triangle (3, 3) into pieces (k, 3, 3) no longer than ``piece`` (m) wherever
    they reach within ``radius`` (m) of ``point`` (3,), at most ``max_pieces`` of them;
    pieces out of reach stay as large as they came. The pieces tile the triangle."""
    done, todo = [], np.asarray(tri, dtype=np.float64).reshape(1, 3, 3)
    while len(todo):
        long = np.max(np.linalg.norm(todo - np.roll(todo, 1, axis=1), axis=2), axis=1)
        near = point_triangle_distance(point, todo) <= radius
        split = near & (long > piece)
        if not split.any() or sum(len(x) for x in done) + len(todo) + 3 * split.sum() \
                > max_pieces:
            done.append(todo)
            break
        done.append(todo[~split])
        todo = _split4(todo[split])
    return np.concatenate(done)


def _crossings(model: PatchModel, rows: np.ndarray, p: np.ndarray, n: np.ndarray):
    """Which window patches (len(rows),) the line through ``p`` along ``n`` crosses, and
    where: ``(cross, t)``, the surface at ``p + t n`` (m) on each crossed patch."""
    far = 1.0
    cross, s = TrianglePlanes(model.triangles[rows]).crossings(p - far * n, p + far * n)
    return cross[0], (s[0] - 0.5) * 2 * far


def _nearest_crossing(cross: np.ndarray, t: np.ndarray, dist: np.ndarray) -> int | None:
    """Index of the crossing (``cross``, ``t`` from :func:`_crossings`, or a subset of
    ``cross``) nearest the touch, None when there is none or when it is another sheet:
    some patch (``dist``, m, each candidate's distance from the touch) lies nearer the
    touch than half the crossing's distance along the line, so that the line passed
    beside the surface at the touch (through a seam between pieces, past an edge) and
    met a surface behind it."""
    if not cross.any():
        return None
    k = int(np.argmin(np.where(cross, np.abs(t), np.inf)))
    return None if dist.min() < 0.5 * abs(float(t[k])) else k


def _residual(model: PatchModel, rows: np.ndarray, dist: np.ndarray, p: np.ndarray,
              n: np.ndarray):
    """The signed distance ``r`` (m) along ``n`` from the window's surface to ``p``
    (positive: the touch lies outside it): along the line through ``p`` along ``n``
    where it meets a window patch (the nearest crossing, unless it is another sheet:
    :func:`_nearest_crossing`), else to the plane of the window patch nearest ``p``
    (``dist``, (len(rows),) m, from :func:`_window`). Returns ``(r,
    row, cross, t)``: with it the row it was measured on and :func:`_crossings`'s answer
    for the window."""
    cross, t = _crossings(model, rows, p, n)
    k = _nearest_crossing(cross, t, dist)
    if k is not None:
        return -float(t[k]), int(rows[k]), cross, t
    row = int(rows[int(np.argmin(dist))])
    return float((p - model.triangles[row, 0]) @ model.normals[row]), row, cross, t


def _layer_residual(model: PatchModel, rows, cross, t, dist, r: float) -> float:
    """The residual (m) the hull's and the touches' pieces share: measured on their own
    layer where the touch's line crosses one of them (the nearest such crossing, unless a
    piece of the layer lies much nearer the touch: :func:`_nearest_crossing`; ``cross``
    and ``t`` from :func:`_crossings` for ``rows``, ``dist`` from :func:`_window`), else
    ``r``, measured on the window. A vision facet crossed nearer is a separate estimate,
    not their surface."""
    layer = model.provenance[rows] != 0
    if not layer.any():
        return r
    k = _nearest_crossing(cross[layer], t[layer], dist[layer])
    return r if k is None else -float(t[layer][k])


def _carried(model: PatchModel, rows, dist, n, on) -> np.ndarray:
    """How far (m) each window patch's plane (len(rows),), carried to the touch, may be
    off there by its tilt alone: 0 for a vision facet the touch lies on (``on``: the line
    through the touch along ``n`` crosses it) and for the pieces that share the residual
    measured on their layer at the touch (the hull's, the touches'); for another vision
    facet its distance from the touch (``dist``, m, from :func:`_window`) times the
    tangent of its normal's angle to ``n`` (module doc)."""
    cos = np.clip(model.normals[rows] @ n, 1e-9, 1.0)
    return np.where((model.provenance[rows] == 0) & ~on, dist * np.sqrt(1 - cos**2) / cos,
                    0.0)


def _circumradii(tris: np.ndarray) -> np.ndarray:
    """Largest distance (m) from each triangle's centroid (k, 3, 3) to its corners (k,)."""
    return np.max(np.linalg.norm(tris - tris.mean(axis=1, keepdims=True), axis=2), axis=1)


def _lengths(model: PatchModel, rows, base: float, est: LocalEstimate) -> np.ndarray:
    """Length scales (m) of the patches at ``rows``: ``base``, and for a vision facet at
    least ``facet`` times its circumradius."""
    tris = model.triangles[rows]
    vision = model.provenance[rows] == 0
    return np.where(vision, np.maximum(base, est.facet * _circumradii(tris)), base)


def _window(model: PatchModel, p, n, base: float, est: LocalEstimate,
            agree_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of the patches in the window (module doc, 1), their length scales (m) and
    their distances from ``p`` (m): the agreeing patches within ``window`` of their own
    length scales of ``p``."""
    cos = model.normals @ n
    agree = np.flatnonzero(cos >= np.cos(np.radians(agree_deg)))
    if not len(agree):
        return agree, np.zeros(0), np.zeros(0)
    # the touch must lie within the gate of each patch's plane: farther, it is on another
    # surface (a parallel face across a notch, say), not an error of this one
    off = np.abs(np.einsum("ij,ij->i", p - model.triangles[agree, 0], model.normals[agree]))
    agree = agree[off <= est.gate * np.maximum(model.uncertainty[agree], 1e-6)]
    lengths = _lengths(model, agree, base, est)
    dist = point_triangle_distance(p, model.triangles[agree])
    near = dist <= est.window * lengths
    return agree[near], lengths[near], dist[near]


def _right_or_off(h, s_p, r, sigma_t, est: LocalEstimate):
    """Per piece, the posterior probability that its patch is right (module doc, "Right
    or off") and the gains of the two hypotheses: ``(P, g_a, g_s)``, each (m,), from the
    prism heights ``h`` (m,), the off prior's spread at the touch ``s_p`` (m,), the
    residuals ``r`` (m,) and the noise of each piece's observation ``sigma_t`` (m,, or
    one float; all m)."""
    a = np.minimum(est.right_height, h) / SIGMAS
    va, vs = a**2 + sigma_t**2, s_p**2 + sigma_t**2
    g_a = np.where(a > 0, a**2 / np.maximum(va, 1e-300), 0.0)
    g_s = np.where(s_p > 0, s_p**2 / np.maximum(vs, 1e-300), 0.0)
    if est.right == 0:
        return np.zeros_like(g_s), g_a, g_s
    # the likelihoods' ratio in logs: a residual many spreads out must not underflow
    va, vs = np.maximum(va, 1e-300), np.maximum(vs, 1e-300)  # a prism of 0, no noise
    log_a = np.log(est.right) - 0.5 * (r**2 / va + np.log(va))
    log_s = np.log1p(-est.right) - 0.5 * (r**2 / vs + np.log(vs))
    return 1.0 / (1.0 + np.exp(np.clip(log_s - log_a, -700, 700))), g_a, g_s


def fuse_touch(model: PatchModel, point, normal, noise: float = 5e-4,
               agree_deg: float = 20.0, estimate: LocalEstimate | None = None):
    """Fuse one touch into ``model`` (in place) as the local estimate (module doc).

    Parameters
    ----------
    model : PatchModel
    point : ndarray, shape (3,)
        The touched point (m).
    normal : ndarray, shape (3,)
        The measured outward unit normal there.
    noise : float
        The probe's position noise as a prism height (m): ``SIGMAS`` standard deviations.
    agree_deg : float
        A patch's normal within this angle of the touch's agrees.
    estimate : LocalEstimate, optional

    Returns
    -------
    dict or None
        ``{"removed": ids, "added": ids, "row": the row measured on, "residual_m": r,
        "window": rows}``; None when no patch is in the window (the caller applies
        another rule).
    """
    est = estimate or LocalEstimate()
    p = np.asarray(point, dtype=np.float64).reshape(3)
    n = np.asarray(normal, dtype=np.float64).reshape(3)
    if not len(model):
        return None
    rows, lengths, dist = _window(model, p, n, est.length, est, agree_deg)
    if not len(rows):
        return None
    r, row, on, t = _residual(model, rows, dist, p, n)
    if abs(r) > est.length:  # a model off by r is off over at least r around
        rows, lengths, dist = _window(model, p, n, abs(r), est, agree_deg)
        on, t = _crossings(model, rows, p, n)  # r as measured on the first window
    sigma_t = max(noise, 0.0) / SIGMAS
    # each vision facet's own residual: how far along n its plane passes from p; the
    # hull's and the touches' pieces share the one on their layer at the touch (doc).
    # A facet beside the touch observes its own offset there only through its plane
    # carried to p, off by its tilt as far as it is carried: that adds to the noise
    r_k = np.einsum("ij,ij->i", p - model.triangles[rows, 0], model.normals[rows]) / \
        np.maximum(model.normals[rows] @ n, 1e-9)
    r_k = np.where(model.provenance[rows] == 0, r_k, _layer_residual(model, rows, on, t, dist, r))
    noise_k = np.sqrt(sigma_t**2 + _carried(model, rows, dist, n, on) ** 2)
    # the pieces: a patch longer than its piece size is subdivided (one at a time: few
    # are, on any model); the rest, as on a fine model, are their own piece
    tris = model.triangles[rows]
    longest = np.max(np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2), axis=1)
    split = longest > est.piece_m * lengths / est.length
    subs, owner = [tris[~split]], [np.flatnonzero(~split)]
    for i in np.flatnonzero(split):
        sub = subdivide_near(tris[i], p, est.window * lengths[i],
                             est.piece_m * lengths[i] / est.length, est.max_pieces)
        subs.append(sub)
        owner.append(np.full(len(sub), i))
    sub, owner = np.concatenate(subs), np.concatenate(owner)
    rel = sub - p
    rel -= (rel @ n)[..., None] * n  # along the surface: the offset is the unknown
    rho = kernel(np.linalg.norm(rel, axis=2), lengths[owner][:, None])  # (m, 3) per corner
    h, rk, sig = model.uncertainty[rows][owner], r_k[owner], noise_k[owner]
    # the prior at the touch, widened to the evidence when the touch is outside it
    s_p = np.maximum(h, np.abs(rk)) / SIGMAS
    p_right, g_a, g_s = _right_or_off(h, s_p, rk, sig, est)
    gain = p_right * g_a + (1 - p_right) * g_s
    moved = sub + ((gain * rk)[:, None] * rho)[..., None] * n
    # each piece's prior: the patch's, widened as far as the evidence reaches it; its
    # spread the off posterior's and the means' disagreement where it is largest
    s_k = np.maximum(h, np.abs(rk) * rho.max(axis=1)) / SIGMAS
    apart = (g_a - g_s) * rk * rho.max(axis=1)
    spread = np.sqrt(posterior_std(s_k, s_p, sig, rho.min(axis=1)) ** 2
                     + p_right * (1 - p_right) * apart**2)
    heights = SIGMAS * np.minimum(spread, s_k)  # a touch never widens the prior
    keep = np.linalg.norm(np.cross(moved[:, 1] - moved[:, 0], moved[:, 2] - moved[:, 0]),
                          axis=1) > 1e-14
    tilt, prov = model.tilt[rows][owner], model.provenance[rows][owner]
    removed = model.remove_rows(rows)
    added = model.add(moved[keep], heights[keep], tilt[keep], prov[keep]).tolist()
    return {"removed": removed, "added": added, "row": int(row), "residual_m": r,
            "window": rows.tolist()}
