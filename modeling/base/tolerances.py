"""Every numerical tolerance of graspsense, in one place.

Lengths are in metres (or the contour's own length unit in the planar core), angles in
radians, wrenches in newtons and newton-metres. Modules import these names instead of
writing literals, so that a tolerance is changed once and documented once. The first
part is the planners' and the force models'; the second, perception's geometry.
"""

#: Relative snap of a surface coordinate onto a corner: a sample within
#: ``CORNER_SNAP * L`` of a corner counts as lying on it (and so on the edge that begins
#: there, docs/design.md section 6).
CORNER_SNAP = 1e-9

#: Smallest polygon edge length, relative to the perimeter; shorter edges are degenerate.
MIN_EDGE_FRACTION = 1e-9

#: Smallest polygon area, relative to the squared perimeter; flatter polygons are degenerate.
MIN_AREA_FRACTION = 1e-9

#: Unit vectors: a basis vector whose norm is below this cannot be normalised.
MIN_NORM = 1e-12

#: Triangles in space: one whose doubled area ``|(b - a) x (c - a)|`` (m^2) is at most this
#: is degenerate (a patch model refuses it; a face's triangulation leaves it out).
MIN_TRIANGLE_AREA2 = 1e-18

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


# -- perception's geometry (metres and degrees) ----------------------------------------

#: A line lies in a plane when its ends and midpoint are this close to it (m).
COPLANAR_TOL = 1.5e-3

#: ... and its direction is within this angle of the plane (degrees).
IN_PLANE_DEG = 5.0

#: Two lines are parallel below this angle, and cross (can bound a corner) above
#: ``CROSS_DEG`` (degrees).
PARALLEL_DEG = 5.0
CROSS_DEG = 20.0

#: Two views' segments are matched only when their optical axes are within
#: ``MATCH_MAX_DEG`` (degrees): wider apart (a path that jumps), the epipolar bands admit
#: wrong segments; an orbit of 8 views (41 degrees between axes) still matches. Apparent
#: contours pair views within ``PAIR_MAX_DEG``: their depth is a differential of the
#: contour's motion, whose error grows as the square of the spacing.
MATCH_MAX_DEG = 60.0
PAIR_MAX_DEG = 35.0

#: Two lines meet at a corner when their intersection is this close to an end of each (m).
CORNER_REACH = 8e-3

#: Two fitted planes are the same face below this angle (degrees) and offset (m).
SAME_FACE_DEG = 5.0
SAME_FACE_OFFSET = 3e-3

#: A plane proposed by two lines must have the object on exactly one side: a point
#: ``HULL_SIDE_VOXELS`` voxels off the plane is inside the visual hull on one side only,
#: over ``PAIR_SIDE_SHARE`` of the region between the lines. A bounded face must have
#: ``FACE_INSIDE_SHARE`` of its convex bound in the (dilated) hull, and the hull on both
#: sides over at most ``FACE_BOTH_SHARE`` of it.
PAIR_SIDE_SHARE = 0.3
FACE_INSIDE_SHARE = 0.6
FACE_BOTH_SHARE = 0.75
HULL_SIDE_VOXELS = 2.0

#: Rasters of a face's plane, for bounding it against the visual hull (m).
FACE_RASTER = 1e-3

#: Polygon simplification of a concave face outline and the snap of its vertices onto
#: corners and line ends (m).
OUTLINE_EPS = 2e-3
VERTEX_SNAP = 6e-3

#: A face's bound (its convex hull, or the loop its lines close) is taken as it is when
#: this share of it lies in the dilated visual hull; the ends of a face's lines within
#: ``LOOP_REACH`` (m) of each other are one corner of the loop they close.
BOUND_INSIDE_SHARE = 0.98
LOOP_REACH = 2e-3

#: A fixed line is a crease when the faces on either side meet at more than this dihedral
#: angle (degrees); a line this far inside a single face (m) is a marking on it.
CREASE_DEG = 20.0
MARKING_INSET = 3e-3

#: Prism heights (m): a floor for every patch, and the height of a patch closed from the
#: support plane and the visual cones (nothing saw it).
MIN_PRISM = 5e-4
UNSEEN_PRISM = 1e-2

#: The model fused from vision and the visual hull (perception.hull.fuse): a hull
#: triangle all of whose corners are within HOLE_GAP (m) of a vision patch that agrees
#: with the hull is that patch's surface, not a hole (its prism height is the hull's own
#: error bound there). At 4 mm, and the centroid alone, the hull gave way over a band
#: round every patch wider than F@2%'s 2 mm: 2-5% of the true surface was left further
#: than that from the model on development objects where the hull alone had it.
HOLE_GAP = 2e-3

#: Inverse kinematics: a fingertip reaches its target when its centre is within this (m).
IK_TOL = 1e-3

#: A fingertip's sphere at its contact may overlap the object by at most this (m): its
#: centre is within ``IK_TOL`` of where the sphere touches the contact alone, so a deeper
#: overlap is another part of the object, where the sphere does not fit (a notch, a
#: crevice), and the tip would stop there before it touches its contact.
TIP_FIT_TOL = IK_TOL
