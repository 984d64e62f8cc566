"""Triangle patches from the 3-D lines (stages 4, 5 and 7 of docs/design.md section 8).

**Faces.** Fixed lines are grouped into planar faces. Every pair of fixed lines that are
coplanar (two crossing lines that meet, or two parallel lines at a distance) proposes a
plane; a proposal must have the visual hull on exactly one side over most of the region
between its two lines (a plane through the inside of the object, such as the diagonal of
a box between two opposite edges, has the object on both sides; one spanning the mouth
of a notch has it on neither), and it is supported by the fixed lines that lie in it.
Proposals are taken greedily by supported line length, refitted by least squares on
their lines' ends, and merged when they agree.

**Bounds.** In the face's plane, the ends of its lines are snapped onto the corners where
two of its crossing lines meet; the convex hull of those points bounds the face. Where
that hull leaves the visual hull (a concave face, such as the top of the L-prism), the
face is the outline of the part inside the visual hull, simplified and snapped onto the
same corners. A face must be mostly inside the visual hull (the mouth of a notch is not)
and must not have the hull on both sides nearly everywhere. (The hull's excess over the
true surface, large above the top of an object seen from low elevations and in notches,
rules out a stricter one-side test at this stage.) The polygon is triangulated by ear
clipping; its normal points out of the visual hull.

**Curved surfaces.** An envelope fit (a sliding contour) carries the contour generator of
each view; extended over the envelope's whole extent along its axis (a view sees pieces
of its contour only), consecutive generators bound a strip of two triangles, the normal
pointing away from the envelope's axis.

**Caps.** Where most of the envelopes' generators end off the support plane at points
that are coplanar (within ``2 COPLANAR_TOL``) on a plane across their axes (the top of a
cylinder, whose rim gives no straight line), the convex hull of those ends closes the
strips as a cap; its prism height adds the spread of the ends along the axis.

**Unseen faces (stage 7).** No camera sees the face the object rests on. It is closed on
the known support plane: a point of that plane belongs to it when it is inside the visual
hull (every silhouette cone) and, if anything above it was seen, under a seen face. Its
outline is snapped onto the seen faces' corners on the support plane, and its triangles
get the prism height ``UNSEEN_PRISM`` and ``seen = False``, so that touch and planning
know the face is inferred.

**Creases and markings.** A fixed line in two faces that meet at more than ``CREASE_DEG``
(the support plane counts as a face) is a crease; one whose midpoint is inside a single
face, away from its boundary, is a marking on it (a painted line may run up to the face's
edge); a line on the boundary of one face whose other side was not
reconstructed is a crease by the boundary (the evidence says so); a line in no face stays
``fixed``.

**Uncertainty.** A face's triangles get the prism height ``MIN_PRISM + 2 rms + spread``:
the RMS distance of its lines' ends from the fitted plane and the mean spread of their
pairwise triangulations; a strip's the envelope's tangency residual (twice), its radius's
standard error and the chord's sagitta.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "Face": "graspsense.perception.faces.planes",
    "SOURCES": "graspsense.perception.faces.planes",
    "find_faces": "graspsense.perception.faces.planes",
    "PatchMesh": "graspsense.perception.faces.patches",
    "build_patches": "graspsense.perception.faces.patches",
    "label_fixed": "graspsense.perception.faces.patches",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
