"""Modeling: contours and surface coordinates, contact models, force diagrams and their
Fourier force models (DESIGN.md section 6). The 3-D patch model, touch integration and
the 3-D force model arrive with the modeling issue.

modeling never imports perception internals: it takes patches, points and normals.
"""

from .contacts import CONTACT_KINDS, ContactModel, cross2
from .contours import (
    SHAPE_NAMES,
    Contour,
    ContourPoints,
    EllipseContour,
    PolygonContour,
    load_polygon_file,
    make_contour,
)
from .force_models import (
    ExactForceModel,
    FourierForceModel,
    build_force_model,
    channel_names,
    fourier_coefficients,
    max_harmonics,
)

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
]
