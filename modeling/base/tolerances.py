"""Every numerical tolerance of graspsense, in one place.

Lengths are in metres (or the contour's own length unit in the planar core), angles in
radians, wrenches in newtons and newton-metres. Modules import these names instead of
writing literals, so that a tolerance is changed once and documented once.
"""

#: Relative snap of a surface coordinate onto a corner: a sample within
#: ``CORNER_SNAP * L`` of a corner counts as lying on it (and so on the edge that begins
#: there, DESIGN.md section 6).
CORNER_SNAP = 1e-9

#: Smallest polygon edge length, relative to the perimeter; shorter edges are degenerate.
MIN_EDGE_FRACTION = 1e-9

#: Smallest polygon area, relative to the squared perimeter; flatter polygons are degenerate.
MIN_AREA_FRACTION = 1e-9

#: Unit vectors: a basis vector whose norm is below this cannot be normalised.
MIN_NORM = 1e-12

#: Coverage: a task direction is covered when ``e+ <= COVER_TOL`` and ``e- >= -COVER_TOL``.
COVER_TOL = 1e-9

#: Rank of a wrench system: singular values below ``RANK_TOL * s_max`` count as zero.
RANK_TOL = 1e-9

#: Linear programmes: residuals of equality constraints accepted as zero.
LP_TOL = 1e-7

#: Contact Geometry converges when every contact's proposed step is below this fraction
#: of the contour length.
STEP_TOL = 1e-6

#: Epsilon metric: facets this close to the origin count as passing through it.
HULL_TOL = 1e-12

#: Contact Geometry also converges when no contact's step predicts a reduction of the
#: squared summed error above this.
GAIN_TOL = 1e-12

#: Looser tolerances for the intermediate stages of graduated optimality: a coarse model
#: only has to bring the contacts into the right basin (step fraction of L, gain).
COARSE_STEP_TOL = 1e-3
COARSE_GAIN_TOL = 1e-6
