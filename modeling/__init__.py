"""Modeling: planar contours, contact models, force diagrams and their Fourier force
models; the 3-D triangle-patch model with uncertainty, touch integration and visual
cones; surface coordinates, spatial contact models and the 3-D force model with its
incremental and weighted-least-squares updates (DESIGN.md sections 6 and 8).

modeling never imports perception internals: it takes patches, points and normals.
"""

from .contacts import CONTACT_KINDS, ContactModel, cross2
from .contacts3d import CONTACT_KINDS_3D, ContactModel3D
from .contours import (
    SHAPE_NAMES,
    Contour,
    ContourPoints,
    EllipseContour,
    PolygonContour,
    load_polygon_file,
    make_contour,
)
from .force_model3d import ForceModel3D, PatchSamples, Series2D, sample_patches, wls_fit
from .force_models import (
    ExactForceModel,
    FourierForceModel,
    build_force_model,
    channel_names,
    fourier_coefficients,
    max_harmonics,
)
from .patches import PatchModel
from .refine import RefineResult, build_force_model3d, refine
from .surface_coords import PrismParam, SphericalParam, make_param
from .touch import TouchUpdate, VisualCones, integrate_touch

__all__ = [
    "CONTACT_KINDS",
    "ContactModel",
    "cross2",
    "SHAPE_NAMES",
    "Contour",
    "ContourPoints",
    "EllipseContour",
    "PolygonContour",
    "load_polygon_file",
    "make_contour",
    "ExactForceModel",
    "FourierForceModel",
    "build_force_model",
    "channel_names",
    "fourier_coefficients",
    "max_harmonics",
    "CONTACT_KINDS_3D",
    "ContactModel3D",
    "ForceModel3D",
    "PatchSamples",
    "Series2D",
    "sample_patches",
    "wls_fit",
    "PatchModel",
    "RefineResult",
    "build_force_model3d",
    "refine",
    "PrismParam",
    "SphericalParam",
    "make_param",
    "TouchUpdate",
    "VisualCones",
    "integrate_touch",
]
