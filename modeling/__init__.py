"""Modeling: planar contours, contact models, force diagrams and their Fourier force
models; the 3-D triangle-patch model with uncertainty, touch integration and visual
cones; surface coordinates, spatial contact models and the 3-D force model with its
incremental and weighted-least-squares updates (docs/design.md sections 6 and 8).

modeling never imports perception internals: it takes patches, points and normals.
"""

from __future__ import annotations

from graspsense.modeling.base.exports import lazy_exports

_EXPORTS = {
    "CONTACT_KINDS": "graspsense.modeling.planar.contacts",
    "ContactModel": "graspsense.modeling.planar.contacts",
    "cross2": "graspsense.modeling.planar.contacts",
    "CONTACT_KINDS_3D": "graspsense.modeling.spatial.contacts",
    "ContactModel3D": "graspsense.modeling.spatial.contacts",
    "SHAPE_NAMES": "graspsense.modeling.planar.contours",
    "Contour": "graspsense.modeling.planar.contours",
    "ContourPoints": "graspsense.modeling.planar.contours",
    "EllipseContour": "graspsense.modeling.planar.contours",
    "PolygonContour": "graspsense.modeling.planar.contours",
    "load_polygon_file": "graspsense.modeling.planar.contours",
    "make_contour": "graspsense.modeling.planar.contours",
    "ForceModel3D": "graspsense.modeling.spatial.force_model",
    "PatchSamples": "graspsense.modeling.spatial.force_model",
    "Series2D": "graspsense.modeling.spatial.force_model",
    "sample_patches": "graspsense.modeling.spatial.force_model",
    "wls_fit": "graspsense.modeling.spatial.force_model",
    "ExactForceModel": "graspsense.modeling.planar.force_model",
    "FourierForceModel": "graspsense.modeling.planar.force_model",
    "build_force_model": "graspsense.modeling.planar.force_model",
    "channel_names": "graspsense.modeling.planar.force_model",
    "fourier_coefficients": "graspsense.modeling.planar.force_model",
    "max_harmonics": "graspsense.modeling.planar.force_model",
    "PatchModel": "graspsense.modeling.spatial.patches",
    "RefineResult": "graspsense.modeling.spatial.refine",
    "build_force_model3d": "graspsense.modeling.spatial.refine",
    "refine": "graspsense.modeling.spatial.refine",
    "PrismParam": "graspsense.modeling.spatial.surface_coords",
    "SphericalParam": "graspsense.modeling.spatial.surface_coords",
    "make_param": "graspsense.modeling.spatial.surface_coords",
    "TouchUpdate": "graspsense.modeling.spatial.touch",
    "VisualCones": "graspsense.modeling.spatial.touch",
    "integrate_touch": "graspsense.modeling.spatial.touch",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
